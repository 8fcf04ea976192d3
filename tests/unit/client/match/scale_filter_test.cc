#include "client/match/scale_filter.h"

#include <gtest/gtest.h>

namespace navmark::client::match {
namespace {

TEST(ScaleFilter, LandmarkWindowSpansGsdToIfov) {
  // 1024 x 768 px, f = 2000 px, 1500 m above terrain: GSD 0.75 m, footprint 768 x 576 m.
  common::PinholeIntrinsics k{2000, 2000, 512, 384, 1024, 768};
  auto w = ResolvableLandmarkScales(k, 1500, 8);
  ASSERT_TRUE(w.ok());
  EXPECT_NEAR(w->min_m, 0.75 * 8, 1e-6);
  EXPECT_NEAR(w->max_m, 576, 1e-6);
  // Twice as high: everything doubles.
  auto w2 = ResolvableLandmarkScales(k, 3000, 8);
  EXPECT_NEAR(w2->min_m, 2 * w->min_m, 1e-6);
  EXPECT_FALSE(ResolvableLandmarkScales(k, 1500, 0).ok());
  EXPECT_FALSE(ResolvableLandmarkScales(k, -1, 8).ok());
}

TEST(ScaleFilter, DropsImageKeypointsFinerThanTheDatabase) {
  // The seed's case (§5.5.5): frames at 0.23 m GSD, database finest scale 0.5 m x 12 px = 6 m.
  const std::vector<float> sizes = {12, 20, 26, 40, 100};
  const auto keep = KeypointsNotFinerThanDatabase(sizes, 0.23, 6.0);
  EXPECT_EQ(keep, (std::vector<bool>{false, false, false, true, true}));  // 26 px = 5.98 m < 6
}

}  // namespace
}  // namespace navmark::client::match
