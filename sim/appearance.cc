#include "sim/appearance.h"

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "common/number_text.h"

namespace navmark::sim {

common::Status Appearance::Validate() const {
  if (!(blur_sigma_px >= 0) || blur_sigma_px > 50) {
    return common::InvalidArgument("blur sigma must be within 0-50 px");
  }
  if (!(gain > 0) || !std::isfinite(gain)) return common::InvalidArgument("gain must be positive");
  if (!(gamma > 0) || !std::isfinite(gamma))
    return common::InvalidArgument("gamma must be positive");
  if (!std::isfinite(offset) || !std::isfinite(noise_mean)) {
    return common::InvalidArgument("offset and noise mean must be finite");
  }
  if (!(noise_sigma >= 0) || !std::isfinite(noise_sigma)) {
    return common::InvalidArgument("noise sigma must be >= 0");
  }
  if (jpeg_quality < 0 || jpeg_quality > 100) {
    return common::InvalidArgument("JPEG quality must be 1-100 (0 for none)");
  }
  return common::OkStatus();
}

std::string Appearance::Describe() const {
  std::string s = "blur " + common::ExactText(blur_sigma_px) + " px, gain " +
                  common::ExactText(gain) + ", offset " + common::ExactText(offset) + ", gamma " +
                  common::ExactText(gamma) + ", noise N(" + common::ExactText(noise_mean) + ", " +
                  common::ExactText(noise_sigma) + "^2)";
  if (jpeg_quality > 0) s += ", JPEG q" + std::to_string(jpeg_quality);
  return s;
}

cv::Mat ApplyAppearance(const cv::Mat& rendered, const Appearance& a, uint64_t seed) {
  CV_Assert(rendered.type() == CV_32F);
  cv::Mat v = rendered.clone();
  cv::patchNaNs(v, 0);
  if (a.blur_sigma_px > 0)
    cv::GaussianBlur(v, v, {0, 0}, a.blur_sigma_px, a.blur_sigma_px, cv::BORDER_REFLECT);
  if (a.gain != 1 || a.gamma != 1 || a.offset != 0) {
    for (int y = 0; y < v.rows; ++y) {
      float* r = v.ptr<float>(y);
      for (int x = 0; x < v.cols; ++x) {
        const double n = std::max(0.0f, r[x]) / 255.0;
        r[x] = float(255 * a.gain * (a.gamma == 1 ? n : std::pow(n, a.gamma)) + a.offset);
      }
    }
  }
  if (a.noise_sigma > 0 || a.noise_mean != 0) {
    // eq. 39: i~ = i + v, v ~ N(mu_r, sigma_r^2) independently per pixel.
    std::mt19937_64 rng(seed);
    std::normal_distribution<float> n(float(a.noise_mean), float(a.noise_sigma));
    for (int y = 0; y < v.rows; ++y) {
      float* r = v.ptr<float>(y);
      for (int x = 0; x < v.cols; ++x) r[x] += n(rng);
    }
  }
  cv::Mat out;
  v.convertTo(out, CV_8U);  // rounds and saturates: the quantisation
  if (a.jpeg_quality > 0) {
    std::vector<uint8_t> buf;
    cv::imencode(".jpg", out, buf, {cv::IMWRITE_JPEG_QUALITY, a.jpeg_quality});
    out = cv::imdecode(buf, cv::IMREAD_GRAYSCALE);
  }
  return out;
}

}  // namespace navmark::sim
