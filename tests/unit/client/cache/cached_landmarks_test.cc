#include "client/cache/cached_landmarks.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "client/cache/landmark_columns.h"
#include "support/test_files.h"

namespace navmark::client::cache {
namespace {
namespace fs = std::filesystem;

v1::TileQuery Query() {
  v1::TileQuery q;
  q.set_kind(v1::DESCRIPTOR_KIND_BRISK);
  q.set_k(100);
  return q;
}

v1::GetTileResponse MakeTile(uint32_t x, int landmarks) {
  v1::GetTileResponse r;
  r.mutable_tile()->set_z(15);
  r.mutable_tile()->set_x(x);
  r.mutable_tile()->set_y(100);
  r.set_etag("\"e" + std::to_string(x) + "\"");
  auto* c = r.mutable_landmarks();
  for (int i = 0; i < landmarks; ++i) {
    c->add_id(1000 * x + i);
    c->add_lat_deg(47 + i * 1e-6);
    c->add_lon_deg(-99 + i * 1e-6);
    c->add_height_m(500 + i);
    c->add_abs_scale_m(2.5f + i);
    c->add_orientation_deg(10.0f * i);
    c->add_response(0.5f * i);
    c->mutable_navrank()->push_back(char(i));
    c->add_sigma_h_m(1);
    c->add_sigma_v_m(2);
    c->add_source_id(3 + i % 2);
  }
  c->set_descriptor_bytes(64);
  std::string d;
  for (int i = 0; i < landmarks * 64; ++i) d.push_back(char(i * 7));
  c->set_descriptors(d);
  return r;
}

// Flips one byte in the middle of every entry file of the cache.
void DamageEveryEntry(const std::string& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::fstream f(e.path(), std::ios::in | std::ios::out | std::ios::binary);
    const auto size = fs::file_size(e.path());
    f.seekg(std::streamoff(size / 2));
    char c = 0;
    f.read(&c, 1);
    c = char(c ^ 0x5a);
    f.seekp(std::streamoff(size / 2));
    f.write(&c, 1);
  }
}

TEST(CachedLandmarks, ReadsEachTileOnceAndAbsentTilesAsNull) {
  testing::TempDir dir;
  auto cache = TileCache::Open(dir.path(), 10 << 20);
  ASSERT_TRUE(cache.ok());
  ASSERT_TRUE((*cache)->Put(MakeTile(7, 5), Query(), 1).ok());
  CachedLandmarks tiles(cache->get(), Query());
  auto a = tiles.Tile({15, 7, 100});
  ASSERT_TRUE(a.ok());
  ASSERT_NE(*a, nullptr);
  EXPECT_EQ((*a)->id_size(), 5);
  // Decoded once: the same object again, even after the entry is gone from disk.
  ASSERT_TRUE((*cache)->Clear().ok());
  auto b = tiles.Tile({15, 7, 100});
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(*b, *a);
  auto missing = tiles.Tile({15, 8, 100});
  ASSERT_TRUE(missing.ok());
  EXPECT_EQ(*missing, nullptr);
  EXPECT_TRUE(tiles.damaged().empty());
}

TEST(CachedLandmarks, ADamagedEntryReadsAsAbsentAndIsNamed) {
  testing::TempDir dir;
  auto cache = TileCache::Open(dir.path(), 10 << 20);
  ASSERT_TRUE(cache.ok());
  ASSERT_TRUE((*cache)->Put(MakeTile(7, 50), Query(), 1).ok());
  DamageEveryEntry(dir.path());
  CachedLandmarks tiles(cache->get(), Query());
  auto got = tiles.Tile({15, 7, 100});
  ASSERT_TRUE(got.ok()) << "a damaged entry must not stop navigation: " << got.status().ToString();
  EXPECT_EQ(*got, nullptr);
  ASSERT_EQ(tiles.damaged().size(), 1u);
  EXPECT_EQ(tiles.damaged()[0].x, 7u);
  // Asked again (also after forgetting decoded tiles) it stays absent and is named once.
  tiles.BoundMemory();
  EXPECT_EQ(*tiles.Tile({15, 7, 100}), nullptr);
  EXPECT_EQ(tiles.damaged().size(), 1u);
}

TEST(CachedLandmarks, BoundMemoryForgetsOnlyPastTheLimit) {
  testing::TempDir dir;
  auto cache = TileCache::Open(dir.path(), 10 << 20);
  ASSERT_TRUE(cache.ok());
  for (uint32_t x = 0; x < 3; ++x) ASSERT_TRUE((*cache)->Put(MakeTile(x, 2), Query(), 1).ok());
  CachedLandmarks tiles(cache->get(), Query(), 2);
  const v1::LandmarkColumns* first = *tiles.Tile({15, 0, 100});
  *tiles.Tile({15, 1, 100});
  tiles.BoundMemory();  // 2 held: kept
  ASSERT_TRUE((*cache)->Clear().ok());
  EXPECT_EQ(*tiles.Tile({15, 0, 100}), first);
  EXPECT_EQ(*tiles.Tile({15, 2, 100}), nullptr);  // a third: now 3 held
  tiles.BoundMemory();                            // forgotten; the cache is empty now
  EXPECT_EQ(*tiles.Tile({15, 0, 100}), nullptr);
}

TEST(LandmarkColumns, AppendLandmarkRowCopiesEveryColumn) {
  const v1::GetTileResponse t = MakeTile(3, 4);
  v1::LandmarkColumns out;
  AppendLandmarkRow(t.landmarks(), 2, &out);
  AppendLandmarkRow(t.landmarks(), 0, &out);
  // Row 2 then row 0, every column exactly.
  ASSERT_EQ(out.id_size(), 2);
  const auto& in = t.landmarks();
  for (int r = 0; r < 2; ++r) {
    const int i = r == 0 ? 2 : 0;
    EXPECT_EQ(out.id(r), in.id(i));
    EXPECT_EQ(out.lat_deg(r), in.lat_deg(i));
    EXPECT_EQ(out.lon_deg(r), in.lon_deg(i));
    EXPECT_EQ(out.height_m(r), in.height_m(i));
    EXPECT_EQ(out.abs_scale_m(r), in.abs_scale_m(i));
    EXPECT_EQ(out.orientation_deg(r), in.orientation_deg(i));
    EXPECT_EQ(out.response(r), in.response(i));
    EXPECT_EQ(out.navrank()[r], in.navrank()[i]);
    EXPECT_EQ(out.sigma_h_m(r), in.sigma_h_m(i));
    EXPECT_EQ(out.sigma_v_m(r), in.sigma_v_m(i));
    EXPECT_EQ(out.source_id(r), in.source_id(i));
    EXPECT_EQ(out.descriptors().substr(size_t(r) * 64, 64),
              in.descriptors().substr(size_t(i) * 64, 64));
  }
  EXPECT_EQ(out.descriptor_bytes(), 64u);
  // Every field of the message is one the copy knows: a column added to the wire must be
  // added to AppendLandmarkRow too.
  EXPECT_EQ(v1::LandmarkColumns::descriptor()->field_count(), 13);
  // A tile from a server without source ids: the column stays empty, not misaligned.
  v1::LandmarkColumns old = t.landmarks(), copied;
  old.clear_source_id();
  AppendLandmarkRow(old, 1, &copied);
  AppendLandmarkRow(old, 0, &copied);
  EXPECT_EQ(copied.id_size(), 2);
  EXPECT_EQ(copied.source_id_size(), 0);
}

}  // namespace
}  // namespace navmark::client::cache
