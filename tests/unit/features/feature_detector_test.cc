#include "features/feature_detector.h"

#include <gtest/gtest.h>

#include <cmath>

#include "features/descriptor_padding.h"
#include "support/test_files.h"

namespace navmark::features {
namespace {
using common::DescriptorKind;

// The aircraft's frame features and ingest's detector must describe an image identically, or
// a database would not match its own imagery.
TEST(FeatureDetector, FrameFeaturesAreIngestsForEveryBinaryKind) {
  const cv::Mat img = testing::MakeTexture(640, 480, 7);
  for (DescriptorKind kind :
       {DescriptorKind::kBrisk, DescriptorKind::kOrb, DescriptorKind::kAkaze}) {
    SCOPED_TRACE(std::string(common::Name(kind)));
    auto det = FeatureDetector::Create(kind, 700);
    ASSERT_TRUE(det.ok());
    std::vector<cv::KeyPoint> kps;
    cv::Mat desc;
    ASSERT_TRUE(det->DetectAndDescribe(img, cv::Mat(), &kps, &desc).ok());
    ASSERT_GT(kps.size(), 50u);
    EXPECT_EQ(desc.cols, common::Info(kind).bytes);
    auto frame = DetectFrameFeatures(img, kind, 700);
    ASSERT_TRUE(frame.ok()) << frame.status().ToString();
    ASSERT_EQ(frame->keypoints.size(), kps.size());
    for (size_t i = 0; i < kps.size(); ++i) {
      EXPECT_EQ(frame->keypoints[i].pt, kps[i].pt);
      EXPECT_EQ(frame->keypoints[i].size, kps[i].size);
    }
    EXPECT_EQ(cv::norm(frame->descriptors, desc, cv::NORM_HAMMING), 0);
    EXPECT_GE(frame->extract_ms, 0);
  }
}

// Dark and bright Gaussian blobs of 1.5-5.5 px at known sub-pixel centres on a grid (pixel
// centres at integers, as OpenCV's keypoints).
cv::Mat BlobImage(int width, int height, std::vector<cv::Point2d>* centres) {
  cv::Mat img(height, width, CV_32F, cv::Scalar(128));
  uint64_t state = 1;
  const auto uniform = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return double(state >> 11) / double(1ULL << 53);
  };
  for (int gy = 1; gy < height / 48; ++gy) {
    for (int gx = 1; gx < width / 48; ++gx) {
      const double s = 1.5 + 4 * uniform();
      const double x = 48 * gx + 8 * (uniform() - 0.5), y = 48 * gy + 8 * (uniform() - 0.5);
      const double a = uniform() < 0.5 ? -90 : 90;
      centres->push_back({x, y});
      for (int r = std::max(0, int(y - 4 * s)); r <= std::min(height - 1, int(y + 4 * s) + 1);
           ++r) {
        for (int c = std::max(0, int(x - 4 * s)); c <= std::min(width - 1, int(x + 4 * s) + 1);
             ++c) {
          const double d2 = (c - x) * (c - x) + (r - y) * (r - y);
          img.at<float>(r, c) += float(a * std::exp(-d2 / (2 * s * s)));
        }
      }
    }
  }
  cv::Mat grey;
  img.convertTo(grey, CV_8U);
  return grey;
}

// OpenCV's BRISK alone puts keypoints 0.26-0.70 px left of and above the blobs' centres on
// average over these sizes (its pyramid's layers do not divide them evenly); the detector
// pads the image so that they do.
// ORB's levels put theirs 0.5 px left of and above on average (see PlaceOrbLevels); AKAZE's lie
// on the blobs as OpenCV gives them.
TEST(FeatureDetector, KeypointsLieOnTheBlobsWhateverTheImageSize) {
  for (const DescriptorKind kind :
       {DescriptorKind::kBrisk, DescriptorKind::kOrb, DescriptorKind::kAkaze})
    for (const cv::Size size : {cv::Size(640, 480), cv::Size(934, 724), cv::Size(1001, 763)}) {
      SCOPED_TRACE(std::string(common::Name(kind)) + " " + std::to_string(size.width) + " x " +
                   std::to_string(size.height));
      auto det = FeatureDetector::Create(kind, 5000, kind == DescriptorKind::kAkaze ? 0 : 20);
      ASSERT_TRUE(det.ok());
      std::vector<cv::Point2d> centres;
      const cv::Mat img = BlobImage(size.width, size.height, &centres);
      std::vector<cv::KeyPoint> kps;
      cv::Mat desc;
      ASSERT_TRUE(det->DetectAndDescribe(img, cv::Mat(), &kps, &desc).ok());
      ASSERT_EQ(desc.rows, static_cast<int>(kps.size()));
      cv::Point2d sum(0, 0);
      int n = 0;
      for (const cv::KeyPoint& k : kps) {
        // Every descriptor was taken from the image, none from the padding.
        EXPECT_LT(k.pt.x + 0.92 * k.size, size.width);
        EXPECT_LT(k.pt.y + 0.92 * k.size, size.height);
        double best = 1e9;
        cv::Point2d d;
        for (const auto& c : centres) {
          const cv::Point2d e(k.pt.x - c.x, k.pt.y - c.y);
          if (cv::norm(e) < best) best = cv::norm(e), d = e;
        }
        if (best < 3) sum += d, ++n;
      }
      ASSERT_GT(n, 80);
      EXPECT_LT(std::abs(sum.x / n), 0.2);
      EXPECT_LT(std::abs(sum.y / n), 0.2);
    }
}

TEST(FeatureDetector, SiftFramesHaveNoBinaryFeatures) {
  auto frame = DetectFrameFeatures(testing::MakeTexture(200, 200, 1), DescriptorKind::kSift);
  ASSERT_TRUE(frame.ok());
  EXPECT_TRUE(frame->keypoints.empty());
}

TEST(FeatureDetector, OrbHonoursItsCount) {
  const cv::Mat img = testing::MakeTexture(640, 480, 3);
  auto few = DetectFrameFeatures(img, DescriptorKind::kOrb, 500);
  auto many = DetectFrameFeatures(img, DescriptorKind::kOrb, 2000);
  ASSERT_TRUE(few.ok() && many.ok());
  EXPECT_LE(few->keypoints.size(), 500u);
  EXPECT_GT(many->keypoints.size(), few->keypoints.size());
}

// A lower threshold finds more keypoints for every kind; 0 is OpenCV's default, which the
// aircraft's frame features use.
TEST(FeatureDetector, LowerThresholdFindsMoreAndZeroIsTheDefault) {
  const cv::Mat img = testing::MakeTexture(640, 480, 5);
  struct Case {
    DescriptorKind kind;
    double low;
  };
  for (const Case c : {Case{DescriptorKind::kBrisk, 10}, Case{DescriptorKind::kOrb, 8},
                       Case{DescriptorKind::kAkaze, 0.0002}, Case{DescriptorKind::kSift, 0.01}}) {
    SCOPED_TRACE(std::string(common::Name(c.kind)));
    auto count = [&](double t) {
      auto det = FeatureDetector::Create(c.kind, 100000, t);
      EXPECT_TRUE(det.ok()) << det.status().ToString();
      std::vector<cv::KeyPoint> kps;
      cv::Mat desc;
      EXPECT_TRUE(det->DetectAndDescribe(img, cv::Mat(), &kps, &desc).ok());
      return kps.size();
    };
    const size_t by_default = count(0);
    EXPECT_EQ(count(DefaultThreshold(c.kind)), by_default);
    EXPECT_GT(count(c.low), by_default);
  }
  EXPECT_FALSE(FeatureDetector::Create(DescriptorKind::kBrisk, 0, 0.5).ok());
  EXPECT_FALSE(FeatureDetector::Create(DescriptorKind::kBrisk, 0, 300).ok());
  EXPECT_FALSE(FeatureDetector::Create(DescriptorKind::kAkaze, 0, 1.5).ok());
  EXPECT_FALSE(FeatureDetector::Create(DescriptorKind::kSift, 0, -0.1).ok());
  EXPECT_FALSE(ValidateThreshold(DescriptorKind::kTemplate, 5).ok());
}

TEST(DescriptorPadding, PadsToWholeWordsWithZeros) {
  EXPECT_EQ(PaddedDescriptorBytes(61), 64);
  EXPECT_EQ(PaddedDescriptorBytes(64), 64);
  EXPECT_EQ(PaddedDescriptorBytes(32), 32);
  const std::vector<uint8_t> rows(2 * 61, 0xff);
  std::vector<uint8_t> out{7};
  AppendPadded(rows.data(), 2, 61, &out);
  ASSERT_EQ(out.size(), 1u + 2 * 64);
  EXPECT_EQ(out[0], 7);
  for (int r = 0; r < 2; ++r) {
    for (int b = 0; b < 64; ++b) EXPECT_EQ(out[1 + r * 64 + b], b < 61 ? 0xff : 0) << r << " " << b;
  }
}

}  // namespace
}  // namespace navmark::features
