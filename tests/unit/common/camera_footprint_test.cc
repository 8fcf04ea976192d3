#include "common/camera_footprint.h"

#include <gtest/gtest.h>

#include <cmath>

namespace navmark::common {
namespace {

TEST(NadirGsd, IsHeightOverFocalLength) {
  PinholeIntrinsics k{2000, 2000, 512, 512, 1024, 1024};
  auto g = NadirGsd(k, 1000);
  ASSERT_TRUE(g.ok());
  EXPECT_NEAR(*g, 0.5, 1e-6);
  EXPECT_NEAR(PixelAngle(k), std::atan(1.0 / 2000), 1e-15);
  // Eq. 55: IFOV = GSD x (M, N).
  auto f = NadirFootprint(k, 1000);
  ASSERT_TRUE(f.ok());
  EXPECT_NEAR(f->width_m, 512, 1e-6);
  EXPECT_NEAR(f->height_m, 512, 1e-6);
}

TEST(NadirGsd, RejectsBadInput) {
  PinholeIntrinsics k{2000, 2000, 512, 512, 1024, 1024};
  EXPECT_FALSE(NadirGsd(k, -5).ok());
  EXPECT_FALSE(NadirGsd(k, NAN).ok());
  k.fx = 0;
  EXPECT_FALSE(NadirGsd(k, 100).ok());
}

}  // namespace
}  // namespace navmark::common
