#include "server/store/landmark_store.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <random>
#include <sstream>

#include "support/postgis_env.h"

namespace navmark::server::store {
namespace {
using common::DescriptorKind;
using common::TileId;
using testing::ScratchDatabase;

struct Row {
  int64_t id = 0;
  double lon, lat, h;
  int64_t tile;
  float scale;
  int navrank;
  DescriptorKind kind;
  std::vector<uint8_t> desc;
};

std::string Array(const std::vector<std::string>& v) {
  std::string s = "{";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + v[i];
  return s + "}";
}

// Inserts rows through SQL (independent of the ingest path) and fills in their ids.
void Insert(ScratchDatabase& db, std::vector<Row>& rows) {
  db.InsertSyntheticSource();
  std::vector<std::string> lon, lat, h, tile, scale, rank, kind, desc;
  for (const auto& r : rows) {
    char b[64];
    std::snprintf(b, sizeof b, "%.15g", r.lon), lon.push_back(b);
    std::snprintf(b, sizeof b, "%.15g", r.lat), lat.push_back(b);
    std::snprintf(b, sizeof b, "%.15g", r.h), h.push_back(b);
    tile.push_back(std::to_string(r.tile));
    std::snprintf(b, sizeof b, "%.9g", r.scale), scale.push_back(b);
    rank.push_back(std::to_string(r.navrank));
    kind.push_back(std::to_string(static_cast<int>(r.kind)));
    std::string hex = "\"\\\\x";
    for (uint8_t c : r.desc) {
      std::snprintf(b, sizeof b, "%02x", c);
      hex += b;
    }
    desc.push_back(hex + "\"");
  }
  auto res = db.conn().Query(
      "INSERT INTO landmarks (source_id, descriptor_kind, position, sigma_h_m, sigma_v_m, "
      "base_tile, abs_scale_m, orientation_deg, response, navrank, descriptor) "
      "SELECT 1, k, ST_SetSRID(ST_MakePoint(x, y, z), 4326), 1, 2, t, s, 0, 1, r, d "
      "FROM unnest($1::float8[], $2::float8[], $3::float8[], $4::int8[], $5::real[], "
      "$6::smallint[], $7::smallint[], $8::bytea[]) WITH ORDINALITY AS u(x, y, z, t, s, r, k, d, "
      "n) "
      "ORDER BY n RETURNING id",
      {Array(lon), Array(lat), Array(h), Array(tile), Array(scale), Array(rank), Array(kind),
       Array(desc)});
  ASSERT_TRUE(res.ok()) << res.status().ToString();
  ASSERT_EQ(res->rows(), static_cast<int>(rows.size()));
  // RETURNING follows insertion order, which follows ORDER BY n.
  for (int i = 0; i < res->rows(); ++i) rows[i].id = res->Int(i, 0);
  ASSERT_TRUE(db.conn().Execute("ANALYZE landmarks").ok());
}

class LandmarkStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    center_ = *common::TileForLonLat(-99.4, 47.2, 15);
    std::mt19937 rng(42);
    // 5 x 5 base tiles around the centre, 800 landmarks each.
    for (int dx = -2; dx <= 2; ++dx) {
      for (int dy = -2; dy <= 2; ++dy) {
        TileId t{15, center_.x + dx, center_.y + dy};
        auto b = common::TileBounds(t);
        std::uniform_real_distribution<double> lon(b.min_lon, b.max_lon), lat(b.min_lat, b.max_lat);
        for (int i = 0; i < 800; ++i) {
          Row r;
          r.lon = lon(rng), r.lat = lat(rng), r.h = 500 + (rng() % 100);
          r.tile =
              static_cast<int64_t>(common::PackTileId(*common::TileForLonLat(r.lon, r.lat, 15)));
          r.scale = 1.0f + static_cast<float>(rng() % 4900) / 100.0f;
          r.navrank = static_cast<int>(rng() % 256);
          r.kind = (i % 10 == 0) ? DescriptorKind::kOrb : DescriptorKind::kBrisk;
          r.desc.resize(common::Info(r.kind).bytes);
          for (auto& c : r.desc) c = static_cast<uint8_t>(rng());
          rows_.push_back(std::move(r));
        }
      }
    }
    Insert(db_, rows_);
    auto s = LandmarkStore::Open(db_.conn());
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    store_.emplace(std::move(*s));
  }

  // Brute force: rows passing the filter and `where`, best NavRank first, ties by id.
  template <typename Pred>
  std::vector<int64_t> Expected(const LandmarkFilter& f, Pred where) const {
    std::vector<const Row*> sel;
    for (const auto& r : rows_) {
      if (r.kind == f.kind && r.navrank >= f.min_navrank && r.scale >= f.min_scale_m &&
          r.scale <= f.max_scale_m && where(r)) {
        sel.push_back(&r);
      }
    }
    std::sort(sel.begin(), sel.end(), [](const Row* a, const Row* b) {
      return a->navrank != b->navrank ? a->navrank > b->navrank : a->id < b->id;
    });
    std::vector<int64_t> ids;
    for (size_t i = 0; i < sel.size() && static_cast<int64_t>(i) < f.limit; ++i)
      ids.push_back(sel[i]->id);
    return ids;
  }

  ScratchDatabase db_;
  TileId center_;
  std::vector<Row> rows_;
  std::optional<LandmarkStore> store_;
};

TEST_F(LandmarkStoreTest, BestInBaseTileIsTheKBestByNavRank) {
  LandmarkFilter f;
  f.limit = 100;
  auto got = store_->BestInTile(center_, f);
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  const int64_t tile = static_cast<int64_t>(common::PackTileId(center_));
  EXPECT_EQ(got->id, Expected(f, [&](const Row& r) { return r.tile == tile; }));
  ASSERT_EQ(got->size(), 100u);
  for (size_t i = 1; i < got->size(); ++i) EXPECT_GE(got->navrank[i - 1], got->navrank[i]);
  // Fields come back as stored.
  const Row* r0 = nullptr;
  for (const auto& r : rows_) {
    if (r.id == got->id[0]) r0 = &r;
  }
  ASSERT_NE(r0, nullptr);
  EXPECT_NEAR(got->lon_deg[0], r0->lon, 1e-12);
  EXPECT_NEAR(got->lat_deg[0], r0->lat, 1e-12);
  EXPECT_NEAR(got->height_m[0], r0->h, 1e-9);
  EXPECT_EQ(std::vector<uint8_t>(got->descriptor(0), got->descriptor(0) + 64), r0->desc);
}

TEST_F(LandmarkStoreTest, ScaleWindowNavRankFloorAndKindApply) {
  LandmarkFilter f;
  f.limit = 10000;
  f.min_scale_m = 5;
  f.max_scale_m = 20;
  f.min_navrank = 100;
  const int64_t tile = static_cast<int64_t>(common::PackTileId(center_));
  auto got = store_->BestInTile(center_, f);
  ASSERT_TRUE(got.ok());
  const auto want = Expected(f, [&](const Row& r) { return r.tile == tile; });
  EXPECT_GT(want.size(), 50u);
  EXPECT_EQ(got->id, want);
  f.kind = DescriptorKind::kOrb;
  auto orb = store_->BestInTile(center_, f);
  ASSERT_TRUE(orb.ok());
  EXPECT_EQ(orb->id, Expected(f, [&](const Row& r) { return r.tile == tile; }));
  EXPECT_EQ(orb->descriptor_bytes, 32);
}

TEST_F(LandmarkStoreTest, CoarserAndFinerTiles) {
  LandmarkFilter f;
  f.limit = 500;
  const TileId parent = common::ParentTile(center_, 13);
  auto coarse = store_->BestInTile(parent, f);
  ASSERT_TRUE(coarse.ok());
  EXPECT_EQ(coarse->id, Expected(f, [&](const Row& r) {
              return common::ParentTile(*common::UnpackTileId(r.tile), 13) == parent;
            }));
  const TileId child{16, center_.x * 2 + 1, center_.y * 2};
  auto fine = store_->BestInTile(child, f);
  ASSERT_TRUE(fine.ok());
  const auto want =
      Expected(f, [&](const Row& r) { return *common::TileForLonLat(r.lon, r.lat, 16) == child; });
  EXPECT_GT(want.size(), 100u);
  EXPECT_EQ(fine->id, want);
}

TEST_F(LandmarkStoreTest, BaseTileQueryIsOneIndexRangeScan) {
  LandmarkFilter f;
  f.limit = 100;
  auto plan = store_->ExplainBestInTile(center_, f);
  ASSERT_TRUE(plan.ok()) << plan.status().ToString();
  std::cout << "EXPLAIN (k = 100 best of tile " << common::ToString(center_) << "):\n" << *plan;
  // On the tile's partition's copy of landmarks_tile_rank_idx (migration 0008).
  EXPECT_NE(plan->find("Index Scan using landmarks_q" + common::QuadKey(center_).substr(0, 2) +
                       "_descriptor_kind_base_tile_navrank_id_idx"),
            std::string::npos)
      << *plan;
  EXPECT_EQ(plan->find("Sort"), std::string::npos) << *plan;
  EXPECT_EQ(plan->find("Seq Scan"), std::string::npos) << *plan;
}

TEST_F(LandmarkStoreTest, BoxAndPolygon) {
  const auto b = common::TileBounds(center_);
  common::LonLatBox box{b.min_lon - 0.003, b.min_lat - 0.002, b.max_lon + 0.001, b.max_lat};
  LandmarkFilter f;
  f.limit = 1000000;
  auto got = store_->InBox(box, f);
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  EXPECT_EQ(got->id, Expected(f, [&](const Row& r) {
              return r.lon >= box.min_lon && r.lon <= box.max_lon && r.lat >= box.min_lat &&
                     r.lat <= box.max_lat;
            }));
  // A triangle: west, east and north corners.
  const double w = b.min_lon - 0.01, e = b.max_lon + 0.01, s = b.min_lat - 0.005,
               n = b.max_lat + 0.01;
  const double mx = (w + e) / 2;
  std::vector<std::pair<double, double>> tri = {{w, s}, {e, s}, {mx, n}};
  auto poly = store_->InPolygon(tri, f);
  ASSERT_TRUE(poly.ok()) << poly.status().ToString();
  auto inside = [&](const Row& r) {
    auto cross = [](double ax, double ay, double bx, double by, double px, double py) {
      return (bx - ax) * (py - ay) - (by - ay) * (px - ax);
    };
    return cross(w, s, e, s, r.lon, r.lat) > 0 && cross(e, s, mx, n, r.lon, r.lat) > 0 &&
           cross(mx, n, w, s, r.lon, r.lat) > 0;
  };
  const auto want = Expected(f, inside);
  EXPECT_GT(want.size(), 1000u);
  EXPECT_EQ(poly->id, want);
}

TEST_F(LandmarkStoreTest, BadQueriesSayWhatIsWrong) {
  LandmarkFilter f;
  auto bad_tile = store_->BestInTile({15, 1u << 15, 0}, f);
  EXPECT_EQ(bad_tile.status().code(), common::StatusCode::kInvalidArgument);
  EXPECT_NE(bad_tile.status().message().find("does not exist"), std::string::npos);
  LandmarkFilter zero;
  zero.limit = 0;
  EXPECT_NE(store_->BestInTile(center_, zero).status().message().find("must be positive"),
            std::string::npos);
  LandmarkFilter window;
  window.min_scale_m = 10;
  window.max_scale_m = 1;
  EXPECT_NE(store_->BestInTile(center_, window).status().message().find("scale window"),
            std::string::npos);
  auto nan = store_->InBox({NAN, 0, 1, 1}, f);
  EXPECT_EQ(nan.status().code(), common::StatusCode::kInvalidArgument);
  EXPECT_NE(nan.status().message().find("finite"), std::string::npos);
  auto flipped = store_->InBox({0, 10, 1, 5}, f);
  EXPECT_NE(flipped.status().message().find("south edge"), std::string::npos);
  auto bowtie = store_->InPolygon({{0, 0}, {1, 1}, {1, 0}, {0, 1}}, f);
  EXPECT_EQ(bowtie.status().code(), common::StatusCode::kInvalidArgument);
  EXPECT_NE(bowtie.status().message().find("not valid"), std::string::npos);
  EXPECT_FALSE(store_->InPolygon({{0, 0}, {1, 1}}, f).ok());
}

// db summary's per-source figures: counts as stored, a NavRank histogram by 32s and the
// footprint's area on the ellipsoid (the fixture's triangle (0 0, 1 0, 1 1): half a square
// degree at the equator, 0.5 x 111.32 x 110.57 km).
TEST_F(LandmarkStoreTest, SummaryPerSourceHasCountsHistogramAndArea) {
  ASSERT_TRUE(
      db_.conn().Execute("UPDATE reference_sources SET acquisition_date = '2012-07-31'").ok());
  auto s = store_->Summary();
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  ASSERT_EQ(s->sources.size(), 1u);
  const SourceSummary& src = s->sources[0];
  std::array<int64_t, SourceSummary::kNavRankBins> want{};
  for (const auto& r : rows_) ++want[static_cast<size_t>(r.navrank / 32)];
  EXPECT_EQ(src.navrank_histogram, want);
  EXPECT_EQ(src.landmarks, static_cast<int64_t>(rows_.size()));
  EXPECT_EQ(src.acquisition_date, "2012-07-31");
  EXPECT_NEAR(src.area_km2, 0.5 * 111.32 * 110.57, 20.0);
}

// The GIS view (migration 0007) shows every landmark once, as a 2-D point with its kind's name.
TEST_F(LandmarkStoreTest, GisViewHasOneRowPerLandmark) {
  auto v = db_.conn().Query(
      "SELECT count(*), count(*) FILTER (WHERE kind = 'orb'), "
      "bool_and(GeometryType(geom) = 'POINT' AND ST_SRID(geom) = 4326), "
      "(SELECT type FROM geometry_columns WHERE f_table_name = 'landmarks_gis') "
      "FROM landmarks_gis");
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  const auto orb = std::count_if(rows_.begin(), rows_.end(),
                                 [](const Row& r) { return r.kind == DescriptorKind::kOrb; });
  EXPECT_EQ(v->Int(0, 0), static_cast<int64_t>(rows_.size()));
  EXPECT_EQ(v->Int(0, 1), orb);
  EXPECT_EQ(v->Text(0, 2), "t");
  EXPECT_EQ(v->Text(0, 3), "POINT");
}

TEST(LandmarkStoreAntimeridian, BoxAcross180) {
  ScratchDatabase db;
  std::vector<Row> rows;
  for (double lon : {179.9995, -179.9995, 179.5, -179.5}) {
    Row r{0,
          lon,
          10.0,
          0.0,
          static_cast<int64_t>(common::PackTileId(*common::TileForLonLat(lon, 10.0, 15))),
          2.0f,
          50,
          DescriptorKind::kBrisk,
          std::vector<uint8_t>(64, 7)};
    rows.push_back(r);
  }
  Insert(db, rows);
  auto store = LandmarkStore::Open(db.conn());
  ASSERT_TRUE(store.ok());
  auto got = store->InBox({179.999, 9.9, -179.999, 10.1}, LandmarkFilter{});
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  std::vector<int64_t> ids = got->id;
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(ids, (std::vector<int64_t>{rows[0].id, rows[1].id}));
}

}  // namespace
}  // namespace navmark::server::store
