#include "features/orientation_tensor.h"

#include <array>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "features/oriented_gradients.h"

namespace navmark::features {

void OrientationTensor(const cv::Mat& grey, const cv::Mat& valid, double contrast_floor,
                       cv::Mat* out, cv::Mat* support) {
  constexpr int kC = kGradientChannels;
  const int W = grey.cols, H = grey.rows;
  thread_local cv::Mat gx, gy, a, b, ok;
  // Sobel / 8: grey levels per pixel, as the oriented gradients.
  cv::Sobel(grey, gx, CV_32F, 1, 0, 3, 1.0 / 8, 0, cv::BORDER_REPLICATE);
  cv::Sobel(grey, gy, CV_32F, 0, 1, 3, 1.0 / 8, 0, cv::BORDER_REPLICATE);
  // The trace-free tensor's two components, then the tensor's smoothing (sigma 1 px): the
  // neighbourhood over which orientations must agree.
  a.create(grey.size(), CV_32F);
  b.create(grey.size(), CV_32F);
  for (int y = 0; y < H; ++y) {
    const float* x1 = gx.ptr<float>(y);
    const float* y1 = gy.ptr<float>(y);
    float* pa = a.ptr<float>(y);
    float* pb = b.ptr<float>(y);
    for (int x = 0; x < W; ++x) {
      pa[x] = x1[x] * x1[x] - y1[x] * y1[x];
      pb[x] = 2 * x1[x] * y1[x];
    }
  }
  cv::GaussianBlur(a, a, cv::Size(5, 5), 1.0, 1.0, cv::BORDER_REPLICATE);
  cv::GaussianBlur(b, b, cv::Size(5, 5), 1.0, 1.0, cv::BORDER_REPLICATE);
  ok.release();
  if (!valid.empty()) {
    // Zero where the image is not: the pixel and its Sobel and Gaussian support.
    cv::erode(valid != 0, ok, cv::Mat(), cv::Point(-1, -1), kOrientationTensorReach);
  }
  std::array<float, kC> cs, sn;
  for (int k = 0; k < kC; ++k) {
    cs[size_t(k)] = float(std::cos(2 * k * std::numbers::pi / kC));
    sn[size_t(k)] = float(std::sin(2 * k * std::numbers::pi / kC));
  }
  if (out->size() != grey.size() || out->type() != CV_32FC(kC))
    out->create(grey.size(), CV_32FC(kC));
  // The vector's length is |grad I|^2 for one clean edge; the floor is squared to match, so
  // that an edge of `contrast_floor` grey levels per pixel keeps the same share of unit length
  // as in the oriented gradients (2/3).
  const float floor = float(contrast_floor * contrast_floor);
  for (int y = 0; y < H; ++y) {
    const float* pa = a.ptr<float>(y);
    const float* pb = b.ptr<float>(y);
    float* o = out->ptr<float>(y);
    const uint8_t* m = ok.empty() ? nullptr : ok.ptr<uint8_t>(y);
    for (int x = 0; x < W; ++x, o += kC) {
      if (m && !m[x]) {
        for (int k = 0; k < kC; ++k) o[k] = 0;
        continue;
      }
      // The 8 projections have length 2 |(a, b)| (sum of cos^2 over 8 directions: 4).
      const float len = std::sqrt(pa[x] * pa[x] + pb[x] * pb[x]);
      const float inv = 1 / (2 * len + floor);
      for (int k = 0; k < kC; ++k) o[k] = (pa[x] * cs[size_t(k)] + pb[x] * sn[size_t(k)]) * inv;
    }
  }
  HandOutSupport(ok, grey.size(), support);
}

}  // namespace navmark::features
