// LandmarkWriter's three ways of ordering a source: sorted and capped on the client when the
// source fits in its sort buffer, sorted by the server when it does not (sorted runs), and by
// the server alone (no buffer). All three must store the same landmarks, in tile and rank
// order, with the same density cap and its tie-breaks; the first load rebuilds the key too.
#include "server/store/landmark_writer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "common/tiles.h"
#include "support/postgis_env.h"

namespace navmark::server::store {
namespace {
using testing::ScratchDatabase;

// 6 base tiles of 70 landmarks, with ties in response (broken by lon, then lat), negative
// responses and -0, a NaN response (PostgreSQL orders NaN above every number), given out of
// order.
std::vector<StagedLandmark> Landmarks(std::vector<uint8_t>* descriptors) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  const auto origin = *common::TileForLonLat(-97.6, 47.3, 15);
  constexpr int kTiles = 6, kPerTile = 70;
  descriptors->resize(kTiles * kPerTile * 64);
  for (auto& b : *descriptors) b = static_cast<uint8_t>(rng());
  std::vector<StagedLandmark> out;
  for (int i = 0; i < kTiles * kPerTile; ++i) {
    const common::TileId t{15, origin.x + static_cast<uint32_t>(i % kTiles), origin.y};
    const auto b = common::TileBounds(t);
    // Responses from a few values only, so many tie; two positions share a longitude.
    float response = static_cast<float>(10 * (i % 7) - 20);
    if (i == 14) response = std::numeric_limits<float>::quiet_NaN();
    if (i % 11 == 2) response = -0.0f;  // equal to 0 in PostgreSQL's order
    const double lon = b.min_lon + (i % 5 == 0 ? 0.5 : u(rng)) * (b.max_lon - b.min_lon);
    out.push_back({lon, b.min_lat + u(rng) * (b.max_lat - b.min_lat), 300, 1, 2,
                   static_cast<int64_t>(common::PackTileId(t)), 4, 359.99999f, response,
                   descriptors->data() + 64 * i});
  }
  std::shuffle(out.begin(), out.end(), rng);
  return out;
}

StatusOr<WriteReport> Write(ScratchDatabase& db, const std::vector<StagedLandmark>& landmarks,
                            const WriterOptions& o) {
  db.InsertSyntheticSource();
  if (auto s = db.conn().Execute("BEGIN"); !s.ok()) return s;
  NAVMARK_ASSIGN_OR_RETURN(auto w,
                           LandmarkWriter::Begin(db.conn(), 1, common::DescriptorKind::kBrisk, o));
  for (const auto& l : landmarks) {
    w.Add(l);
    NAVMARK_RETURN_IF_ERROR(w.MaybeFlush());
  }
  NAVMARK_ASSIGN_OR_RETURN(auto rep, w.Finish());
  NAVMARK_RETURN_IF_ERROR(db.conn().Execute("COMMIT"));
  return rep;
}

// What was stored, without ids, in a canonical order.
constexpr const char* kStored =
    "SELECT string_agg(concat_ws(' ', base_tile, ST_AsEWKT(position), response, navrank, "
    "orientation_deg, encode(descriptor, 'hex')), E'\\n' ORDER BY base_tile, response DESC, "
    "ST_X(position), ST_Y(position)) FROM landmarks";
// Rows out of (tile, response descending) order when read by id: 0 when ids follow it.
constexpr const char* kOutOfOrder =
    "SELECT count(*) FROM (SELECT base_tile, response, lag(base_tile) OVER w AS pt, "
    "lag(response) OVER w AS pr FROM landmarks WINDOW w AS (ORDER BY id)) s "
    "WHERE pt > base_tile OR (pt = base_tile AND pr < response)";

struct Way {
  const char* name;
  size_t sort_buffer_bytes;
};
// Sorted here whole; in runs of about 40 landmarks that the server merges; by the server.
const Way kWays[] = {{"client", size_t{512} << 20}, {"runs", 40 * 128}, {"server", 0}};

TEST(LandmarkWriter, EveryWayOfSortingStoresTheSameLandmarksInTileAndRankOrder) {
  std::vector<uint8_t> desc;
  const auto landmarks = Landmarks(&desc);
  for (int cap : {0, 25, 45}) {  // 45 falls among the ties of 0 and -0
    std::string first;
    for (const Way& way : kWays) {
      SCOPED_TRACE(std::string(way.name) + ", cap " + std::to_string(cap));
      ScratchDatabase db;
      WriterOptions o;
      o.max_per_tile = cap;
      o.sort_buffer_bytes = way.sort_buffer_bytes;
      auto rep = Write(db, landmarks, o);
      ASSERT_TRUE(rep.ok()) << rep.status().ToString();
      const int64_t expected = cap == 0 ? 420 : 6 * cap;
      EXPECT_EQ(rep->landmarks, expected);
      EXPECT_EQ(rep->dropped_by_cap, 420 - expected);
      EXPECT_EQ(db.Scalar("SELECT count(*) FROM landmarks"), std::to_string(expected));
      EXPECT_EQ(db.Scalar(kOutOfOrder), "0");
      // NaN ranks first in its tile, as in PostgreSQL's order, so the cap keeps it.
      EXPECT_EQ(db.Scalar("SELECT count(*) FROM landmarks WHERE response = 'NaN'"), "1");
      const std::string stored = db.Scalar(kStored);
      if (first.empty()) {
        first = stored;
      } else {
        EXPECT_EQ(stored, first) << "differs from the client-sorted write";
      }
    }
  }
}

TEST(LandmarkWriter, TheCapKeepsTheStrongestAndBreaksTiesByPosition) {
  std::vector<uint8_t> desc;
  const auto landmarks = Landmarks(&desc);
  ScratchDatabase db;
  WriterOptions o;
  o.max_per_tile = 25;
  ASSERT_TRUE(Write(db, landmarks, o).ok());
  // Recompute the cap's choice in SQL from every landmark (written again uncapped elsewhere).
  ScratchDatabase all;
  ASSERT_TRUE(Write(all, landmarks, {}).ok());
  const std::string expected = all.Scalar(
      "SELECT string_agg(concat_ws(' ', base_tile, ST_AsEWKT(position), response), E'\\n' "
      "ORDER BY base_tile, response DESC, ST_X(position), ST_Y(position)) FROM (SELECT *, "
      "row_number() OVER (PARTITION BY base_tile ORDER BY response DESC, ST_X(position), "
      "ST_Y(position)) AS r FROM landmarks) s WHERE r <= 25");
  EXPECT_EQ(db.Scalar("SELECT string_agg(concat_ws(' ', base_tile, ST_AsEWKT(position), "
                      "response), E'\\n' ORDER BY base_tile, response DESC, ST_X(position), "
                      "ST_Y(position)) FROM landmarks"),
            expected);
}

TEST(LandmarkWriter, FirstLoadRebuildsThePrimaryKeyAndTheIndexes) {
  std::vector<uint8_t> desc;
  const auto landmarks = Landmarks(&desc);
  ScratchDatabase db;
  const std::string key =
      "SELECT string_agg(conname || ' ' || pg_get_constraintdef(oid), ',') FROM pg_constraint "
      "WHERE conrelid = 'landmarks'::regclass AND contype = 'p'";
  const std::string before = db.Scalar(key);
  ASSERT_EQ(before, "landmarks_pkey PRIMARY KEY (id, base_tile)");
  WriterOptions o;
  o.rebuild_indexes_from = 1;
  auto rep = Write(db, landmarks, o);
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  EXPECT_TRUE(rep->rebuilt_indexes);
  EXPECT_EQ(db.Scalar(key), before);
  // The key is enforced again: a second row with a stored (id, base_tile) is refused.
  auto dup = db.conn().Execute(
      "INSERT INTO landmarks OVERRIDING SYSTEM VALUE SELECT * FROM landmarks LIMIT 1");
  EXPECT_FALSE(dup.ok());
  EXPECT_NE(dup.ToString().find("duplicate key"), std::string::npos) << dup.ToString();
}

}  // namespace
}  // namespace navmark::server::store
