#include "server/service/tile_reply_cache.h"

#include <gtest/gtest.h>

namespace navmark::server::service {
namespace {

v1::LandmarkColumns Reply(int landmarks) {
  v1::LandmarkColumns c;
  for (int i = 0; i < landmarks; ++i) c.add_id(i), c.add_lat_deg(i * 1e-6);
  c.set_descriptors(std::string(static_cast<size_t>(landmarks) * 64, 'd'));
  return c;
}

TEST(TileReplyCache, KeepsRepliesUnderItsBudgetDroppingTheLeastRecentlyUsed) {
  const int64_t one = static_cast<int64_t>(Reply(1000).SpaceUsedLong());
  TileReplyCache cache(4 * one + one / 2);  // room for four
  for (int i = 0; i < 4; ++i) cache.Insert("e" + std::to_string(i), Reply(1000));
  EXPECT_EQ(cache.stats().entries, 4);
  ASSERT_NE(cache.Find("e0"), nullptr);  // e0 is now the most recent; e1 the oldest
  cache.Insert("e4", Reply(1000));
  EXPECT_EQ(cache.stats().entries, 4);
  EXPECT_EQ(cache.stats().evictions, 1);
  EXPECT_EQ(cache.Find("e1"), nullptr);
  EXPECT_NE(cache.Find("e0"), nullptr);
  EXPECT_NE(cache.Find("e4"), nullptr);
  EXPECT_LE(cache.stats().bytes, 4 * one + one / 2);
  const auto kept = cache.Find("e2");
  ASSERT_NE(kept, nullptr);
  EXPECT_EQ(kept->id_size(), 1000);
  EXPECT_EQ(cache.stats().misses, 1);
}

TEST(TileReplyCache, RepliesTooLargeOrABudgetOfZeroKeepNothing) {
  TileReplyCache none(0);
  none.Insert("a", Reply(10));
  EXPECT_EQ(none.Find("a"), nullptr);
  EXPECT_EQ(none.stats().bytes, 0);
  const int64_t big = static_cast<int64_t>(Reply(4000).SpaceUsedLong());
  TileReplyCache small(big);  // a reply over a quarter of the budget is not kept
  small.Insert("big", Reply(4000));
  EXPECT_EQ(small.Find("big"), nullptr);
  small.Insert("small", Reply(100));
  EXPECT_NE(small.Find("small"), nullptr);
}

}  // namespace
}  // namespace navmark::server::service
