// The checks every RPC's request passes before the store is asked anything (request_checks.h),
// without a server or database; the RPC-level behaviour is service_hostile_input_test's.
#include "server/service/request_checks.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/region.h"

namespace navmark::server::service {
namespace {

v1::GetTileRequest Get(uint32_t z, uint32_t x, uint32_t y, uint32_t k) {
  v1::GetTileRequest r;
  r.mutable_tile()->set_z(z), r.mutable_tile()->set_x(x), r.mutable_tile()->set_y(y);
  r.mutable_query()->set_kind(v1::DESCRIPTOR_KIND_BRISK);
  r.mutable_query()->set_k(k);
  return r;
}

TEST(RequestChecks, TileRequests) {
  const ServiceConfig c;
  auto ok = CheckTileRequest(Get(15, 7712, 11400, 500), c);
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  EXPECT_EQ(ok->tile, (common::TileId{15, 7712, 11400}));
  EXPECT_EQ(ok->filter.limit, 500);
  EXPECT_TRUE(std::isinf(ok->filter.max_scale_m)) << "max 0 is no upper bound";
  EXPECT_EQ(CheckTileRequest(Get(31, 0, 0, 5), c).status().code(),
            common::StatusCode::kInvalidArgument);
  EXPECT_EQ(CheckTileRequest(Get(3, 8, 0, 5), c).status().code(),
            common::StatusCode::kInvalidArgument)
      << "x = 8 is off a zoom-3 grid";
  EXPECT_EQ(CheckTileRequest(Get(15, 1, 1, 0), c).status().code(),
            common::StatusCode::kInvalidArgument);
  auto big = CheckTileRequest(Get(15, 1, 1, c.max_k + 1), c);
  EXPECT_EQ(big.status().code(), common::StatusCode::kResourceExhausted);
  EXPECT_NE(big.status().message().find("ask for fewer"), std::string::npos);
  auto nan = Get(15, 1, 1, 5);
  nan.mutable_query()->set_min_scale_m(NAN);
  EXPECT_EQ(CheckTileRequest(nan, c).status().code(), common::StatusCode::kInvalidArgument);
  auto no_kind = Get(15, 1, 1, 5);
  no_kind.mutable_query()->clear_kind();
  EXPECT_NE(CheckTileRequest(no_kind, c).status().message().find("query.kind is required"),
            std::string::npos);
}

TEST(RequestChecks, RegionShapes) {
  const ServiceConfig c;
  const auto never = [] { return false; };
  v1::StreamRegionRequest box;
  box.set_zoom(15);
  box.mutable_bbox()->set_west(-97.75), box.mutable_bbox()->set_south(47.25);
  box.mutable_bbox()->set_east(-97.5), box.mutable_bbox()->set_north(47.5);
  auto b = PlanRegionShape(box, c, never);
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  EXPECT_EQ(b->tiles, *common::TilesInBox({-97.75, 47.25, -97.5, 47.5}, 15));
  EXPECT_TRUE(b->polygon_wkt.empty()) << "a box's tiles are final";

  v1::StreamRegionRequest tri = box;
  for (auto [lon, lat] :
       {std::pair{-97.75, 47.25}, {-97.5, 47.25}, {-97.625, 47.5}, {-97.75, 47.25}}) {
    auto* p = tri.mutable_polygon()->add_ring();
    p->set_lon(lon), p->set_lat(lat);
  }
  auto t = PlanRegionShape(tri, c, never);
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  EXPECT_EQ(t->tiles, b->tiles) << "a polygon's candidates are its bounding box's tiles";
  EXPECT_EQ(t->polygon_wkt, "POLYGON((-97.75 47.25,-97.5 47.25,-97.625 47.5,-97.75 47.25))");

  v1::StreamRegionRequest line = tri;
  line.mutable_polygon()->mutable_ring(2)->set_lon(-97.625);  // onto the line of the others
  line.mutable_polygon()->mutable_ring(2)->set_lat(47.25);
  EXPECT_NE(PlanRegionShape(line, c, never).status().message().find("no area"), std::string::npos);
  v1::StreamRegionRequest zoom = box;
  zoom.set_zoom(0);
  EXPECT_EQ(PlanRegionShape(zoom, c, never).status().code(), common::StatusCode::kInvalidArgument);
  v1::StreamRegionRequest none;
  none.set_zoom(15);
  EXPECT_NE(PlanRegionShape(none, c, never).status().message().find("give a region"),
            std::string::npos);
}

// A region larger than the server streams is refused before its tiles are listed: a box at
// the stream's bound, a polygon's candidates at 4x and a corridor's examined tiles at 20x.
TEST(RequestChecks, RegionsAreBoundedByTheServersStreamLimit) {
  const auto never = [] { return false; };
  v1::StreamRegionRequest box;
  box.set_zoom(15);
  box.mutable_bbox()->set_west(-97.75), box.mutable_bbox()->set_south(47.25);
  box.mutable_bbox()->set_east(-97.5), box.mutable_bbox()->set_north(47.5);
  const auto n =
      static_cast<uint32_t>(common::TilesInBox({-97.75, 47.25, -97.5, 47.5}, 15)->size());
  ASSERT_GT(n, 100u);
  ServiceConfig c;
  c.max_region_tiles = n;
  EXPECT_TRUE(PlanRegionShape(box, c, never).ok()) << "a box of exactly the bound";
  c.max_region_tiles = n - 1;
  auto over = PlanRegionShape(box, c, never);
  EXPECT_EQ(over.status().code(), common::StatusCode::kResourceExhausted);
  EXPECT_NE(over.status().message().find("at most " + std::to_string(n - 1)), std::string::npos)
      << over.status().message();

  v1::StreamRegionRequest tri = box;
  for (auto [lon, lat] : {std::pair{-97.75, 47.25}, {-97.5, 47.25}, {-97.625, 47.5}}) {
    auto* p = tri.mutable_polygon()->add_ring();
    p->set_lon(lon), p->set_lat(lat);
  }
  c.max_region_tiles = (n + 3) / 4;  // 4x holds the candidates
  EXPECT_TRUE(PlanRegionShape(tri, c, never).ok());
  c.max_region_tiles = (n - 1) / 4;
  auto big = PlanRegionShape(tri, c, never);
  EXPECT_EQ(big.status().code(), common::StatusCode::kResourceExhausted);
  EXPECT_NE(big.status().message().find("polygon"), std::string::npos) << big.status().message();

  v1::StreamRegionRequest corridor = box;
  corridor.mutable_corridor()->set_width_m(2000);
  for (auto [lon, lat] : {std::pair{-97.75, 47.3}, {-97.5, 47.45}}) {
    auto* p = corridor.mutable_corridor()->add_line();
    p->set_lon(lon), p->set_lat(lat);
  }
  c = ServiceConfig{};
  auto all = PlanRegionShape(corridor, c, never);
  ASSERT_TRUE(all.ok()) << all.status().ToString();
  // A bound too small for what the corridor examines; no floor under it (README: 20x).
  c.max_region_tiles = static_cast<uint32_t>(all->tiles.size() / 20);
  EXPECT_EQ(PlanRegionShape(corridor, c, never).status().code(),
            common::StatusCode::kResourceExhausted);
}

TEST(RequestChecks, UploadBatches) {
  const ServiceConfig c;
  v1::UploadBatchRequest u;
  u.set_flight_id("flight-7:pass.2");
  u.mutable_counts()->add_landmark_id(10);
  u.mutable_counts()->add_queried(5);
  u.mutable_counts()->add_inliers(3);
  u.mutable_counts()->add_outliers(2);
  auto sum = CheckUploadBatch(u, c);
  ASSERT_TRUE(sum.ok()) << sum.status().ToString();
  EXPECT_EQ(sum->size(), 64u);
  auto other = u;
  other.mutable_counts()->set_inliers(0, 2);
  EXPECT_NE(*CheckUploadBatch(other, c), *sum) << "other content, other checksum";
  auto too_many = u;
  too_many.mutable_counts()->set_outliers(0, 3);
  EXPECT_NE(CheckUploadBatch(too_many, c).status().message().find("queried only 5"),
            std::string::npos);
  auto day = u;
  day.mutable_counts()->set_queried(0, 864001);
  EXPECT_NE(CheckUploadBatch(day, c).status().message().find("Nothing was applied"),
            std::string::npos);
  auto bad_id = u;
  bad_id.set_flight_id("flight 7");
  EXPECT_EQ(CheckUploadBatch(bad_id, c).status().code(), common::StatusCode::kInvalidArgument);
  auto ragged = u;
  ragged.mutable_counts()->add_queried(1);
  EXPECT_NE(CheckUploadBatch(ragged, c).status().message().find("differ in length"),
            std::string::npos);
}

TEST(RequestChecks, CorrectionPages) {
  v1::ListCorrectionsRequest r;
  auto first = CheckListCorrections(r);
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(first->after, 0);
  EXPECT_EQ(first->size, 100);
  r.set_page_token("17"), r.set_page_size(5);
  EXPECT_EQ(CheckListCorrections(r)->after, 17);
  EXPECT_EQ(CheckListCorrections(r)->size, 5);
  for (const char* bad : {"x", "-1", "17 ", "12345678901"}) {
    r.set_page_token(bad);
    EXPECT_FALSE(CheckListCorrections(r).ok()) << bad;
  }
  r.set_page_token("");
  r.set_page_size(1001);
  EXPECT_FALSE(CheckListCorrections(r).ok());
}

v1::ApplyCorrectionRequest Correction(double north, double east, double down) {
  v1::ApplyCorrectionRequest r;
  r.mutable_region()->set_west(-97.75), r.mutable_region()->set_south(47.25);
  r.mutable_region()->set_east(-97.5), r.mutable_region()->set_north(47.5);
  r.set_bias_north_m(north), r.set_bias_east_m(east), r.set_bias_down_m(down);
  r.set_origin("calibration flight 12");
  return r;
}

TEST(RequestChecks, Corrections) {
  auto ok = CheckApplyCorrection(Correction(2.5, -1, 1e-12));
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  ASSERT_TRUE(ok->region.has_value());
  EXPECT_EQ(ok->region->min_lon, -97.75);
  EXPECT_EQ(ok->region->max_lat, 47.5);
  EXPECT_EQ(ok->source_id, 0);
  EXPECT_EQ(ok->bias_ned, Eigen::Vector3d(2.5, -1, 0)) << "under a nanometre is no correction";
  EXPECT_EQ(ok->origin, "calibration flight 12");

  auto code = [](const v1::ApplyCorrectionRequest& r) {
    return CheckApplyCorrection(r).status().code();
  };
  using common::StatusCode;
  EXPECT_EQ(code(Correction(4.9e-324, 0, -4.9e-324)), StatusCode::kInvalidArgument)
      << "subnormal components are zero, and a zero bias corrects nothing";
  EXPECT_EQ(code(Correction(NAN, 0, 0)), StatusCode::kInvalidArgument);
  EXPECT_EQ(code(Correction(0, 1e4 + 1, 0)), StatusCode::kInvalidArgument) << "over 10 km";
  auto r = Correction(1, 0, 0);
  r.mutable_region()->set_west(-97.4);
  EXPECT_EQ(code(r), StatusCode::kInvalidArgument) << "west of east";
  r = Correction(1, 0, 0);
  r.mutable_region()->set_north(90.5);
  EXPECT_EQ(code(r), StatusCode::kInvalidArgument) << "off the globe";
  r = Correction(1, 0, 0);
  r.clear_region();
  EXPECT_NE(CheckApplyCorrection(r).status().message().find("give a region, a reference source"),
            std::string::npos);
  r.set_source_id(3);
  EXPECT_TRUE(CheckApplyCorrection(r).ok()) << "a source without a region: all its landmarks";
  r.set_source_id(uint32_t(1) << 31);
  EXPECT_EQ(code(r), StatusCode::kNotFound) << "ids are int4: 2^31 names no source";
  EXPECT_NE(CheckApplyCorrection(r).status().message().find("2147483648"), std::string::npos);
  r = Correction(1, 0, 0);
  r.clear_origin();
  EXPECT_EQ(code(r), StatusCode::kInvalidArgument);
  r.set_origin(std::string(1001, 'o'));
  EXPECT_EQ(code(r), StatusCode::kInvalidArgument);
  r.set_origin(std::string(1000, 'o'));
  EXPECT_TRUE(CheckApplyCorrection(r).ok());
}

TEST(RequestChecks, UndoAndRecompute) {
  v1::UndoCorrectionRequest undo;
  EXPECT_EQ(CheckUndoCorrection(undo).status().code(), common::StatusCode::kNotFound);
  undo.set_id(7);
  EXPECT_EQ(*CheckUndoCorrection(undo), 7);
  undo.set_id(uint32_t(1) << 31);
  auto big = CheckUndoCorrection(undo);
  EXPECT_EQ(big.status().code(), common::StatusCode::kNotFound);
  EXPECT_NE(big.status().message().find("no correction 2147483648"), std::string::npos)
      << "not the id wrapped negative: " << big.status().message();

  v1::RecomputeNavRankRequest rec;
  EXPECT_EQ(*CheckRecomputeNavRank(rec), false) << "unspecified is touched";
  rec.set_scope(v1::RecomputeNavRankRequest::SCOPE_TOUCHED);
  EXPECT_EQ(*CheckRecomputeNavRank(rec), false);
  rec.set_scope(v1::RecomputeNavRankRequest::SCOPE_ALL);
  EXPECT_EQ(*CheckRecomputeNavRank(rec), true);
  rec.set_scope(static_cast<v1::RecomputeNavRankRequest::Scope>(5));
  EXPECT_EQ(CheckRecomputeNavRank(rec).status().code(), common::StatusCode::kInvalidArgument)
      << "an unknown scope is refused, not read as touched";
}

}  // namespace
}  // namespace navmark::server::service
