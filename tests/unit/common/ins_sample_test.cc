// Interpolating an INS sample: angles the short way round (yaw across north, longitude across
// the antimeridian), the rest linearly, b itself at the end, dvar left to the caller (b's).
#include "common/ins_sample.h"

#include <gtest/gtest.h>

namespace navmark::common {
namespace {

TEST(InsSample, InterpolatesTheShortWayRound) {
  InsSample a, b;
  a.lat_deg = 10, b.lat_deg = 11;
  a.lon_deg = 179.5, b.lon_deg = -179.5;
  a.yaw_deg = 350, b.yaw_deg = 10;
  a.roll_deg = -2, b.roll_deg = 4;
  a.var_n_m2 = 4, b.var_n_m2 = 8;
  a.sigma_yaw_deg = 0.1, b.sigma_yaw_deg = 0.3;
  b.dvar_n_m2 = 0.5;
  const InsSample m = Interpolate(a, b, 0.25);
  EXPECT_DOUBLE_EQ(m.lat_deg, 10.25);
  EXPECT_NEAR(m.lon_deg, 179.75, 1e-12) << "not through 0";
  EXPECT_NEAR(m.yaw_deg, -5, 1e-12) << "355, said in (-180, 180]";
  EXPECT_DOUBLE_EQ(m.roll_deg, -0.5);
  EXPECT_DOUBLE_EQ(m.var_n_m2, 5);
  EXPECT_DOUBLE_EQ(m.sigma_yaw_deg, 0.15);
  EXPECT_DOUBLE_EQ(m.dvar_n_m2, 0.5) << "the caller's to say";
  EXPECT_EQ(Interpolate(a, b, 1.0), b);
  EXPECT_NEAR(Interpolate(a, b, 0.0).yaw_deg, -10, 1e-12);
}

}  // namespace
}  // namespace navmark::common
