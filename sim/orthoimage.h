// The orthoimage a flight is rendered from: any georeferenced raster GDAL reads, in any CRS,
// held in memory as the same grey image ingest makes of it (geodata/image_source.h), with
// a pyramid for anti-aliasing and a fast WGS-84 -> pixel mapping.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "common/status.h"
#include "sim/mip_image.h"

namespace navmark::geodata {
class RasterGeoreference;
}

namespace navmark::sim {

class Orthoimage {
 public:
  // `band` 1-based, 0 = the ingest's automatic choice.
  static common::StatusOr<std::unique_ptr<Orthoimage>> Open(const std::string& path, int band = 0);
  ~Orthoimage();

  // Pixel coordinates (centre of the first pixel at (0, 0)) of a WGS-84 point in degrees. The
  // exact map projection is tabulated on a grid and interpolated bilinearly, as GDAL's
  // approximate transformer does; Open() measures the interpolation error and refines the
  // grid until it is below 0.01 px. Points off the table return NaN.
  Eigen::Vector2d PixelOf(double lat_deg, double lon_deg) const;
  // The exact map projection (slow; for tests and setup).
  common::StatusOr<Eigen::Vector2d> ExactPixelOf(double lat_deg, double lon_deg) const;
  common::StatusOr<Eigen::Vector2d> LatLonOf(double col, double row) const;  // degrees

  const MipImage& image() const { return image_; }
  int width() const { return image_.width(); }
  int height() const { return image_.height(); }
  double gsd_m() const { return gsd_m_; }  // at the image centre
  const std::string& path() const { return path_; }
  const std::string& band_description() const { return band_description_; }
  double table_error_px() const { return table_error_px_; }
  // The image's outline bounds in degrees.
  double min_lat() const { return lat0_; }
  double min_lon() const { return lon0_; }
  double max_lat() const { return lat0_ + (rows_ - 1) * dlat_; }
  double max_lon() const { return lon0_ + (cols_ - 1) * dlon_; }

 private:
  Orthoimage() = default;
  common::Status BuildTable(double spacing_px);
  std::string path_, band_description_;
  std::unique_ptr<geodata::RasterGeoreference> georef_;
  MipImage image_;
  double gsd_m_ = 0;
  // The lookup table: node (r, c) at (lat0 + r dlat, lon0 + c dlon) holds its pixel position.
  double lat0_ = 0, lon0_ = 0, dlat_ = 0, dlon_ = 0;
  int rows_ = 0, cols_ = 0;
  std::vector<Eigen::Vector2d> table_;
  double table_error_px_ = 0;
};

}  // namespace navmark::sim
