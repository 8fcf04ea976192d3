#include "client/search/likelihood.h"

#include <gtest/gtest.h>

namespace navmark::client::search {
namespace {
using match::TwoNearest;

TEST(ObservationLikelihood, SumsRatioWeightsPerCell) {
  std::vector<match::TwoNearest> nn = {
      {0, 1, 10, 40},  // w = 0.75 -> cell of ref 0 (2)
      {3, 0, 20, 40},  // w = 0.5  -> cell of ref 3 (1)
      {0, 2, 30, 40},  // w = 0.25 -> cell 2
      {2, 1, 40, 40},  // w = 0: ambiguous
      {1, -1, 5, 0},   // no second neighbour: no vote
      {4, 0, 0, 0},    // identical twins: no vote
  };
  const std::vector<int32_t> cell = {2, 0, 1, 1, -1};
  const auto l = ObservationLikelihood(nn, cell, 4);
  ASSERT_EQ(l.size(), 4u);
  EXPECT_DOUBLE_EQ(l[0], 0);
  EXPECT_DOUBLE_EQ(l[1], 0.5 + 0.0);
  EXPECT_DOUBLE_EQ(l[2], 1.0);
  EXPECT_DOUBLE_EQ(l[3], 0);
}

}  // namespace
}  // namespace navmark::client::search
