#include "features/feature_detector.h"

#include <gtest/gtest.h>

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
