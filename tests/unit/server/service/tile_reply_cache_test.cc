#include "server/service/tile_reply_cache.h"

#include <gtest/gtest.h>

#include <string>

namespace navmark::server::service {
namespace {

grpc::Slice Reply(size_t bytes, char fill = 'r') { return grpc::Slice(std::string(bytes, fill)); }

std::string Bytes(const grpc::Slice& s) {
  return std::string(reinterpret_cast<const char*>(s.begin()), s.size());
}

TEST(TileReplyCache, KeepsRepliesUnderItsBudgetDroppingTheLeastRecentlyUsed) {
  const int64_t one = TileReplyCache::EntryBytes("e0", 64000);
  TileReplyCache cache(4 * one + one / 2);  // room for four
  for (int i = 0; i < 4; ++i) cache.Insert("e" + std::to_string(i), Reply(64000, 'a' + i));
  EXPECT_EQ(cache.stats().entries, 4);
  ASSERT_TRUE(cache.Find("e0"));  // e0 is now the most recent; e1 the oldest
  cache.Insert("e4", Reply(64000));
  EXPECT_EQ(cache.stats().entries, 4);
  EXPECT_EQ(cache.stats().evictions, 1);
  EXPECT_FALSE(cache.Find("e1"));
  EXPECT_TRUE(cache.Find("e0"));
  EXPECT_TRUE(cache.Find("e4"));
  EXPECT_LE(cache.stats().bytes, 4 * one + one / 2);
  const auto kept = cache.Find("e2");
  ASSERT_TRUE(kept);
  EXPECT_EQ(Bytes(*kept), std::string(64000, 'c'));
  EXPECT_EQ(cache.stats().misses, 1);
}

// A hit is the kept bytes themselves, by reference: no copy per send, and a reply evicted while
// a send still holds it stays whole until that send lets go.
TEST(TileReplyCache, AHitSharesTheKeptBytesAndOutlivesEviction) {
  TileReplyCache cache(5 * TileReplyCache::EntryBytes("b0", 1000));
  cache.Insert("a", Reply(1000, 'a'));
  const auto first = cache.Find("a");
  const auto second = cache.Find("a");
  ASSERT_TRUE(first && second);
  EXPECT_EQ(first->begin(), second->begin());
  for (int i = 0; i < 8; ++i) cache.Insert("b" + std::to_string(i), Reply(1000, 'b'));
  EXPECT_FALSE(cache.Find("a"));
  EXPECT_EQ(Bytes(*first), std::string(1000, 'a'));
}

TEST(TileReplyCache, RepliesTooLargeOrABudgetOfZeroKeepNothing) {
  TileReplyCache none(0);
  none.Insert("a", Reply(10));
  EXPECT_FALSE(none.Find("a"));
  EXPECT_EQ(none.stats().bytes, 0);
  const int64_t big = TileReplyCache::EntryBytes("big", 4000);
  TileReplyCache small(big);  // a reply over a quarter of the budget is not kept
  small.Insert("big", Reply(4000));
  EXPECT_FALSE(small.Find("big"));
  small.Insert("small", Reply(100));
  EXPECT_TRUE(small.Find("small"));
}

}  // namespace
}  // namespace navmark::server::service
