// Reads an orthoimage block by block as the 8-bit grey image the detectors take, with a mask
// of valid pixels (nodata and GDAL mask bands respected). Band choice: a band the user names,
// or luminance when asked for, else luminance of the red, green and blue bands when the
// raster labels them, else band 1.
// Bands that are not 8-bit are stretched linearly to 0-255 over mean +/- 3 sigma of the
// whole band, so every block is scaled the same way.
#pragma once

#include <gdal_priv.h>

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "common/status.h"

namespace navmark::geodata {

struct Window {
  int x0 = 0, y0 = 0, width = 0, height = 0;
};

class ImageSource {
 public:
  static constexpr int kLuminance =
      -1;  // luminance of red, green and blue (bands 1-3 if unlabelled)
  // `band` is 1-based; 0 chooses automatically; kLuminance asks for luminance.
  static common::StatusOr<ImageSource> Open(GDALDataset& ds, int band, const std::string& what);

  // Grey image (CV_8U) and mask (CV_8U, 255 = valid) of a window.
  common::Status Read(const Window& w, cv::Mat* grey, cv::Mat* mask) const;
  // Human-readable account of the band choice, e.g. "luminance of bands 1,2,3".
  const std::string& description() const { return description_; }
  const std::vector<int>& bands() const { return bands_; }

 private:
  struct Stretch {
    double offset = 0, scale = 1;  // byte = (v - offset) * scale
  };
  ImageSource() = default;
  GDALDataset* ds_ = nullptr;
  std::string what_;
  std::vector<int> bands_;
  std::vector<double> weights_;
  std::vector<Stretch> stretch_;
  std::string description_;
};

}  // namespace navmark::geodata
