// The onboard client against a real server: revalidation, offline serving, corruption
// recovery, corridor preload and its resumption.
#include "client/cache/tile_client.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "client/cache/preload.h"
#include "support/service_fixture.h"

namespace navmark::client::cache {
namespace {
namespace fs = std::filesystem;

class TileClientTest : public testing::ServiceFixture {
 protected:
  void SetUp() override {
    ServiceFixture::SetUp();
    auto c = TileCache::Open(cache_dir_.path(), 256 << 20);
    ASSERT_TRUE(c.ok());
    cache_ = std::move(*c);
    client_ = std::make_unique<TileClient>(channel_, testing::kAircraftToken, cache_.get(),
                                           std::chrono::seconds(3));
  }
  testing::TempDir cache_dir_;
  std::unique_ptr<TileCache> cache_;
  std::unique_ptr<TileClient> client_;
};

TEST_F(TileClientTest, RevalidatesWithTheEtagAndServesOfflineWhenTheLinkIsDown) {
  auto first = client_->Get(tile_, Query(500), FetchPolicy::kRevalidate);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  EXPECT_FALSE(first->from_cache);
  ASSERT_GT(first->tile.landmarks().id_size(), 100);
  auto second = client_->Get(tile_, Query(500), FetchPolicy::kRevalidate);
  ASSERT_TRUE(second.ok());
  EXPECT_TRUE(second->not_modified);
  EXPECT_LT(second->wire_bytes, 200) << "a not-modified reply carries no landmarks";
  EXPECT_EQ(second->tile.SerializeAsString(), first->tile.SerializeAsString());

  StopServer();  // the link is gone
  auto stale = client_->Get(tile_, Query(500), FetchPolicy::kRevalidate);
  ASSERT_TRUE(stale.ok()) << stale.status().ToString();
  EXPECT_TRUE(stale->from_cache);
  EXPECT_TRUE(stale->stale);
  EXPECT_GE(stale->age_s, 0);
  EXPECT_EQ(stale->tile.landmarks().id_size(), first->tile.landmarks().id_size());
  auto offline = client_->Get(tile_, Query(500), FetchPolicy::kOffline);
  ASSERT_TRUE(offline.ok());
  EXPECT_TRUE(offline->from_cache);
  auto missing = client_->Get({15, tile_.x + 5000, tile_.y}, Query(500), FetchPolicy::kRevalidate);
  EXPECT_EQ(missing.status().code(), common::StatusCode::kUnavailable);
  EXPECT_NE(missing.status().message().find("not in the cache"), std::string::npos)
      << missing.status().message();
}

TEST_F(TileClientTest, ACorruptCachedTileIsRefetchedNotServed) {
  ASSERT_TRUE(client_->Get(tile_, Query(300), FetchPolicy::kRevalidate).ok());
  const auto entries = cache_->List();
  ASSERT_EQ(entries.size(), 1u);
  {
    std::fstream f(entries[0].path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(fs::file_size(entries[0].path) - 100));
    f.put('\x77');
  }
  auto again = client_->Get(tile_, Query(300), FetchPolicy::kCacheFirst);
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_FALSE(again->from_cache) << "fetched afresh from the server";
  EXPECT_EQ(cache_->Verify().corrupt_dropped, 0);  // the new copy is sound
  // Offline, a corrupt entry is reported, not served.
  const auto e2 = cache_->List();
  fs::resize_file(e2[0].path, 50);
  auto offline = client_->Get(tile_, Query(300), FetchPolicy::kOffline);
  EXPECT_EQ(offline.status().code(), common::StatusCode::kNotFound);
  EXPECT_NE(offline.status().message().find("corrupt"), std::string::npos)
      << offline.status().message();
}

TEST_F(TileClientTest, CorridorPreloadFetchesEveryTileAndResumes) {
  const auto b = Footprint();
  // A corridor across the image, 600 m wide, at the base zoom.
  const std::vector<LonLat> line = {{b.min_lon, (b.min_lat + b.max_lat) / 2},
                                    {b.max_lon, (b.min_lat + b.max_lat) / 2}};
  auto tiles = TilesAlongCorridor(line, 600, 15);
  ASSERT_TRUE(tiles.ok()) << tiles.status().ToString();
  auto box = TilesInBox(b, 15);
  ASSERT_TRUE(box.ok());
  EXPECT_GE(tiles->size(), 3u);
  EXPECT_LE(tiles->size(), box->size());
  // Every tile the line passes through is in the corridor.
  for (double f = 0; f <= 1.0; f += 0.01) {
    const auto t = *common::TileForLonLat(b.min_lon + f * (b.max_lon - b.min_lon),
                                          (b.min_lat + b.max_lat) / 2, 15);
    EXPECT_NE(std::find(tiles->begin(), tiles->end(), t), tiles->end()) << common::ToString(t);
  }
  // First half, as if the link broke; then the whole corridor.
  std::vector<common::TileId> half(tiles->begin(), tiles->begin() + tiles->size() / 2);
  auto r1 = Preload(*client_, half, Query(1000));
  EXPECT_EQ(r1.failed, 0);
  EXPECT_EQ(r1.fetched, static_cast<int64_t>(half.size()));
  int64_t calls = 0;
  auto r2 = Preload(*client_, *tiles, Query(1000), [&](int64_t done, int64_t total) {
    ++calls;
    EXPECT_LE(done, total);
  });
  EXPECT_EQ(calls, static_cast<int64_t>(tiles->size()));
  EXPECT_EQ(r2.failed, 0) << (r2.errors.empty() ? "" : r2.errors[0]);
  EXPECT_EQ(r2.not_modified, static_cast<int64_t>(half.size()));
  EXPECT_EQ(r2.fetched, static_cast<int64_t>(tiles->size() - half.size()));
  EXPECT_GT(r2.landmarks, 0);
  // And offline, every corridor tile is now served from the cache.
  StopServer();
  for (const auto& t : *tiles)
    EXPECT_TRUE(client_->Get(t, Query(1000), FetchPolicy::kOffline).ok());
}

TEST_F(TileClientTest, RegionStreamPreloadResumesAfterTheLinkBreaks) {
  const auto b = Footprint();
  v1::StreamRegionRequest req;
  req.mutable_bbox()->set_west(b.min_lon), req.mutable_bbox()->set_south(b.min_lat);
  req.mutable_bbox()->set_east(b.max_lon), req.mutable_bbox()->set_north(b.max_lat);
  req.set_zoom(15);
  *req.mutable_query() = Query(800);
  const auto want = *TilesInBox(b, 15);
  StreamPreloadOptions opt;
  int cuts = 0;
  opt.cut_after = [&](int64_t n) { return cuts < 2 && n == 2 && ++cuts; };  // cut twice
  auto rep = PreloadRegion(channel_, testing::kAircraftToken, *cache_, req, opt);
  EXPECT_EQ(rep.failed, 0) << (rep.errors.empty() ? "" : rep.errors[0]);
  EXPECT_EQ(rep.resumes, 2);
  EXPECT_EQ(rep.tiles, static_cast<int64_t>(want.size()));
  EXPECT_EQ(rep.fetched, static_cast<int64_t>(want.size())) << "each tile once, despite the cuts";
  for (const auto& t : want) EXPECT_TRUE(cache_->Get(t, Query(800)).ok()) << common::ToString(t);
  // Again: everything is held, nothing is resent.
  auto again = PreloadRegion(channel_, testing::kAircraftToken, *cache_, req);
  EXPECT_EQ(again.not_modified, static_cast<int64_t>(want.size()));
  EXPECT_EQ(again.fetched, 0);
  EXPECT_LT(again.wire_bytes, 200 * static_cast<int64_t>(want.size()));
}

TEST(Preload, RejectsBadRegions) {
  EXPECT_FALSE(TilesAlongCorridor({{0, 0}}, 100, 15).ok());
  EXPECT_FALSE(TilesAlongCorridor({{0, 0}, {1, 1}}, -5, 15).ok());
  EXPECT_FALSE(TilesAlongCorridor({{0, 0}, {NAN, 1}}, 100, 15).ok());
  EXPECT_FALSE(TilesInBox({10, 10, 5, 12}, 15).ok());
  auto huge = TilesInBox({-170, -80, 170, 80}, 20);
  EXPECT_EQ(huge.status().code(), common::StatusCode::kResourceExhausted);
}

}  // namespace
}  // namespace navmark::client::cache
