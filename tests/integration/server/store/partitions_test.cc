// Landmarks partitioned by base-tile range (migration 0008): the migration from the
// unpartitioned table of 0001-0007 keeps every row, id and etag; each landmark lands in the
// partition of its zoom-2 square; and a tile query reads only its own partition (EXPLAIN).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "common/tiles.h"
#include "server/store/landmark_store.h"
#include "server/store/migrations.h"
#include "support/postgis_env.h"

namespace navmark::server::store {
namespace {
using common::TileId;
using testing::ScratchDatabase;

struct Place {
  double lon, lat;
};
// Places in four different zoom-2 squares: North Dakota, Patagonia, Japan and Australia.
const std::vector<Place> kPlaces = {{-97.6, 47.3}, {-70.0, -45.0}, {139.7, 35.7}, {133.0, -25.0}};

std::string Partition(const TileId& base) {
  return "landmarks_q" + common::QuadKey(base).substr(0, 2);
}

// Three landmarks at each place, of NavRank 10, 20 and 30, through SQL.
void InsertLandmarks(ScratchDatabase& db) {
  for (const auto& p : kPlaces) {
    const auto tile = *common::TileForLonLat(p.lon, p.lat, 15);
    for (int rank : {10, 20, 30}) {
      const std::string sql =
          "INSERT INTO landmarks (source_id, descriptor_kind, position, sigma_h_m, sigma_v_m, "
          "base_tile, abs_scale_m, orientation_deg, response, navrank, descriptor) VALUES (1, 1, "
          "ST_SetSRID(ST_MakePoint(" +
          std::to_string(p.lon) + ", " + std::to_string(p.lat) + ", 300), 4326), 1, 2, " +
          std::to_string(common::PackTileId(tile)) + ", 12, 45, 0.5, " + std::to_string(rank) +
          ", decode(repeat('ab', 64), 'hex'))";
      ASSERT_TRUE(db.conn().Execute(sql).ok()) << sql;
    }
  }
}

constexpr const char* kRows =
    "SELECT string_agg(concat_ws(' ', id, source_id, descriptor_kind, ST_AsEWKT(position), "
    "sigma_h_m, sigma_v_m, base_tile, abs_scale_m, orientation_deg, response, navrank, "
    "encode(descriptor, 'hex')), E'\\n' ORDER BY id) FROM landmarks";
constexpr const char* kVersions =
    "SELECT string_agg(base_tile || ':' || version, ',' ORDER BY base_tile) FROM tile_versions";

TEST(Partitions, MigrationFromTheUnpartitionedTableKeepsRowsIdsAndEtags) {
  ScratchDatabase db(/*migrated=*/false);
  std::vector<Migration> before;
  for (const auto& m : BuiltinMigrations())
    if (m.version < 8) before.push_back(m);
  ASSERT_TRUE(ApplyMigrations(db.conn(), before).ok());
  ASSERT_EQ(db.Scalar("SELECT relkind FROM pg_class WHERE relname = 'landmarks'"), "r");
  db.InsertSyntheticSource();
  InsertLandmarks(db);
  ASSERT_TRUE(db.conn()
                  .Execute("INSERT INTO landmark_stats (landmark_id, queried, inliers) "
                           "SELECT id, 4, 2 FROM landmarks WHERE navrank = 20")
                  .ok());
  const std::string rows = db.Scalar(kRows), versions = db.Scalar(kVersions);
  const std::string gis = db.Scalar(
      "SELECT string_agg(id || ' ' || inliers, ',' ORDER BY id) "
      "FROM landmarks_gis");

  auto r = ApplyMigrations(db.conn(), BuiltinMigrations());
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(db.Scalar("SELECT relkind FROM pg_class WHERE relname = 'landmarks'"), "p");
  EXPECT_EQ(db.Scalar(kRows), rows);
  EXPECT_EQ(db.Scalar(kVersions), versions) << "the migration changed no tile's etag";
  EXPECT_EQ(db.Scalar("SELECT string_agg(id || ' ' || inliers, ',' ORDER BY id) "
                      "FROM landmarks_gis"),
            gis);
  // Each landmark in its square's partition, four squares in all.
  EXPECT_EQ(db.Scalar("SELECT count(DISTINCT tableoid) FROM landmarks"), "4");
  for (const auto& p : kPlaces) {
    const auto tile = *common::TileForLonLat(p.lon, p.lat, 15);
    EXPECT_EQ(db.Scalar("SELECT string_agg(DISTINCT tableoid::regclass::text, ',') FROM "
                        "landmarks WHERE base_tile = " +
                        std::to_string(common::PackTileId(tile))),
              Partition(tile));
  }
  // The identity continues after the largest id; the triggers are back.
  InsertLandmarks(db);
  EXPECT_EQ(db.Scalar("SELECT min(id) FROM landmarks WHERE id > 12"), "13");
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM landmarks"), "24");
  EXPECT_EQ(db.Scalar("SELECT min(version) || '-' || max(version) FROM tile_versions"), "6-6")
      << "each tile: three inserts before (1, 2, 3) and three after through the new triggers";
}

TEST(Partitions, TheRangesCoverEveryBaseTileWithNoGap) {
  ScratchDatabase db;
  db.InsertSyntheticSource();
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM pg_partition_tree('landmarks') WHERE isleaf"), "17");
  // Base tiles at zoom 15 are [4^15, 2 x 4^15); each square holds 4^13 of them. The first and
  // last, and the last of one square and the first of the next, go to their own square.
  const uint64_t first = uint64_t{1} << 30, square = uint64_t{1} << 26;
  std::vector<uint64_t> ids = {first, 2 * first - 1};
  for (uint64_t q = 1; q < 16; ++q)
    ids.push_back(first + q * square - 1), ids.push_back(first + q * square);
  for (uint64_t id : ids) {
    ASSERT_TRUE(db.conn()
                    .Execute("INSERT INTO landmarks (source_id, descriptor_kind, position, "
                             "sigma_h_m, sigma_v_m, base_tile, abs_scale_m, orientation_deg, "
                             "response, navrank, descriptor) VALUES (1, 1, "
                             "'SRID=4326;POINT(0 0 0)', 1, 1, " +
                             std::to_string(id) + ", 1, 0, 0, 0, '\\x00')")
                    .ok());
    EXPECT_EQ(db.Scalar("SELECT tableoid::regclass::text FROM landmarks WHERE base_tile = " +
                        std::to_string(id)),
              Partition(*common::UnpackTileId(id)))
        << id;
  }
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM landmarks_other"), "0");
  EXPECT_EQ(db.Scalar("SELECT count(DISTINCT tableoid) FROM landmarks"), "16");
}

TEST(Partitions, TileQueriesArePrunedToTheirOwnPartitions) {
  ScratchDatabase db;
  db.InsertSyntheticSource();
  InsertLandmarks(db);
  ASSERT_TRUE(db.conn().Execute("ANALYZE landmarks").ok());
  auto store = LandmarkStore::Open(db.conn());
  ASSERT_TRUE(store.ok()) << store.status().ToString();
  LandmarkFilter f;
  f.limit = 10;
  auto count = [](const std::string& plan, const std::string& what) {
    int n = 0;
    for (size_t at = plan.find(what); at != std::string::npos; at = plan.find(what, at + 1)) ++n;
    return n;
  };
  const auto dakota = *common::TileForLonLat(kPlaces[0].lon, kPlaces[0].lat, 15);
  // A base tile: one partition (its index is used on a large table: landmark_store_test).
  auto base = store->ExplainBestInTile(dakota, f);
  ASSERT_TRUE(base.ok()) << base.status().ToString();
  EXPECT_EQ(count(*base, " on landmarks_q"), 1) << *base;
  EXPECT_NE(base->find(" on " + Partition(dakota) + " "), std::string::npos) << *base;
  // Its zoom-8 ancestor: a descendant range, still inside the one square.
  auto z8 = store->ExplainBestInTile(common::ParentTile(dakota, 8), f);
  ASSERT_TRUE(z8.ok());
  EXPECT_EQ(count(*z8, " on landmarks_q"), 1) << *z8;
  EXPECT_NE(z8->find(" on " + Partition(dakota) + " "), std::string::npos) << *z8;
  // Its zoom-1 ancestor covers four squares: those four and no other.
  const auto z1 = common::ParentTile(dakota, 1);
  auto quarter = store->ExplainBestInTile(z1, f);
  ASSERT_TRUE(quarter.ok());
  EXPECT_EQ(count(*quarter, " on landmarks_q" + common::QuadKey(z1)), 4) << *quarter;
  EXPECT_EQ(count(*quarter, " on landmarks_q"), 4) << *quarter;
  // And the answers are the rows of that tile only.
  auto got = store->BestInTile(dakota, f);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(got->id.size(), 3u);
}

}  // namespace
}  // namespace navmark::server::store
