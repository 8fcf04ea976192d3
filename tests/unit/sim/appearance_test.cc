// The camera's photometric model does what eq. 38-39 and the PSF say: additive Gaussian noise
// of the stated mean and spread, a blur that removes fine detail, gain and gamma as written,
// and bad settings refused.
#include "sim/appearance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace navmark::sim {
namespace {

TEST(Appearance, NoiseHasTheStatedMeanAndSpread) {
  cv::Mat flat(400, 400, CV_32F, cv::Scalar(100));
  Appearance a;
  a.noise_mean = 2;
  a.noise_sigma = 6;
  const cv::Mat out = ApplyAppearance(flat, a, 7);
  cv::Mat diff;
  out.convertTo(diff, CV_32F);
  diff -= 100;
  cv::Scalar mean, sd;
  cv::meanStdDev(diff, mean, sd);
  EXPECT_NEAR(mean[0], 2, 0.05);
  // Quantisation adds 1/12 grey level^2 of variance.
  EXPECT_NEAR(sd[0], std::sqrt(36 + 1.0 / 12), 0.05);
  // Same seed, same noise; another seed, other noise.
  EXPECT_EQ(cv::countNonZero(ApplyAppearance(flat, a, 7) != out), 0);
  EXPECT_GT(cv::countNonZero(ApplyAppearance(flat, a, 8) != out), 1000);
}

TEST(Appearance, BlurGainGammaAndJpeg) {
  cv::Mat checker(256, 256, CV_32F);
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 256; ++x) checker.at<float>(y, x) = ((x / 2 + y / 2) % 2) ? 200.f : 50.f;
  Appearance blur;
  blur.blur_sigma_px = 2;
  cv::Scalar m0, s0, m1, s1;
  cv::meanStdDev(checker, m0, s0);
  cv::meanStdDev(ApplyAppearance(checker, blur, 1), m1, s1);
  EXPECT_NEAR(m1[0], m0[0], 1);   // a PSF keeps the mean
  EXPECT_LT(s1[0], 0.1 * s0[0]);  // and wipes out 2 px detail

  cv::Mat grey(10, 10, CV_32F, cv::Scalar(127.5));
  Appearance g;
  g.gain = 1.2;
  g.gamma = 2;
  g.offset = 3;
  // 255 * 1.2 * 0.5^2 + 3 = 79.5 -> 80 after rounding
  EXPECT_EQ(ApplyAppearance(grey, g, 1).at<uint8_t>(5, 5), 80);

  Appearance j;
  j.jpeg_quality = 10;
  const cv::Mat q = ApplyAppearance(checker, j, 1);
  EXPECT_GT(cv::norm(q, ApplyAppearance(checker, {}, 1), cv::NORM_L1), 1000);

  // No data renders black.
  cv::Mat nan(4, 4, CV_32F, cv::Scalar(std::nanf("")));
  EXPECT_EQ(cv::countNonZero(ApplyAppearance(nan, {}, 1)), 0);
}

TEST(Appearance, RefusesNonsense) {
  Appearance a;
  EXPECT_TRUE(a.Validate().ok());
  a.gain = 0;
  EXPECT_FALSE(a.Validate().ok());
  a = {};
  a.noise_sigma = -1;
  EXPECT_FALSE(a.Validate().ok());
  a = {};
  a.jpeg_quality = 101;
  EXPECT_FALSE(a.Validate().ok());
  a = {};
  a.blur_sigma_px = std::nan("");
  EXPECT_FALSE(a.Validate().ok());
}

}  // namespace
}  // namespace navmark::sim
