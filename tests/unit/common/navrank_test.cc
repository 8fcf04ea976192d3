#include "common/navrank.h"

#include <gtest/gtest.h>

#include <cmath>

namespace navmark::common {
namespace {

TEST(NavRankFromResponse, MiddleBranchOfEq80) {
  NavRankThresholds t;  // 0, 1, 127, 255
  EXPECT_EQ(NavRankFromResponse(100, 100, t), 127);
  EXPECT_EQ(NavRankFromResponse(0, 100, t), 1);
  EXPECT_EQ(NavRankFromResponse(50, 100, t), 64);    // 1 + 0.5 * 126 = 64
  EXPECT_EQ(NavRankFromResponse(25, 100, t), 33);    // 1 + 31.5 = 32.5 rounds half up
  EXPECT_EQ(NavRankFromResponse(200, 100, t), 127);  // clamped
  EXPECT_EQ(NavRankFromResponse(-5, 100, t), 1);
  EXPECT_EQ(NavRankFromResponse(5, 0, t), 1);  // no r_max yet
  EXPECT_EQ(NavRankFromResponse(NAN, 100, t), 1);
  NavRankThresholds custom{10, 20, 100, 200};
  EXPECT_EQ(NavRankFromResponse(1, 4, custom), 40);  // 20 + 0.25 * 80
}

TEST(NavRank, AllBranches) {
  NavRankThresholds t;
  // Never classified: response branch.
  EXPECT_EQ(NavRank(50, 100, 0, 0, 0, t), 64);
  // Queried but neither inlier nor outlier: still the response branch.
  EXPECT_EQ(NavRank(50, 100, 7, 0, 0, t), 64);
  // Outlier only: tau_r0.
  EXPECT_EQ(NavRank(99, 100, 3, 0, 2, t), 0);
  // Inliers: tau_r2 + m(I)/m(Q) (tau_max - tau_r2).
  EXPECT_EQ(NavRank(1, 100, 4, 4, 0, t), 255);
  EXPECT_EQ(NavRank(1, 100, 4, 1, 0, t), 159);  // 127 + 0.25 * 128 = 159
  EXPECT_EQ(NavRank(1, 100, 4, 2, 1, t), 191);  // inlier branch wins over outlier
}

TEST(NavRankThresholds, ValidateOrders) {
  EXPECT_TRUE(NavRankThresholds{}.Validate().ok());
  EXPECT_FALSE((NavRankThresholds{0, 130, 127, 255}.Validate().ok()));
  EXPECT_FALSE((NavRankThresholds{0, 1, 127, 256}.Validate().ok()));
  EXPECT_FALSE((NavRankThresholds{-1, 1, 127, 255}.Validate().ok()));
}

}  // namespace
}  // namespace navmark::common
