#include "common/tiles.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace navmark::common {
namespace {

TEST(TileForLonLat, KnownTiles) {
  // Google Maps documentation: Chicago (41.85, -87.65) is tile (2, 2) at zoom 3.
  auto t = TileForLonLat(-87.65, 41.85, 3);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(*t, (TileId{3, 2, 2}));
  // The four quadrants of zoom 1 meet at (0, 0); y counts down from the north.
  EXPECT_EQ(*TileForLonLat(-0.1, 0.1, 1), (TileId{1, 0, 0}));
  EXPECT_EQ(*TileForLonLat(0.1, 0.1, 1), (TileId{1, 1, 0}));
  EXPECT_EQ(*TileForLonLat(-0.1, -0.1, 1), (TileId{1, 0, 1}));
  EXPECT_EQ(*TileForLonLat(0.1, -0.1, 1), (TileId{1, 1, 1}));
  // Antimeridian east edge and Mercator corners stay inside the grid.
  EXPECT_EQ(*TileForLonLat(180.0, 0.1, 4), (TileId{4, 15, 7}));
  EXPECT_EQ(*TileForLonLat(-180.0, kMaxMercatorLatitudeDeg, 15), (TileId{15, 0, 0}));
  EXPECT_EQ(*TileForLonLat(180.0, -kMaxMercatorLatitudeDeg, 15), (TileId{15, 32767, 32767}));
}

TEST(TileForLonLat, RejectsBadInput) {
  EXPECT_EQ(TileForLonLat(NAN, 10, 5).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(TileForLonLat(10, INFINITY, 5).status().code(), StatusCode::kInvalidArgument);
  auto polar = TileForLonLat(10, 86, 5);
  EXPECT_EQ(polar.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(polar.status().message().find("Spherical Mercator limit"), std::string::npos);
  EXPECT_FALSE(TileForLonLat(181, 10, 5).ok());
  EXPECT_FALSE(TileForLonLat(10, 10, 31).ok());
  EXPECT_FALSE(TileForLonLat(10, 10, -1).ok());
}

TEST(TileBounds, RoundTripsWithTileForLonLat) {
  std::mt19937 rng(3);
  for (int i = 0; i < 3000; ++i) {
    const int z = i % 24;
    const uint32_t n = 1u << z;
    TileId t{z, static_cast<uint32_t>(rng() % n), static_cast<uint32_t>(rng() % n)};
    const LonLatBox b = TileBounds(t);
    ASSERT_LT(b.min_lon, b.max_lon);
    ASSERT_LT(b.min_lat, b.max_lat);
    auto c = TileForLonLat((b.min_lon + b.max_lon) / 2, (b.min_lat + b.max_lat) / 2, z);
    ASSERT_TRUE(c.ok());
    EXPECT_EQ(*c, t);
  }
  const LonLatBox world = TileBounds({0, 0, 0});
  EXPECT_DOUBLE_EQ(world.min_lon, -180);
  EXPECT_DOUBLE_EQ(world.max_lon, 180);
  EXPECT_NEAR(world.max_lat, kMaxMercatorLatitudeDeg, 1e-12);
}

TEST(PackTileId, RoundTripsAtEveryZoom) {
  std::mt19937_64 rng(11);
  for (int z = 0; z <= kMaxTileZoom; ++z) {
    for (int i = 0; i < 200; ++i) {
      const uint64_t n = 1ULL << z;
      TileId t{z, static_cast<uint32_t>(rng() % n), static_cast<uint32_t>(rng() % n)};
      auto back = UnpackTileId(PackTileId(t));
      ASSERT_TRUE(back.ok());
      EXPECT_EQ(*back, t);
    }
  }
  EXPECT_EQ(PackTileId({0, 0, 0}), 1u);
  EXPECT_FALSE(UnpackTileId(0).ok());
  EXPECT_FALSE(UnpackTileId(2).ok());  // sentinel on an odd bit
}

TEST(QuadKey, MatchesBingExamples) {
  // Bing Maps tile system documentation: tile (3, 5) at level 3 has quadkey "213".
  EXPECT_EQ(QuadKey({3, 3, 5}), "213");
  auto t = TileFromQuadKey("213");
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(*t, (TileId{3, 3, 5}));
  EXPECT_EQ(QuadKey({0, 0, 0}), "");
  EXPECT_FALSE(TileFromQuadKey("2140").ok());
  // The packed id is the quadkey read in base 4 with a leading 1.
  EXPECT_EQ(PackTileId({3, 3, 5}), (1u << 6) | (2u << 4) | (1u << 2) | 3u);
}

TEST(DescendantRange, ContainsExactlyTheDescendants) {
  const TileId parent{12, 1234, 2345};
  const auto range = DescendantRange(parent, 15);
  EXPECT_EQ(range.end - range.first, 64u);  // 4^3 tiles
  for (uint32_t dx = 0; dx < 8; ++dx) {
    for (uint32_t dy = 0; dy < 8; ++dy) {
      const TileId child{15, parent.x * 8 + dx, parent.y * 8 + dy};
      const uint64_t id = PackTileId(child);
      EXPECT_GE(id, range.first);
      EXPECT_LT(id, range.end);
      EXPECT_EQ(ParentTile(child, 12), parent);
    }
  }
  // Neighbours fall outside.
  EXPECT_GE(PackTileId({15, parent.x * 8 + 8, parent.y * 8}), range.end);
  EXPECT_LT(PackTileId({15, parent.x * 8 - 1, parent.y * 8}), range.first);
}

TEST(ValidateTile, NamesTheProblem) {
  EXPECT_TRUE(ValidateTile({15, 100, 200}).ok());
  auto s = ValidateTile({3, 8, 0});
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("below 8"), std::string::npos);
  EXPECT_FALSE(ValidateTile({31, 0, 0}).ok());
}

}  // namespace
}  // namespace navmark::common
