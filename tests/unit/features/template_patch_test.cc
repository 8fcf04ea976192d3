// Template landmarks as ingest cuts them, and the oriented-gradient channels they are matched
// by: a template is the ground around its keypoint at the template GSD, one per cell, only
// where the image is valid and structured; the channels do not see a brightness inversion.
#include "features/template_patch.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "features/oriented_gradients.h"
#include "support/test_files.h"

namespace navmark::features {
namespace {

TEST(ExtractTemplates, EachTemplateIsTheGroundAroundItsKeypoint) {
  const cv::Mat img = testing::MakeTexture(800, 600, 3);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  TemplateOptions o;  // 4 m templates (the default over finer images), one per 64 m
  ASSERT_TRUE(ExtractTemplates(img, cv::Mat(), 1.0, o, &kps, &desc).ok());
  // 800 x 600 m in 64 m cells: at most 13 x 10, and the texture fills most of them.
  EXPECT_GT(kps.size(), 60u);
  EXPECT_LE(kps.size(), 130u);
  ASSERT_EQ(desc.rows, int(kps.size()));
  ASSERT_EQ(desc.cols, kTemplateSide * kTemplateSide);
  cv::Mat small;
  cv::resize(img, small, cv::Size(200, 150), 0, 0, cv::INTER_AREA);
  size_t checked = 0;
  for (size_t i = 0; i < kps.size(); ++i) {
    EXPECT_FLOAT_EQ(kps[i].size, 128.0f);  // 32 template pixels of 4 source pixels
    // The keypoint is the patch's centre: around there, the ground correlates best with the
    // template exactly there (the stretch to 8 bits clips a little, so not quite 1).
    const int x = int(std::lround((kps[i].pt.x + 0.5) / 4)) - 16;
    const int y = int(std::lround((kps[i].pt.y + 0.5) / 4)) - 16;
    ASSERT_GE(x, 0);
    ASSERT_GE(y, 0);
    ASSERT_LE(x + 32, small.cols);
    ASSERT_LE(y + 32, small.rows);
    if (x < 2 || y < 2 || x + 34 > small.cols || y + 34 > small.rows) continue;  // at the edge
    ++checked;
    cv::Mat score;
    cv::matchTemplate(small(cv::Rect(x - 2, y - 2, 36, 36)), desc.row(int(i)).reshape(1, 32), score,
                      cv::TM_CCOEFF_NORMED);
    cv::Point best;
    double top = 0;
    cv::minMaxLoc(score, nullptr, &top, nullptr, &best);
    EXPECT_EQ(best, cv::Point(2, 2)) << "template " << i;
    EXPECT_GT(top, 0.97) << "template " << i;
  }
  EXPECT_GT(checked, kps.size() / 2);
}

// Where the template is cut must be where its keypoint says, also when the block's GSD is a
// hair off the template's (UTM's scale factor over a large source) or its size does not divide
// into whole template pixels: the keypoints follow the resampling's own scale. Before, both
// drifted across the block, by 0.8 px at the far side of a 2144 px block, which put the
// landmarks of one block 5 m from the next one's.
TEST(ExtractTemplates, KeypointsFollowTheResamplingAcrossAWideBlock) {
  const cv::Mat img = testing::MakeTexture(2144, 200, 5);
  struct Case {
    double source_gsd, template_gsd;
  };
  for (const Case c : {Case{5.0, 5.0004}, Case{4.0, 5.0}}) {
    TemplateOptions o;
    o.gsd_m = c.template_gsd;
    std::vector<cv::KeyPoint> kps;
    cv::Mat desc;
    ASSERT_TRUE(ExtractTemplates(img, cv::Mat(), c.source_gsd, o, &kps, &desc).ok());
    ASSERT_GT(kps.size(), 20u);
    const cv::Size size(int(std::lround(img.cols * c.source_gsd / c.template_gsd)),
                        int(std::lround(img.rows * c.source_gsd / c.template_gsd)));
    cv::Mat small = img;
    if (size != img.size()) cv::resize(img, small, size, 0, 0, cv::INTER_AREA);
    const double sx = double(size.width) / img.cols, sy = double(size.height) / img.rows;
    double far = 0;
    for (size_t i = 0; i < kps.size(); ++i) {
      // The patch's corner in the resampled block, from the keypoint: a whole pixel.
      const double x = (kps[i].pt.x + 0.5) * sx - 16, y = (kps[i].pt.y + 0.5) * sy - 16;
      EXPECT_NEAR(x, std::round(x), 1e-3) << c.source_gsd << " template " << i;
      EXPECT_NEAR(y, std::round(y), 1e-3) << c.source_gsd << " template " << i;
      const int ix = int(std::round(x)), iy = int(std::round(y));
      if (ix < 2 || iy < 2 || ix + 34 > small.cols || iy + 34 > small.rows) continue;
      cv::Mat score;
      cv::matchTemplate(small(cv::Rect(ix - 2, iy - 2, 36, 36)), desc.row(int(i)).reshape(1, 32),
                        score, cv::TM_CCOEFF_NORMED);
      cv::Point best;
      cv::minMaxLoc(score, nullptr, nullptr, nullptr, &best);
      EXPECT_EQ(best, cv::Point(2, 2)) << c.source_gsd << " template " << i;
      far = std::max(far, double(kps[i].pt.x));
    }
    EXPECT_GT(far, 1500) << "the far side of the block was checked";
  }
}

TEST(ExtractTemplates, FlatOrMaskedGroundGivesNone) {
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  ASSERT_TRUE(
      ExtractTemplates(cv::Mat(400, 400, CV_8U, cv::Scalar(90)), cv::Mat(), 1.0, {}, &kps, &desc)
          .ok());
  EXPECT_TRUE(kps.empty());
  // Only the left half valid: every template lies wholly in it.
  const cv::Mat img = testing::MakeTexture(400, 400, 4);
  cv::Mat mask(400, 400, CV_8U, cv::Scalar(0));
  mask(cv::Rect(0, 0, 200, 400)).setTo(255);
  ASSERT_TRUE(ExtractTemplates(img, mask, 1.0, {}, &kps, &desc).ok());
  ASSERT_FALSE(kps.empty());
  for (const auto& k : kps) EXPECT_LE(k.pt.x + k.size / 2, 200.5f);
}

TEST(ExtractTemplates, RefusesASourceCoarserThanItsTemplates) {
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  TemplateOptions four;
  four.gsd_m = 4;
  const auto s =
      ExtractTemplates(testing::MakeTexture(200, 200, 5), cv::Mat(), 10.0, four, &kps, &desc);
  EXPECT_EQ(s.code(), common::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("coarser than the template GSD"), std::string::npos) << s.message();
  TemplateOptions bad;
  bad.spacing_m = 1;
  EXPECT_FALSE(bad.Validate().ok());
}

TEST(OrientedGradients, SeeStructureNotBrightness) {
  const cv::Mat img = testing::MakeTexture(120, 100, 6);
  cv::Mat inverted = 255 - img;
  const auto a = OrientedGradients(img);
  const auto b = OrientedGradients(inverted);
  double worst = 0, norm_err = 0;
  int textured = 0;
  for (int y = 3; y < 97; ++y) {
    for (int x = 3; x < 117; ++x) {
      double n2 = 0;
      const float* pa = a.ptr<float>(y) + x * kGradientChannels;
      const float* pb = b.ptr<float>(y) + x * kGradientChannels;
      for (int c = 0; c < kGradientChannels; ++c) {
        worst = std::max(worst, double(std::abs(pa[c] - pb[c])));
        n2 += pa[c] * pa[c];
      }
      // Strong gradients: the vector is nearly unit length.
      if (n2 > 0.81) ++textured, norm_err = std::max(norm_err, std::abs(std::sqrt(n2) - 1));
    }
  }
  EXPECT_LT(worst, 1e-5);
  EXPECT_GT(textured, 1000);
  EXPECT_LT(norm_err, 0.1);
  // A masked pixel has no channels.
  cv::Mat valid(100, 120, CV_8U, cv::Scalar(255));
  valid(cv::Rect(50, 50, 10, 10)).setTo(0);
  const auto m = OrientedGradients(img, valid);
  ASSERT_EQ(m.type(), CV_32FC(kGradientChannels));
  for (int c = 0; c < kGradientChannels; ++c)
    EXPECT_EQ(m.ptr<float>(55)[55 * kGradientChannels + c], 0.0f);
}

}  // namespace
}  // namespace navmark::features
