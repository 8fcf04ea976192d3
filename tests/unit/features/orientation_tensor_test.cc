// The double-angle orientation channels: an edge and the same edge with its contrast reversed
// are one vector, edges at right angles are opposite ones, 45 degrees apart orthogonal; unit
// length on a clear edge, zero on flat ground and where the image is not.
#include "features/orientation_tensor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "features/channel_kind.h"
#include "features/oriented_gradients.h"

namespace navmark::features {
namespace {

constexpr int kC = kGradientChannels;

// A 64 x 64 image, dark on one side of a line through its centre at `deg` from the x axis and
// bright on the other, the step smooth over about 2 px as a camera's (a pixel-sharp staircase
// bends the gradient at every step).
cv::Mat Edge(double deg, bool inverted = false) {
  cv::Mat img(64, 64, CV_8U);
  const double t = deg * std::numbers::pi / 180;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const double d = -(x - 31.5) * std::sin(t) + (y - 31.5) * std::cos(t);
      img.at<uint8_t>(y, x) =
          cv::saturate_cast<uint8_t>(130 + (inverted ? -70 : 70) * std::tanh(d));
    }
  return img;
}

// The channels at the centre pixel (on the edge).
std::vector<float> AtCentre(const cv::Mat& ch) {
  const float* p = ch.ptr<float>(32) + 32 * kC;
  return std::vector<float>(p, p + kC);
}
double Dot(const std::vector<float>& a, const std::vector<float>& b) {
  double d = 0;
  for (int c = 0; c < kC; ++c) d += double(a[size_t(c)]) * b[size_t(c)];
  return d;
}

cv::Mat Channels(const cv::Mat& img, const cv::Mat& valid = cv::Mat()) {
  cv::Mat out;
  OrientationTensor(img, valid, 2.0, &out);
  return out;
}

TEST(OrientationTensor, AReversedContrastIsTheSameVector) {
  for (const double deg : {0.0, 30.0, 75.0}) {
    const auto a = AtCentre(Channels(Edge(deg)));
    const auto b = AtCentre(Channels(Edge(deg, true)));
    EXPECT_NEAR(Dot(a, a), 1.0, 0.02) << deg;  // a clear edge: unit length
    EXPECT_NEAR(Dot(a, b), 1.0, 0.02) << deg;
  }
  // CFOG's channels see the reversed edge as the same too (both are blind to brightness), but
  // not as an orientation: they stay positive.
  const cv::Mat cfog = OrientedGradients(Edge(30));
  for (float v : AtCentre(cfog)) EXPECT_GE(v, 0.0f);
}

TEST(OrientationTensor, AnglesAreDoubled) {
  const auto e0 = AtCentre(Channels(Edge(0)));
  EXPECT_NEAR(Dot(e0, AtCentre(Channels(Edge(90)))), -1.0, 0.02);  // at right angles: opposite
  EXPECT_NEAR(Dot(e0, AtCentre(Channels(Edge(45)))), 0.0, 0.05);   // 45 degrees: orthogonal
  EXPECT_NEAR(Dot(e0, AtCentre(Channels(Edge(180)))), 1.0, 0.02);  // the same line
}

TEST(OrientationTensor, FlatGroundAndMaskedPixelsAreZero) {
  const cv::Mat flat(64, 64, CV_8U, cv::Scalar(120));
  const auto f = AtCentre(Channels(flat));
  EXPECT_NEAR(Dot(f, f), 0.0, 1e-12);
  cv::Mat valid(64, 64, CV_8U, cv::Scalar(255));
  valid(cv::Rect(28, 28, 8, 8)) = 0;
  const cv::Mat m = Channels(Edge(0), valid);
  ASSERT_EQ(m.type(), CV_32FC(kC));
  const auto c = AtCentre(m);
  EXPECT_EQ(Dot(c, c), 0.0);
  // Away from the mask the edge is seen.
  const float* p = m.ptr<float>(32) + 5 * kC;
  double n2 = 0;
  for (int k = 0; k < kC; ++k) n2 += double(p[k]) * p[k];
  EXPECT_GT(n2, 0.9);
}

TEST(ChannelKind, NamesParseBackAndAnUnknownNameSaysTheChoices) {
  for (const auto k : {ChannelKind::kCfog, ChannelKind::kOrientation}) {
    const auto parsed = ParseChannelKind(ChannelKindName(k));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(*parsed, k);
  }
  const auto bad = ParseChannelKind("hog");
  EXPECT_EQ(bad.status().code(), common::StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("cfog"), std::string::npos);
  EXPECT_NE(bad.status().message().find("orientation"), std::string::npos);
  // ChannelImage is the kind's own function.
  const cv::Mat img = Edge(20);
  const cv::Mat a = ChannelImage(ChannelKind::kOrientation, img);
  EXPECT_EQ(cv::norm(a, Channels(img), cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(ChannelImage(ChannelKind::kCfog, img), OrientedGradients(img), cv::NORM_INF),
            0.0);
}

}  // namespace
}  // namespace navmark::features
