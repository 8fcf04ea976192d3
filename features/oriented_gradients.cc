#include "features/oriented_gradients.h"

#include <array>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace navmark::features {
namespace {

constexpr int kC = kGradientChannels;

// A CV_32FC(kC) matrix over memory that grows and is kept, per thread and use.
cv::Mat Scratch(std::vector<float>* buf, cv::Size size) {
  const size_t n = size_t(size.area()) * kC;
  if (buf->size() < n) buf->resize(n);
  return cv::Mat(size, CV_32FC(kC), buf->data());
}

}  // namespace

cv::Mat OrientedGradients(const cv::Mat& grey, const cv::Mat& valid, double contrast_floor) {
  cv::Mat out;
  OrientedGradients(grey, valid, contrast_floor, &out);
  return out;
}

void OrientedGradients(const cv::Mat& grey, const cv::Mat& valid, double contrast_floor,
                       cv::Mat* out, cv::Mat* support) {
  const int W = grey.cols, H = grey.rows;
  thread_local cv::Mat gx, gy, ok;
  thread_local std::vector<float> raw_buf, tmp_buf;
  // Sobel / 8: grey levels per pixel.
  cv::Sobel(grey, gx, CV_32F, 1, 0, 3, 1.0 / 8, 0, cv::BORDER_REPLICATE);
  cv::Sobel(grey, gy, CV_32F, 0, 1, 3, 1.0 / 8, 0, cv::BORDER_REPLICATE);
  std::array<float, kC> cs, sn;
  for (int b = 0; b < kC; ++b) {
    cs[size_t(b)] = float(std::cos(b * std::numbers::pi / kC));
    sn[size_t(b)] = float(std::sin(b * std::numbers::pi / kC));
  }
  cv::Mat raw = Scratch(&raw_buf, grey.size()), tmp = Scratch(&tmp_buf, grey.size());
  for (int y = 0; y < H; ++y) {
    const float* x1 = gx.ptr<float>(y);
    const float* y1 = gy.ptr<float>(y);
    float* o = raw.ptr<float>(y);
    for (int x = 0; x < W; ++x, o += kC) {
      for (int b = 0; b < kC; ++b) o[b] = std::abs(cs[size_t(b)] * x1[x] + sn[size_t(b)] * y1[x]);
    }
  }
  // Ye et al. smooth each channel with a Gaussian (sigma 0.8 px) before normalising; its
  // 3-tap form holds 90 % of the weight. Separable, on the interleaved channels.
  const float w1 = float(std::exp(-1 / (2 * 0.8 * 0.8)));
  const float k0 = 1 / (1 + 2 * w1), k1 = w1 / (1 + 2 * w1);
  for (int y = 0; y < H; ++y) {
    const float* p = raw.ptr<float>(y);
    float* o = tmp.ptr<float>(y);
    for (int x = 0; x < W; ++x) {
      const float* l = p + std::max(x - 1, 0) * kC;
      const float* c = p + x * kC;
      const float* r = p + std::min(x + 1, W - 1) * kC;
      for (int b = 0; b < kC; ++b) o[x * kC + b] = k0 * c[b] + k1 * (l[b] + r[b]);
    }
  }
  for (int y = 0; y < H; ++y) {
    const float* u = tmp.ptr<float>(std::max(y - 1, 0));
    const float* c = tmp.ptr<float>(y);
    const float* d = tmp.ptr<float>(std::min(y + 1, H - 1));
    float* o = raw.ptr<float>(y);
    for (int i = 0; i < W * kC; ++i) o[i] = k0 * c[i] + k1 * (u[i] + d[i]);
  }
  ok.release();
  if (!valid.empty()) {
    // Zero where the image is not: the pixel and its Sobel and Gaussian support.
    cv::erode(valid != 0, ok, cv::Mat(), cv::Point(-1, -1), kOrientedGradientsReach);
  }
  if (out->size() != grey.size() || out->type() != CV_32FC(kC))
    out->create(grey.size(), CV_32FC(kC));
  // Across direction, [1 2 1] / 4 (the directions wrap: 0 and pi are one line); then unit
  // length, with the floor.
  const float floor = float(contrast_floor);
  for (int y = 0; y < H; ++y) {
    const float* in = raw.ptr<float>(y);
    float* o = out->ptr<float>(y);
    const uint8_t* m = ok.empty() ? nullptr : ok.ptr<uint8_t>(y);
    for (int x = 0; x < W; ++x, in += kC, o += kC) {
      if (m && !m[x]) {
        for (int b = 0; b < kC; ++b) o[b] = 0;
        continue;
      }
      float v[kC];
      float n2 = 0;
      v[0] = 0.25f * in[kC - 1] + 0.5f * in[0] + 0.25f * in[1];
      for (int b = 1; b < kC - 1; ++b) v[b] = 0.25f * in[b - 1] + 0.5f * in[b] + 0.25f * in[b + 1];
      v[kC - 1] = 0.25f * in[kC - 2] + 0.5f * in[kC - 1] + 0.25f * in[0];
      for (int b = 0; b < kC; ++b) n2 += v[b] * v[b];
      const float inv = 1 / (std::sqrt(n2) + floor);
      for (int b = 0; b < kC; ++b) o[b] = v[b] * inv;
    }
  }
  HandOutSupport(ok, grey.size(), support);
}

void HandOutSupport(const cv::Mat& eroded, cv::Size size, cv::Mat* support) {
  if (!support) return;
  if (eroded.empty()) {
    support->create(size, CV_8U);
    support->setTo(255);
  } else {
    eroded.copyTo(*support);
  }
}

}  // namespace navmark::features
