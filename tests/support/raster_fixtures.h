// Georeferenced test rasters the tests write themselves, so that no test needs data from
// outside the checkout and Debian's packages: the texture of support/test_files.h written as
// GeoTIFF with any geotransform and CRS.
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <string>

#include "support/test_files.h"

namespace navmark::testing {

struct GeoTiffSpec {
  std::array<double, 6> geotransform{0, 1, 0, 0, 0, -1};
  bool with_geotransform = true;
  std::string srs =
      "EPSG:32614";  // anything OGRSpatialReference::SetFromUserInput takes; "" = none
  bool has_nodata = false;
  double nodata = 0;
};

// Writes `image` (CV_8U, CV_8UC3 or CV_32F) as a GeoTIFF; returns false on failure.
bool WriteGeoTiff(const std::string& path, const cv::Mat& image, const GeoTiffSpec& spec);

}  // namespace navmark::testing
