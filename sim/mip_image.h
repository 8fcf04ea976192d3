// A grey image with its Gaussian pyramid, sampled with trilinear interpolation: bilinear within
// a level, linear between the two levels whose pixel size brackets the footprint asked for.
// This is the anti-aliasing of the renderer and the world generator: a camera pixel that covers
// several source pixels reads a pre-filtered level instead of aliasing (Williams 1983,
// "Pyramidal parametrics").
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace navmark::sim {

class MipImage {
 public:
  MipImage() = default;
  // `grey` is CV_8U; `mask` (CV_8U, 0 = no data) may be empty. Levels are built down to 16 px.
  MipImage(const cv::Mat& grey, const cv::Mat& mask);

  // Value (0-255) at pixel coordinates (x, y), centre of the first pixel at (0, 0), for a
  // sample footprint of `footprint` source pixels (<= 1 means plain bilinear). NaN outside
  // the image or on a pixel without data.
  float Sample(double x, double y, double footprint) const;
  // Bilinear value at one pyramid level, coordinates in level-0 pixels. No mask check.
  float SampleLevel(int level, double x, double y) const;

  int width() const { return levels_.empty() ? 0 : levels_[0].cols; }
  int height() const { return levels_.empty() ? 0 : levels_[0].rows; }
  int levels() const { return static_cast<int>(levels_.size()); }
  size_t bytes() const;

 private:
  std::vector<cv::Mat> levels_;
  cv::Mat mask_;
};

}  // namespace navmark::sim
