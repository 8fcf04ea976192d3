#include "server/compare/source_consensus.h"

#include <gtest/gtest.h>

namespace navmark::server::compare {
namespace {

store::SourceOffset Pair(int a, int b, Eigen::Vector2d ne, double sigma) {
  store::SourceOffset o;
  o.source_a = a;
  o.source_b = b;
  o.offset_north_m = ne.x();
  o.offset_east_m = ne.y();
  o.sigma_north_m = o.sigma_east_m = sigma;
  return o;
}

TEST(SourceConsensusTest, ThreeSourcesThatCloseAreEachPlacedAgainstTheirMean) {
  const Eigen::Vector2d x1(1.2, -0.9), x2(-0.4, 0.1), x3(-0.8, 0.8);  // mean zero
  const auto s = SourceConsensus(
      {Pair(1, 2, x2 - x1, 0.1), Pair(1, 3, x3 - x1, 0.3), Pair(2, 3, x3 - x2, 0.1)});
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].source_id, 1);
  EXPECT_EQ(s[2].source_id, 3);
  for (const auto& t : s) {
    EXPECT_EQ(t.pairs, 2);
    EXPECT_EQ(t.component, 1);
    EXPECT_LT(t.misclosure_m, 1e-9);
  }
  EXPECT_LT((s[0].north_east - x1).norm(), 1e-9);
  EXPECT_LT((s[1].north_east - x2).norm(), 1e-9);
  EXPECT_LT((s[2].north_east - x3).norm(), 1e-9);
  EXPECT_GT(s[0].sigma.x(), 0);
}

TEST(SourceConsensusTest, ALoopThatDoesNotCloseSharesItsErrorByTheSigmas) {
  // 1 -> 2 and 2 -> 3 say 1 -> 3 is 2 m; the 1 -> 3 pair, measured loosely, says 3 m.
  const auto s =
      SourceConsensus({Pair(1, 2, {1, 0}, 0.1), Pair(2, 3, {1, 0}, 0.1), Pair(1, 3, {3, 0}, 1.0)});
  ASSERT_EQ(s.size(), 3u);
  const double d13 = s[2].north_east.x() - s[0].north_east.x();
  EXPECT_GT(d13, 2.0);
  EXPECT_LT(d13, 2.1);  // the tight pairs win
  EXPECT_GT(s[0].misclosure_m, 0.8);
  EXPECT_NEAR(s[0].north_east.x() + s[1].north_east.x() + s[2].north_east.x(), 0, 1e-9);
}

TEST(SourceConsensusTest, SourcesNotLinkedByPairsAreSeparateNetworks) {
  const auto s = SourceConsensus({Pair(1, 2, {2, -2}, 0.1), Pair(5, 7, {0, 4}, 0.1)});
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s[0].component, 1);
  EXPECT_EQ(s[1].component, 1);
  EXPECT_EQ(s[2].component, 5);
  EXPECT_EQ(s[3].component, 5);
  EXPECT_LT((s[0].north_east - Eigen::Vector2d(-1, 1)).norm(), 1e-9);
  EXPECT_LT((s[3].north_east - Eigen::Vector2d(0, 2)).norm(), 1e-9);
  EXPECT_TRUE(SourceConsensus({}).empty());
}

}  // namespace
}  // namespace navmark::server::compare
