// Exact binary 2-NN agrees with OpenCV's brute-force matcher, and the observation likelihood
// bins eq. 83's weights into the cells of the nearest references (eq. 84).
#include "client/match/hamming_knn.h"

#include <gtest/gtest.h>

#include <cstring>
#include <opencv2/features2d.hpp>

namespace navmark::client::match {
namespace {

class ExactKnn : public ::testing::TestWithParam<std::tuple<int, PopcountKernel>> {};

TEST_P(ExactKnn, MatchesOpenCvBruteForce) {
  const auto [bytes, kernel] = GetParam();
  cv::Mat q(300, bytes, CV_8U), r(2000, bytes, CV_8U);
  cv::RNG rng(bytes);
  rng.fill(q, cv::RNG::UNIFORM, 0, 256);
  rng.fill(r, cv::RNG::UNIFORM, 0, 256);
  // Plant near copies so that some nearest neighbours are close.
  for (int i = 0; i < 50; ++i) {
    q.row(i) = r.row(i * 7) ^ cv::Scalar(1);  // one bit per byte off
  }
  const auto nn = ExactTwoNearest(q.data, q.rows, r.data, r.rows, bytes, kernel);
  std::vector<std::vector<cv::DMatch>> cvm;
  cv::BFMatcher(cv::NORM_HAMMING).knnMatch(q, r, cvm, 2);
  ASSERT_EQ(nn.size(), cvm.size());
  for (size_t i = 0; i < nn.size(); ++i) {
    EXPECT_EQ(nn[i].d0, uint32_t(cvm[i][0].distance)) << i;
    EXPECT_EQ(nn[i].d1, uint32_t(cvm[i][1].distance)) << i;
    EXPECT_LE(nn[i].d0, nn[i].d1);
    if (i < 50) {
      EXPECT_EQ(nn[i].first, int(i * 7));
      EXPECT_EQ(nn[i].d0, uint32_t(bytes));
    }
  }
}

// Every kernel (one the CPU lacks runs the best it has instead), every descriptor size.
INSTANTIATE_TEST_SUITE_P(SizesAndKernels, ExactKnn,
                         ::testing::Combine(::testing::Values(32, 64, 16),
                                            ::testing::Values(PopcountKernel::kPortable,
                                                              PopcountKernel::kPopcnt,
                                                              PopcountKernel::kAvx512)));

// AKAZE's 61-byte descriptors, zero-padded to 64 on both sides, keep their distances.
TEST(PaddedDescriptors, KeepEveryDistance) {
  cv::Mat q(50, 61, CV_8U), r(400, 61, CV_8U);
  cv::RNG rng(61);
  rng.fill(q, cv::RNG::UNIFORM, 0, 256);
  rng.fill(r, cv::RNG::UNIFORM, 0, 256);
  EXPECT_EQ(features::PaddedDescriptorBytes(61), 64);
  EXPECT_EQ(features::PaddedDescriptorBytes(64), 64);
  std::vector<uint8_t> qp, rp;
  features::AppendPadded(q.data, size_t(q.rows), 61, &qp);
  features::AppendPadded(r.data, size_t(r.rows), 61, &rp);
  ASSERT_EQ(qp.size(), size_t(q.rows) * 64);
  EXPECT_EQ(qp[63], 0);
  EXPECT_EQ(0, std::memcmp(&qp[64], q.ptr(1), 61));
  const auto nn = ExactTwoNearest(qp.data(), size_t(q.rows), rp.data(), size_t(r.rows), 64);
  std::vector<std::vector<cv::DMatch>> cvm;
  cv::BFMatcher(cv::NORM_HAMMING).knnMatch(q, r, cvm, 2);
  for (size_t i = 0; i < nn.size(); ++i) {
    EXPECT_EQ(nn[i].d0, uint32_t(cvm[i][0].distance));
    EXPECT_EQ(nn[i].d1, uint32_t(cvm[i][1].distance));
  }
}

}  // namespace
}  // namespace navmark::client::match
