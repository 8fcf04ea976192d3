#include "server/compare/template_offset.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "support/test_files.h"

namespace navmark::server::compare {
namespace {

constexpr double kGsd = 4;  // m per pixel of the ground image and of every template

// Templates cut from one ground image (north-up, kGsd per pixel, its pixel (0, 0)'s centre at
// east 0, north 0) at every `step` pixels, stored `shift` (north, east, m) from where they were
// cut: a source whose registration is off by `shift`.
struct Source {
  std::vector<std::vector<uint8_t>> patches;
  std::vector<PlacedTemplate> placed;
};

Source Cut(const cv::Mat& ground, int step, Eigen::Vector2d shift_ne, int first = 8) {
  Source s;
  for (int y = first; y + 32 + first <= ground.rows; y += step) {
    for (int x = first; x + 32 + first <= ground.cols; x += step) {
      std::vector<uint8_t> p(32 * 32);
      for (int v = 0; v < 32; ++v) {
        for (int u = 0; u < 32; ++u) p[size_t(v * 32 + u)] = ground.at<uint8_t>(y + v, x + u);
      }
      s.patches.push_back(std::move(p));
      // The patch's centre is at its pixel coordinate 15.5.
      const Eigen::Vector2d en((x + 15.5) * kGsd + shift_ne.y(), -(y + 15.5) * kGsd + shift_ne.x());
      s.placed.push_back({en, kGsd, nullptr});
    }
  }
  for (size_t i = 0; i < s.placed.size(); ++i) s.placed[i].patch = s.patches[i].data();
  return s;
}

// B's templates whose footprints come near a's.
std::vector<PlacedTemplate> Around(const PlacedTemplate& a, const Source& b) {
  std::vector<PlacedTemplate> out;
  for (const auto& t : b.placed) {
    if ((t.east_north - a.east_north).cwiseAbs().maxCoeff() < 40 * kGsd) out.push_back(t);
  }
  return out;
}

class TemplateOffsetTest : public ::testing::Test {
 protected:
  cv::Mat ground_ = testing::MakeTexture(400, 400, 5);
};

TEST_F(TemplateOffsetTest, RecoversAShiftOfSourceBToAFractionOfAPixel) {
  const Eigen::Vector2d shift(5.3, -7.9);  // m: 1.3 and 2.0 pixels
  const Source a = Cut(ground_, 48, {0, 0}, 40);
  const Source b = Cut(ground_, 16, shift);
  std::vector<TemplateOffset> offsets;
  for (const auto& t : a.placed) {
    if (auto m = MeasureTemplateOffset(t, Around(t, b))) offsets.push_back(*m);
  }
  ASSERT_GE(offsets.size(), a.placed.size() * 8 / 10);
  for (const auto& o : offsets) {
    EXPECT_NEAR(o.north_east.x(), shift.x(), 0.25 * kGsd);
    EXPECT_NEAR(o.north_east.y(), shift.y(), 0.25 * kGsd);
    EXPECT_GT(o.score, 0.8);
  }
  const OffsetSummary s = Summarise(offsets);
  EXPECT_NEAR(s.north_east.x(), shift.x(), 0.1 * kGsd);
  EXPECT_NEAR(s.north_east.y(), shift.y(), 0.1 * kGsd);
  EXPECT_LT(s.spread.maxCoeff(), 0.15 * kGsd);
}

TEST_F(TemplateOffsetTest, ASourceAgainstItselfIsNotOffset) {
  // B's templates on another grid than A's: the mosaic, not the grid, is what is compared.
  const Source a = Cut(ground_, 48, {0, 0}, 40);
  const Source b = Cut(ground_, 16, {0, 0}, 13);
  std::vector<TemplateOffset> offsets;
  for (const auto& t : a.placed) {
    if (auto m = MeasureTemplateOffset(t, Around(t, b))) offsets.push_back(*m);
  }
  ASSERT_FALSE(offsets.empty());
  const OffsetSummary s = Summarise(offsets);
  EXPECT_LT(s.north_east.cwiseAbs().maxCoeff(), 0.05 * kGsd);
}

TEST_F(TemplateOffsetTest, NoMeasurementWithoutCoverStructureOrWithinTheRadius) {
  const Source a = Cut(ground_, 48, {0, 0}, 40);
  const PlacedTemplate& t = a.placed[a.placed.size() / 2];
  // Nothing of B around it.
  EXPECT_FALSE(MeasureTemplateOffset(t, {}).has_value());
  // A flat template of A matches nothing.
  std::vector<uint8_t> flat(32 * 32, 90);
  PlacedTemplate f = t;
  f.patch = flat.data();
  const Source b = Cut(ground_, 16, {0, 0});
  EXPECT_FALSE(MeasureTemplateOffset(f, Around(t, b)).has_value());
  // B off by more than the radius looked for: no measurement, not a small wrong one.
  const Source far = Cut(ground_, 16, {0, 60});
  OffsetOptions o;
  o.radius_m = 30;
  const auto m = MeasureTemplateOffset(t, Around(t, far), o);
  EXPECT_FALSE(m.has_value()) << "a wrong offset within the radius: " << m->north_east.transpose();
}

TEST(SummariseTest, TheMedianAndSpreadIgnoreAThirdOfWildOffsets) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 0.5);
  std::uniform_real_distribution<double> wild(-40, 40);
  std::vector<TemplateOffset> v;
  for (int i = 0; i < 600; ++i) {
    TemplateOffset t;
    t.north_east = i % 3 == 0 ? Eigen::Vector2d(wild(rng), wild(rng))
                              : Eigen::Vector2d(1.5 + n(rng), -2 + n(rng));
    v.push_back(t);
  }
  const OffsetSummary s = Summarise(v);
  EXPECT_EQ(s.matched, 600);
  EXPECT_NEAR(s.north_east.x(), 1.5, 0.15);
  EXPECT_NEAR(s.north_east.y(), -2, 0.15);
  // The inliers' 0.5 m, widened by the wild third but nowhere near its 23 m.
  EXPECT_GT(s.spread.minCoeff(), 0.5);
  EXPECT_LT(s.spread.maxCoeff(), 1.2);
  EXPECT_NEAR(s.sigma.x(), 1.2533 * s.spread.x() / std::sqrt(600.0), 1e-12);
  EXPECT_EQ(Summarise({}).matched, 0);
}

}  // namespace
}  // namespace navmark::server::compare
