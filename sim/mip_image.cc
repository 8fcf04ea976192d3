#include "sim/mip_image.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

namespace navmark::sim {

MipImage::MipImage(const cv::Mat& grey, const cv::Mat& mask) {
  CV_Assert(grey.type() == CV_8UC1);
  levels_.push_back(grey.clone());
  // pyrDown filters with the 5-tap binomial kernel before halving: a fair prefilter for
  // the next octave.
  while (std::min(levels_.back().cols, levels_.back().rows) >= 32) {
    cv::Mat next;
    cv::pyrDown(levels_.back(), next);
    levels_.push_back(next);
  }
  if (!mask.empty()) mask_ = mask.clone();
}

size_t MipImage::bytes() const {
  size_t n = mask_.total();
  for (const auto& l : levels_) n += l.total();
  return n;
}

float MipImage::SampleLevel(int level, double x, double y) const {
  const cv::Mat& m = levels_[level];
  // cv::pyrDown centres its kernel on the even pixels: pixel i of level L is the filtered
  // value at level-0 pixel 2^L i.
  const double s = std::ldexp(1.0, -level);
  double u = x * s, v = y * s;
  u = std::clamp(u, 0.0, m.cols - 1.0);
  v = std::clamp(v, 0.0, m.rows - 1.0);
  const int x0 = std::clamp(static_cast<int>(u), 0, std::max(m.cols - 2, 0));
  const int y0 = std::clamp(static_cast<int>(v), 0, std::max(m.rows - 2, 0));
  const int x1 = std::min(x0 + 1, m.cols - 1), y1 = std::min(y0 + 1, m.rows - 1);
  const float fx = static_cast<float>(u - x0), fy = static_cast<float>(v - y0);
  const uint8_t* r0 = m.ptr<uint8_t>(y0);
  const uint8_t* r1 = m.ptr<uint8_t>(y1);
  const float top = r0[x0] + fx * (r0[x1] - r0[x0]);
  const float bottom = r1[x0] + fx * (r1[x1] - r1[x0]);
  return top + fy * (bottom - top);
}

float MipImage::Sample(double x, double y, double footprint) const {
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  if (levels_.empty()) return kNaN;
  // Half a pixel of margin: the outer half of the edge pixels belongs to the image.
  if (!(x >= -0.5 && y >= -0.5 && x <= width() - 0.5 && y <= height() - 0.5)) return kNaN;
  if (!mask_.empty()) {
    const int xi = std::clamp(static_cast<int>(std::lround(x)), 0, width() - 1);
    const int yi = std::clamp(static_cast<int>(std::lround(y)), 0, height() - 1);
    if (mask_.at<uint8_t>(yi, xi) == 0) return kNaN;
  }
  if (!(footprint > 1.0)) return SampleLevel(0, x, y);
  const double lod = std::min(std::log2(footprint), levels() - 1.0);
  const int l0 = static_cast<int>(lod);
  const float t = static_cast<float>(lod - l0);
  const float a = SampleLevel(l0, x, y);
  if (t == 0 || l0 + 1 >= levels()) return a;
  return a + t * (SampleLevel(l0 + 1, x, y) - a);
}

}  // namespace navmark::sim
