// The gRPC services end to end: a real server on loopback over a real PostGIS, called through
// real gRPC stubs.
#include <grpcpp/create_channel.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <future>
#include <map>
#include <set>
#include <sstream>

#include "common/geodesy.h"
#include "common/navrank.h"
#include "common/number_text.h"
#include "common/region.h"
#include "navmark/v1/maintenance.grpc.pb.h"
#include "navmark/v1/observations.grpc.pb.h"
#include "navmark/v1/tiles.grpc.pb.h"
#include "server/ingest/ingest.h"
#include "server/service/server_builder.h"
#include "server/store/landmark_store.h"
#include "support/service_fixture.h"

namespace navmark::server::service {
namespace {
using testing::ScratchDatabase;

using testing::kAircraftToken;
using testing::kOperatorToken;
using testing::kPlannerToken;
constexpr const char* kPlanner = kPlannerToken;
constexpr const char* kAircraft = kAircraftToken;
constexpr const char* kOperator = kOperatorToken;

class ServiceTest : public testing::ServiceFixture {
 protected:
  void SetUp() override {
    ServiceFixture::SetUp();
    tiles_ = v1::TileService::NewStub(channel_);
    obs_ = v1::ObservationService::NewStub(channel_);
    maint_ = v1::MaintenanceService::NewStub(channel_);
  }

  v1::GetTileRequest TileRequest(uint32_t k) const {
    v1::GetTileRequest r;
    r.mutable_tile()->set_z(tile_.z);
    r.mutable_tile()->set_x(tile_.x);
    r.mutable_tile()->set_y(tile_.y);
    *r.mutable_query() = Query(k);
    return r;
  }

  grpc::Status Get(const v1::GetTileRequest& req, v1::GetTileResponse* resp,
                   const char* token = kAircraft) {
    return tiles_->GetTile(Ctx(token).get(), req, resp);
  }

  std::unique_ptr<v1::TileService::Stub> tiles_;
  std::unique_ptr<v1::ObservationService::Stub> obs_;
  std::unique_ptr<v1::MaintenanceService::Stub> maint_;
};

TEST_F(ServiceTest, GetTileSendsTheStoresBestLandmarksColumnPacked) {
  v1::GetTileResponse resp;
  ASSERT_TRUE(Get(TileRequest(100), &resp).ok());
  auto store = store::LandmarkStore::Open(db_.conn());
  ASSERT_TRUE(store.ok());
  store::LandmarkFilter f;
  f.limit = 100;
  auto want = store->BestInTile(tile_, f);
  ASSERT_TRUE(want.ok());
  const auto& c = resp.landmarks();
  ASSERT_EQ(c.id_size(), static_cast<int>(want->size()));
  ASSERT_GT(c.id_size(), 50);
  EXPECT_EQ(c.descriptor_bytes(), 64u);
  ASSERT_EQ(c.descriptors().size(), want->descriptors.size());
  EXPECT_EQ(
      0, std::memcmp(c.descriptors().data(), want->descriptors.data(), want->descriptors.size()));
  ASSERT_EQ(c.navrank().size(), want->size());
  for (int i = 0; i < c.id_size(); ++i) {
    EXPECT_EQ(c.id(i), want->id[i]);
    EXPECT_EQ(static_cast<uint8_t>(c.navrank()[i]), want->navrank[i]);
    EXPECT_DOUBLE_EQ(c.lat_deg(i), want->lat_deg[i]);
    EXPECT_DOUBLE_EQ(c.lon_deg(i), want->lon_deg[i]);
    EXPECT_DOUBLE_EQ(c.height_m(i), want->height_m[i]);
    EXPECT_FLOAT_EQ(c.sigma_h_m(i), want->sigma_h_m[i]);
  }
  EXPECT_FALSE(resp.etag().empty());
  EXPECT_FALSE(resp.not_modified());
}

TEST_F(ServiceTest, CurrentEtagGetsNotModifiedWithoutPayload) {
  v1::GetTileResponse first, second, other;
  ASSERT_TRUE(Get(TileRequest(100), &first).ok());
  auto req = TileRequest(100);
  req.set_if_none_match(first.etag());
  ASSERT_TRUE(Get(req, &second).ok());
  EXPECT_TRUE(second.not_modified());
  EXPECT_EQ(second.etag(), first.etag());
  EXPECT_EQ(second.landmarks().id_size(), 0);
  EXPECT_TRUE(second.landmarks().descriptors().empty());
  // Another query of the same tile is another resource.
  auto req50 = TileRequest(50);
  req50.set_if_none_match(first.etag());
  ASSERT_TRUE(Get(req50, &other).ok());
  EXPECT_FALSE(other.not_modified());
  EXPECT_EQ(other.landmarks().id_size(), 50);
}

v1::UploadBatchRequest Batch(const std::string& flight, uint32_t seq,
                             const std::vector<std::array<int64_t, 4>>& rows) {
  v1::UploadBatchRequest b;
  b.set_flight_id(flight);
  b.set_seq(seq);
  for (const auto& r : rows) {
    b.mutable_counts()->add_landmark_id(r[0]);
    b.mutable_counts()->add_queried(static_cast<uint32_t>(r[1]));
    b.mutable_counts()->add_inliers(static_cast<uint32_t>(r[2]));
    b.mutable_counts()->add_outliers(static_cast<uint32_t>(r[3]));
  }
  return b;
}

TEST_F(ServiceTest, UploadAppliesEachBatchOnceAndNavRankFollowsEq80) {
  v1::GetTileResponse before;
  ASSERT_TRUE(Get(TileRequest(100), &before).ok());
  const auto& ids = before.landmarks().id();
  ASSERT_GE(ids.size(), 4);
  // m(Q), m(I), m(O) for three landmarks of the tile.
  const std::vector<std::array<int64_t, 4>> rows = {
      {ids[1], 4, 4, 0}, {ids[2], 4, 1, 0}, {ids[3], 3, 0, 2}};
  v1::UploadBatchResponse r1, r2, r3;
  ASSERT_TRUE(obs_->UploadBatch(Ctx(kAircraft).get(), Batch("F1", 0, rows), &r1).ok());
  EXPECT_FALSE(r1.already_applied());
  // The same batch again: acknowledged, not applied twice.
  ASSERT_TRUE(obs_->UploadBatch(Ctx(kAircraft).get(), Batch("F1", 0, rows), &r2).ok());
  EXPECT_TRUE(r2.already_applied());
  // Same number, other content: refused, nothing changes.
  auto conflict = obs_->UploadBatch(Ctx(kAircraft).get(), Batch("F1", 0, {{ids[1], 9, 9, 0}}), &r3);
  EXPECT_EQ(conflict.error_code(), grpc::StatusCode::ALREADY_EXISTS);
  EXPECT_NE(conflict.error_message().find("other content"), std::string::npos);
  EXPECT_EQ(
      db_.Scalar(
          "SELECT sum(queried) || '/' || sum(inliers) || '/' || sum(outliers) FROM landmark_stats"),
      "11/5/2");

  // The upload recomputed NavRank for what it touched; the retry had nothing left to do.
  EXPECT_EQ(r1.navrank_updated(), 3u);
  EXPECT_EQ(r2.navrank_updated(), 0u);
  EXPECT_EQ(db_.Scalar("SELECT count(*) FROM landmark_stats WHERE dirty"), "0");
  v1::RecomputeNavRankRequest rq;
  v1::RecomputeNavRankResponse rr;
  const double r_max =
      std::stod(db_.Scalar("SELECT max_response FROM descriptor_kinds WHERE id = 1"));
  for (const auto& r : rows) {
    const float response =
        std::stof(db_.Scalar("SELECT response FROM landmarks WHERE id = " + std::to_string(r[0])));
    const int want = common::NavRank(response, static_cast<float>(r_max), r[1], r[2], r[3], {});
    EXPECT_EQ(db_.Scalar("SELECT navrank FROM landmarks WHERE id = " + std::to_string(r[0])),
              std::to_string(want));
  }
  // By hand, eq. 80 with tau = (0, 1, 127, 255): 4/4 inliers -> 255; 1/4 -> 159; outlier -> 0.
  EXPECT_EQ(db_.Scalar("SELECT navrank FROM landmarks WHERE id = " + std::to_string(ids[1])),
            "255");
  EXPECT_EQ(db_.Scalar("SELECT navrank FROM landmarks WHERE id = " + std::to_string(ids[2])),
            "159");
  EXPECT_EQ(db_.Scalar("SELECT navrank FROM landmarks WHERE id = " + std::to_string(ids[3])), "0");
  // Nothing left to do; and the tile's etag moved with its content.
  ASSERT_TRUE(maint_->RecomputeNavRank(Ctx(kOperator).get(), rq, &rr).ok());
  EXPECT_EQ(rr.landmarks_updated(), 0u);
  auto req = TileRequest(100);
  req.set_if_none_match(before.etag());
  v1::GetTileResponse after;
  ASSERT_TRUE(Get(req, &after).ok());
  EXPECT_FALSE(after.not_modified());
  EXPECT_NE(after.etag(), before.etag());
  EXPECT_EQ(after.landmarks().id(0), ids[1]);  // the 4/4 inlier now ranks first
}

// Replies kept by etag: a second fetch of an unchanged tile is served from memory and equals
// the first byte for byte; an upload that changes NavRank is visible on the very next fetch,
// and a write made straight to the store (no server involved) is too.
TEST_F(ServiceTest, KeptRepliesAreTheStoresCurrentOnes) {
  v1::GetTileResponse first, second;
  ASSERT_TRUE(Get(TileRequest(100), &first).ok());
  const auto before = server_->tile_reply_cache_stats();
  ASSERT_TRUE(Get(TileRequest(100), &second).ok());
  const auto after = server_->tile_reply_cache_stats();
  EXPECT_EQ(after.hits, before.hits + 1);
  EXPECT_EQ(second.SerializeAsString(), first.SerializeAsString());
  EXPECT_GT(after.bytes, 0);

  const auto& ids = first.landmarks().id();
  ASSERT_GE(ids.size(), 60);
  const int64_t last = ids[59];  // ranked 60th: four inliers make it first
  v1::UploadBatchResponse r;
  ASSERT_TRUE(
      obs_->UploadBatch(Ctx(kAircraft).get(), Batch("CACHE", 0, {{last, 4, 4, 0}}), &r).ok());
  v1::GetTileResponse third;
  ASSERT_TRUE(Get(TileRequest(100), &third).ok());
  EXPECT_NE(third.etag(), first.etag());
  EXPECT_EQ(third.landmarks().id(0), last);
  EXPECT_EQ(static_cast<uint8_t>(third.landmarks().navrank()[0]), 255);

  // Behind the server's back: the trigger bumps the tile's version, so the etag moves.
  ASSERT_TRUE(db_.conn()
                  .Execute("UPDATE landmarks SET navrank = 1 WHERE id = " + std::to_string(last))
                  .ok());
  v1::GetTileResponse fourth;
  ASSERT_TRUE(Get(TileRequest(100), &fourth).ok());
  EXPECT_NE(fourth.etag(), third.etag());
  EXPECT_NE(fourth.landmarks().id(0), last);
  EXPECT_EQ(db_.Scalar("SELECT count(*) FROM landmarks WHERE id = " +
                       std::to_string(fourth.landmarks().id(0)) + " AND navrank = " +
                       std::to_string(static_cast<uint8_t>(fourth.landmarks().navrank()[0]))),
            "1");
}

TEST_F(ServiceTest, EveryErrorSaysWhatIsWrong) {
  struct Case {
    const char* name;
    grpc::Status status;
    grpc::StatusCode code;
    const char* text;
  };
  v1::GetTileResponse resp;
  auto bad_tile = TileRequest(10);
  bad_tile.mutable_tile()->set_x(1u << 20);
  auto bad_zoom = TileRequest(10);
  bad_zoom.mutable_tile()->set_z(31);
  auto nan = TileRequest(10);
  nan.mutable_query()->set_max_scale_m(NAN);
  auto big_k = TileRequest(50001);
  auto unknown_kind = TileRequest(10);
  unknown_kind.mutable_query()->set_kind(static_cast<v1::DescriptorKind>(9));
  auto no_kind = TileRequest(10);
  no_kind.mutable_query()->set_kind(v1::DESCRIPTOR_KIND_UNSPECIFIED);
  const auto id = std::stoll(db_.Scalar("SELECT min(id) FROM landmarks"));
  v1::UploadBatchResponse ur;
  v1::RecomputeNavRankResponse rr;
  std::vector<Case> cases = {
      {"bad tile", Get(bad_tile, &resp), grpc::StatusCode::INVALID_ARGUMENT, "does not exist"},
      {"bad zoom", Get(bad_zoom, &resp), grpc::StatusCode::INVALID_ARGUMENT, "out of range"},
      {"NaN scale", Get(nan, &resp), grpc::StatusCode::INVALID_ARGUMENT, "finite"},
      {"k over limit", Get(big_k, &resp), grpc::StatusCode::RESOURCE_EXHAUSTED, "limit of 50000"},
      {"unknown kind", Get(unknown_kind, &resp), grpc::StatusCode::INVALID_ARGUMENT,
       "unknown descriptor kind"},
      {"no kind", Get(no_kind, &resp), grpc::StatusCode::INVALID_ARGUMENT, "kind is required"},
      {"no token", Get(TileRequest(10), &resp, nullptr), grpc::StatusCode::UNAUTHENTICATED,
       "Bearer"},
      {"bad token", Get(TileRequest(10), &resp, "not-a-real-token-x"),
       grpc::StatusCode::UNAUTHENTICATED, "unknown token"},
      {"planner uploads",
       obs_->UploadBatch(Ctx(kPlanner).get(), Batch("F2", 0, {{id, 1, 1, 0}}), &ur),
       grpc::StatusCode::PERMISSION_DENIED, "needs the role aircraft"},
      {"aircraft recomputes", maint_->RecomputeNavRank(Ctx(kAircraft).get(), {}, &rr),
       grpc::StatusCode::PERMISSION_DENIED, "operator"},
      {"unknown landmark",
       obs_->UploadBatch(Ctx(kAircraft).get(),
                         Batch("F3", 0, {{id, 1, 1, 0}, {999999999, 1, 0, 0}}), &ur),
       grpc::StatusCode::INVALID_ARGUMENT, "not in this store"},
      {"inliers + outliers > queried",
       obs_->UploadBatch(Ctx(kAircraft).get(), Batch("F4", 0, {{id, 2, 2, 1}}), &ur),
       grpc::StatusCode::INVALID_ARGUMENT, "queried only 2"},
      {"bad flight id",
       obs_->UploadBatch(Ctx(kAircraft).get(), Batch("no spaces", 0, {{id, 1, 1, 0}}), &ur),
       grpc::StatusCode::INVALID_ARGUMENT, "flight_id"},
  };
  for (const auto& c : cases) {
    EXPECT_EQ(c.status.error_code(), c.code) << c.name << ": " << c.status.error_message();
    EXPECT_NE(c.status.error_message().find(c.text), std::string::npos)
        << c.name << ": " << c.status.error_message();
  }
  // None of the refused calls changed anything.
  EXPECT_EQ(db_.Scalar("SELECT count(*) FROM landmark_stats"), "0");
  EXPECT_EQ(db_.Scalar("SELECT count(*) FROM upload_batches"), "0");
}

TEST_F(ServiceTest, PositionCorrectionMovesARegionAndUndoMovesItBack) {
  auto fp = db_.conn().Query(
      "SELECT ST_XMin(footprint), ST_YMin(footprint), ST_XMax(footprint), "
      "ST_YMax(footprint) FROM reference_sources");
  ASSERT_TRUE(fp.ok());
  const double w = fp->Double(0, 0), s0 = fp->Double(0, 1), e = fp->Double(0, 2),
               n = fp->Double(0, 3);
  const double mid = (w + e) / 2;  // correct the west half only
  struct P {
    double lon, lat, h;
  };
  auto snapshot = [&] {
    std::map<int64_t, P> m;
    auto r = db_.conn().Query(
        "SELECT id, ST_X(position), ST_Y(position), ST_Z(position), base_tile FROM landmarks");
    for (int i = 0; i < r->rows(); ++i) {
      m[r->Int(i, 0)] = {r->Double(i, 1), r->Double(i, 2), r->Double(i, 3)};
      // Tiles stay consistent with positions.
      EXPECT_EQ(r->Int(i, 4), static_cast<int64_t>(common::PackTileId(
                                  *common::TileForLonLat(r->Double(i, 1), r->Double(i, 2), 15))));
    }
    return m;
  };
  const auto before = snapshot();
  v1::ApplyCorrectionRequest req;
  req.mutable_region()->set_west(w), req.mutable_region()->set_south(s0);
  req.mutable_region()->set_east(mid), req.mutable_region()->set_north(n);
  req.set_bias_north_m(5), req.set_bias_east_m(-3), req.set_bias_down_m(2);
  req.set_origin("calibration flight 1");
  v1::Correction c;
  auto denied = maint_->ApplyCorrection(Ctx(kAircraft).get(), req, &c);
  EXPECT_EQ(denied.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  auto bad = req;
  bad.set_bias_north_m(NAN);
  EXPECT_EQ(maint_->ApplyCorrection(Ctx(kOperator).get(), bad, &c).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  bad.set_bias_north_m(5e6);
  auto huge = maint_->ApplyCorrection(Ctx(kOperator).get(), bad, &c);
  EXPECT_NE(huge.error_message().find("in metres"), std::string::npos) << huge.error_message();
  ASSERT_EQ(snapshot().size(), before.size());

  ASSERT_TRUE(maint_->ApplyCorrection(Ctx(kOperator).get(), req, &c).ok());
  const auto after = snapshot();
  int64_t moved = 0;
  for (const auto& [id, p] : before) {
    const auto& q = after.at(id);
    const common::LocalNed ned({common::DegToRad(p.lat), common::DegToRad(p.lon), p.h});
    const Eigen::Vector3d d = ned.ToNed({common::DegToRad(q.lat), common::DegToRad(q.lon), q.h});
    if (p.lon <= mid) {
      ++moved;
      // The bias is subtracted (section 3.6.1): each landmark moves by -b in its NED frame.
      EXPECT_NEAR((d - Eigen::Vector3d(-5, 3, -2)).norm(), 0, 1e-6) << id;
    } else {
      EXPECT_EQ(d.norm(), 0) << "landmark " << id << " outside the region moved";
    }
  }
  EXPECT_GT(moved, 100);
  EXPECT_EQ(c.landmarks_moved(), static_cast<uint64_t>(moved));

  v1::ListCorrectionsResponse list;
  ASSERT_TRUE(maint_->ListCorrections(Ctx(kOperator).get(), {}, &list).ok());
  ASSERT_EQ(list.corrections_size(), 1);
  EXPECT_EQ(list.corrections(0).origin(), "calibration flight 1");
  EXPECT_TRUE(list.corrections(0).undone_at().empty());

  v1::UndoCorrectionRequest undo;
  undo.set_id(c.id());
  v1::Correction undone;
  ASSERT_TRUE(maint_->UndoCorrection(Ctx(kOperator).get(), undo, &undone).ok());
  EXPECT_FALSE(undone.undone_at().empty());
  const auto restored = snapshot();
  for (const auto& [id, p] : before) {
    const auto& q = restored.at(id);
    // Undo restores the recorded positions: bit for bit, not by shifting back.
    EXPECT_TRUE(p.lon == q.lon && p.lat == q.lat && p.h == q.h) << id;
  }
  EXPECT_EQ(maint_->UndoCorrection(Ctx(kOperator).get(), undo, &undone).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
  undo.set_id(999);
  EXPECT_EQ(maint_->UndoCorrection(Ctx(kOperator).get(), undo, &undone).error_code(),
            grpc::StatusCode::NOT_FOUND);
}

// A calibration flight estimates one bias per reference source: the correction moves exactly
// that source's landmarks, their tiles' etags change (and only theirs), undo restores every
// position and tile bit for bit, and corrections come off in reverse order.
TEST_F(ServiceTest, SourceCorrectionMovesOnlyThatSourceAndUndoRestoresItBitForBit) {
  // A second source: a copy of the first's record, owning the landmarks east of the middle.
  auto src = db_.conn().Query(
      "INSERT INTO reference_sources (path, content_sha256, settings_sha256, settings, "
      "descriptor_kind, crs_name, crs_wkt, gsd_m, width_px, height_px, footprint) "
      "SELECT path || '-copy', content_sha256, 'other', settings, descriptor_kind, crs_name, "
      "crs_wkt, gsd_m, width_px, height_px, footprint FROM reference_sources ORDER BY id LIMIT 1 "
      "RETURNING id, ST_XMin(footprint), ST_XMax(footprint)");
  ASSERT_TRUE(src.ok()) << src.status().message();
  const int second = static_cast<int>(src->Int(0, 0));
  const double mid = (src->Double(0, 1) + src->Double(0, 2)) / 2;
  ASSERT_TRUE(db_.conn()
                  .Query("UPDATE landmarks SET source_id = $1 WHERE ST_X(position) > $2",
                         {std::to_string(second), common::ExactText(mid)})
                  .ok());
  // Positions as stored (hex WKB: every bit), source and tile per landmark.
  struct Row {
    std::string wkb;
    int source;
    int64_t tile;
  };
  auto snapshot = [&] {
    std::map<int64_t, Row> m;
    auto r = db_.conn().Query(
        "SELECT id, encode(ST_AsEWKB(position), 'hex'), source_id, base_tile FROM landmarks");
    for (int i = 0; i < r->rows(); ++i)
      m[r->Int(i, 0)] = {std::string(r->Text(i, 1)), int(r->Int(i, 2)), r->Int(i, 3)};
    return m;
  };
  // Etag of each base tile, and whether source 2 has a landmark in it.
  auto etags = [&] {
    std::map<int64_t, std::pair<std::string, bool>> m;
    auto r = db_.conn().Query(
        "SELECT base_tile, bool_or(source_id = $1) FROM landmarks "
        "GROUP BY base_tile",
        {std::to_string(second)});
    for (int i = 0; i < r->rows(); ++i) {
      v1::GetTileRequest req = TileRequest(1000);
      const common::TileId t = *common::UnpackTileId(uint64_t(r->Int(i, 0)));
      req.mutable_tile()->set_z(t.z), req.mutable_tile()->set_x(t.x),
          req.mutable_tile()->set_y(t.y);
      v1::GetTileResponse resp;
      EXPECT_TRUE(Get(req, &resp).ok());
      // The wire names each landmark's source.
      EXPECT_EQ(resp.landmarks().source_id_size(), resp.landmarks().id_size());
      m[r->Int(i, 0)] = {resp.etag(), r->Text(i, 1) == std::string("t")};
    }
    return m;
  };
  const auto before = snapshot();
  const auto tags0 = etags();

  v1::ApplyCorrectionRequest req;  // no region: the whole source
  req.set_source_id(uint32_t(second));
  req.set_bias_north_m(6), req.set_bias_east_m(-8), req.set_bias_down_m(5);
  req.set_origin("calibration flight cal-1");
  v1::Correction c;
  ASSERT_TRUE(maint_->ApplyCorrection(Ctx(kOperator).get(), req, &c).ok());
  EXPECT_EQ(c.source_id(), uint32_t(second));
  const auto after = snapshot();
  int64_t moved = 0;
  for (const auto& [id, b] : before) {
    const Row& a = after.at(id);
    if (b.source == second) {
      ++moved;
      EXPECT_NE(a.wkb, b.wkb) << id;
    } else {
      EXPECT_EQ(a.wkb, b.wkb) << "landmark " << id << " of the other source moved";
      EXPECT_EQ(a.tile, b.tile);
    }
  }
  EXPECT_GT(moved, 50);
  EXPECT_EQ(c.landmarks_moved(), uint64_t(moved));
  const auto tags1 = etags();
  int changed = 0;
  for (const auto& [tile, tag] : tags0) {
    if (!tags1.count(tile)) continue;  // every landmark moved out of it
    if (tag.second) {
      EXPECT_NE(tags1.at(tile).first, tag.first) << "tile " << tile << " kept its etag";
      ++changed;
    } else if (!tags1.at(tile).second) {
      EXPECT_EQ(tags1.at(tile).first, tag.first) << "tile " << tile << " of source 1 changed";
    }
  }
  EXPECT_GT(changed, 0);
  // An unknown source, and no landmarks named at all.
  auto bad = req;
  bad.set_source_id(9999);
  EXPECT_EQ(maint_->ApplyCorrection(Ctx(kOperator).get(), bad, &c).error_code(),
            grpc::StatusCode::NOT_FOUND);
  bad.set_source_id(0);
  EXPECT_EQ(maint_->ApplyCorrection(Ctx(kOperator).get(), bad, &c).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);

  // A second correction over the same landmarks: the first cannot come off before it.
  auto again = req;
  again.set_bias_north_m(-1), again.set_bias_east_m(0.5), again.set_bias_down_m(0);
  v1::Correction c2;
  ASSERT_TRUE(maint_->ApplyCorrection(Ctx(kOperator).get(), again, &c2).ok());
  v1::UndoCorrectionRequest undo;
  undo.set_id(c.id());
  v1::Correction u;
  const grpc::Status refused = maint_->UndoCorrection(Ctx(kOperator).get(), undo, &u);
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(refused.error_message().find("undo " + std::to_string(c2.id()) + " first"),
            std::string::npos)
      << refused.error_message();
  undo.set_id(c2.id());
  ASSERT_TRUE(maint_->UndoCorrection(Ctx(kOperator).get(), undo, &u).ok());
  EXPECT_EQ(snapshot().at(after.begin()->first).wkb, after.begin()->second.wkb);
  undo.set_id(c.id());
  ASSERT_TRUE(maint_->UndoCorrection(Ctx(kOperator).get(), undo, &u).ok());
  const auto restored = snapshot();
  ASSERT_EQ(restored.size(), before.size());
  for (const auto& [id, b] : before) {
    EXPECT_EQ(restored.at(id).wkb, b.wkb) << id;
    EXPECT_EQ(restored.at(id).tile, b.tile) << id;
  }
  // Undone corrections still change etags: the tiles' contents changed back.
  const auto tags2 = etags();
  for (const auto& [tile, tag] : tags0) {
    if (tag.second) {
      EXPECT_NE(tags2.at(tile).first, tag.first);
    }
  }
}

TEST(ConnectionPool, StatementTimeoutEndsInDeadlineExceeded) {
  testing::ScratchDatabase db;
  ConnectionPool::Options po;
  po.size = 1;
  po.statement_timeout_ms = 50;
  auto pool = ConnectionPool::Open(db.conninfo(), po);
  ASSERT_TRUE(pool.ok()) << pool.status().ToString();
  auto lease = (*pool)->Acquire();
  ASSERT_TRUE(lease.ok());
  auto slow = lease->conn().Query("SELECT pg_sleep(2)");
  ASSERT_FALSE(slow.ok());
  EXPECT_EQ(slow.status().code(), common::StatusCode::kDeadlineExceeded);
  EXPECT_NE(slow.status().message().find("statement timeout"), std::string::npos);
  EXPECT_TRUE(lease->conn().Query("SELECT 1").ok()) << "the connection stays usable";
}

std::vector<v1::RegionTile> ReadStream(grpc::ClientReader<v1::RegionTile>* r, int limit = 1 << 30) {
  std::vector<v1::RegionTile> out;
  v1::RegionTile t;
  while (static_cast<int>(out.size()) < limit && r->Read(&t)) out.push_back(t);
  return out;
}

TEST_F(ServiceTest, RegionStreamCoversTheBoxAndResumesAfterACut) {
  auto fp = db_.conn().Query(
      "SELECT ST_XMin(footprint), ST_YMin(footprint), ST_XMax(footprint), "
      "ST_YMax(footprint) FROM reference_sources");
  ASSERT_TRUE(fp.ok());
  v1::StreamRegionRequest req;
  req.mutable_bbox()->set_west(fp->Double(0, 0));
  req.mutable_bbox()->set_south(fp->Double(0, 1));
  req.mutable_bbox()->set_east(fp->Double(0, 2));
  req.mutable_bbox()->set_north(fp->Double(0, 3));
  req.set_zoom(15);
  *req.mutable_query() = Query(200);
  const auto want = *common::TilesInBox(
      {fp->Double(0, 0), fp->Double(0, 1), fp->Double(0, 2), fp->Double(0, 3)}, 15);
  ASSERT_GE(want.size(), 4u);

  // Cut after two tiles (the client drops the connection) ...
  auto ctx1 = Ctx(kPlanner);
  auto r1 = tiles_->StreamRegion(ctx1.get(), req);
  const auto first = ReadStream(r1.get(), 2);
  ASSERT_EQ(first.size(), 2u);
  ctx1->TryCancel();
  (void)r1->Finish();
  EXPECT_EQ(first[0].total(), want.size());
  // ... and resume with the last token: the rest, from index 2.
  auto resume = req;
  resume.set_resume_token(first.back().resume_token());
  auto ctx2 = Ctx(kPlanner);
  auto r2 = tiles_->StreamRegion(ctx2.get(), resume);
  const auto rest = ReadStream(r2.get());
  ASSERT_TRUE(r2->Finish().ok());
  ASSERT_EQ(rest.size(), want.size() - 2);
  EXPECT_EQ(rest.front().index(), 2u);
  std::vector<common::TileId> got;
  for (const auto& v : {first, rest}) {
    for (const auto& t : v) {
      got.push_back(
          {static_cast<int>(t.tile().tile().z()), t.tile().tile().x(), t.tile().tile().y()});
    }
  }
  EXPECT_EQ(got, want);
  // The streamed tile equals the single-tile answer.
  for (const auto& t : rest) {
    if (t.tile().landmarks().id_size() == 0) continue;
    v1::GetTileRequest one;
    *one.mutable_tile() = t.tile().tile();
    *one.mutable_query() = Query(200);
    v1::GetTileResponse single;
    ASSERT_TRUE(Get(one, &single).ok());
    EXPECT_EQ(single.SerializeAsString(), t.tile().SerializeAsString());
  }
  // Held tiles come back as not modified, without landmarks.
  auto held = req;
  for (const auto& t : rest) {
    auto* h = held.add_held();
    *h->mutable_tile() = t.tile().tile();
    h->set_etag(t.tile().etag());
  }
  auto ctx3 = Ctx(kAircraft);
  auto r3 = tiles_->StreamRegion(ctx3.get(), held);
  const auto again = ReadStream(r3.get());
  ASSERT_TRUE(r3->Finish().ok());
  int unchanged = 0;
  for (const auto& t : again) unchanged += t.tile().not_modified();
  EXPECT_EQ(unchanged, static_cast<int>(rest.size()));
}

TEST_F(ServiceTest, RegionStreamRefusesBadRequests) {
  auto status_of = [&](const v1::StreamRegionRequest& r) {
    auto ctx = Ctx(kPlanner);
    auto reader = tiles_->StreamRegion(ctx.get(), r);
    ReadStream(reader.get());
    return reader->Finish();
  };
  v1::StreamRegionRequest none;
  none.set_zoom(15);
  *none.mutable_query() = Query(10);
  auto s1 = status_of(none);
  EXPECT_EQ(s1.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s1.error_message().find("give a region"), std::string::npos);
  auto huge = none;
  huge.mutable_bbox()->set_west(-100), huge.mutable_bbox()->set_south(47);
  huge.mutable_bbox()->set_east(-98), huge.mutable_bbox()->set_north(48);
  auto s2 = status_of(huge);
  EXPECT_EQ(s2.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(s2.error_message().find("at most 20000"), std::string::npos) << s2.error_message();
  auto small = none;
  small.mutable_bbox()->set_west(-97.7), small.mutable_bbox()->set_south(47.38);
  small.mutable_bbox()->set_east(-97.69), small.mutable_bbox()->set_north(47.39);
  small.set_resume_token("r1.0123456789abcdef.1");
  auto s3 = status_of(small);
  EXPECT_EQ(s3.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s3.error_message().find("another region"), std::string::npos);
  // A triangle streams a subset of its bounding box's tiles.
  auto tri = none;
  for (auto [lon, lat] :
       std::vector<std::pair<double, double>>{{-97.70, 47.37}, {-97.60, 47.37}, {-97.70, 47.45}}) {
    auto* p = tri.mutable_polygon()->add_ring();
    p->set_lon(lon), p->set_lat(lat);
  }
  auto ctx = Ctx(kPlanner);
  auto reader = tiles_->StreamRegion(ctx.get(), tri);
  const auto tiles = ReadStream(reader.get());
  ASSERT_TRUE(reader->Finish().ok());
  const auto box = *common::TilesInBox({-97.70, 47.37, -97.60, 47.45}, 15);
  EXPECT_GT(tiles.size(), box.size() / 3);
  EXPECT_LT(tiles.size(), box.size());
}

// SurveyRegion counts exactly what StreamRegion sends: per tile the same etag, as many
// landmarks, their NavRank histogram, the reply's size within a few bytes per landmark; held
// tiles are current until a landmark of theirs changes; its tokens resume only a survey.
TEST_F(ServiceTest, RegionSurveyCountsWhatTheStreamSends) {
  const auto fp = Footprint();
  v1::StreamRegionRequest req;
  req.mutable_bbox()->set_west(fp.min_lon), req.mutable_bbox()->set_east(fp.max_lon);
  req.mutable_bbox()->set_south(fp.min_lat), req.mutable_bbox()->set_north(fp.max_lat);
  req.set_zoom(15);
  *req.mutable_query() = Query(150);
  auto survey = [&](const v1::StreamRegionRequest& r, grpc::Status* st) {
    auto ctx = Ctx(kPlanner);
    auto reader = tiles_->SurveyRegion(ctx.get(), r);
    std::vector<v1::TileSurvey> out;
    for (v1::TileSurvey t; reader->Read(&t);) out.push_back(t);
    *st = reader->Finish();
    return out;
  };
  grpc::Status st;
  const auto counted = survey(req, &st);
  ASSERT_TRUE(st.ok()) << st.error_message();
  auto ctx = Ctx(kPlanner);
  auto reader = tiles_->StreamRegion(ctx.get(), req);
  const auto sent = ReadStream(reader.get());
  ASSERT_TRUE(reader->Finish().ok());
  ASSERT_EQ(counted.size(), sent.size());
  ASSERT_GE(sent.size(), 4u);
  int with_landmarks = 0, capped = 0;
  for (size_t i = 0; i < sent.size(); ++i) {
    const auto& c = counted[i];
    const auto& t = sent[i].tile();
    EXPECT_EQ(c.tile().SerializeAsString(), t.tile().SerializeAsString());
    EXPECT_EQ(c.index(), i);
    EXPECT_EQ(c.etag(), t.etag());
    EXPECT_FALSE(c.held_current());
    ASSERT_EQ(c.landmarks(), static_cast<uint32_t>(t.landmarks().id_size()));
    std::vector<uint32_t> bins(8, 0);
    for (unsigned char r : t.landmarks().navrank()) ++bins[r / 32];
    EXPECT_EQ(std::vector<uint32_t>(c.navrank_histogram().begin(), c.navrank_histogram().end()),
              bins);
    const double actual = static_cast<double>(t.ByteSizeLong());
    if (c.landmarks() > 0) {
      EXPECT_NEAR(static_cast<double>(c.reply_bytes()), actual, 8.0 * c.landmarks() + 64) << i;
    }
    with_landmarks += c.landmarks() > 0;
    capped += c.landmarks() == 150;
  }
  EXPECT_GE(with_landmarks, 2);
  EXPECT_GE(capped, 1) << "k = 150 caps the busiest tile";
  // Held with the current etags: current; one landmark moved: its tile is not.
  auto held = req;
  for (const auto& c : counted) {
    auto* h = held.add_held();
    *h->mutable_tile() = c.tile();
    h->set_etag(c.etag());
  }
  const auto again = survey(held, &st);
  ASSERT_TRUE(st.ok());
  for (const auto& c : again) EXPECT_TRUE(c.held_current()) << c.index();
  ASSERT_TRUE(db_.conn()
                  .Execute("UPDATE landmarks SET navrank = 255 - navrank WHERE id = (SELECT id "
                           "FROM landmarks WHERE base_tile = " +
                           std::to_string(common::PackTileId(tile_)) + " ORDER BY id LIMIT 1)")
                  .ok());
  const auto after = survey(held, &st);
  ASSERT_TRUE(st.ok());
  int stale = 0;
  for (const auto& c : after) {
    const bool busiest = c.tile().x() == tile_.x && c.tile().y() == tile_.y;
    EXPECT_EQ(c.held_current(), !busiest) << c.index();
    stale += !c.held_current();
  }
  EXPECT_EQ(stale, 1);
  // A survey's token resumes the survey where it stopped, and is refused by StreamRegion.
  auto resume = req;
  resume.set_resume_token(counted[1].resume_token());
  const auto rest = survey(resume, &st);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(rest.size(), counted.size() - 2);
  EXPECT_EQ(rest.front().index(), 2u);
  auto ctx2 = Ctx(kPlanner);
  auto r2 = tiles_->StreamRegion(ctx2.get(), resume);
  ReadStream(r2.get());
  EXPECT_EQ(r2->Finish().error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  // The same limits as the stream.
  auto huge = req;
  huge.mutable_bbox()->set_west(-100), huge.mutable_bbox()->set_south(47);
  huge.mutable_bbox()->set_east(-98), huge.mutable_bbox()->set_north(48);
  survey(huge, &st);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
}

// Makes a self-signed certificate for localhost and 127.0.0.1 with the openssl tool.
void MakeCertificate(const std::string& dir, const std::string& name) {
  const std::string cmd =
      "openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj /CN=localhost "
      "-addext subjectAltName=DNS:localhost,IP:127.0.0.1 -keyout " +
      dir + "/" + name + ".key -out " + dir + "/" + name + ".crt 2>/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST_F(ServiceTest, TlsServesTrustedClientsOnly) {
  MakeCertificate(dir_.path(), "server");
  MakeCertificate(dir_.path(), "impostor");
  StopServer();
  tls_cert_ = dir_.Path("server.crt");
  tls_key_ = dir_.Path("server.key");
  StartServer();
  const std::string addr = "localhost:" + std::to_string(server_->port());
  auto call = [&](std::shared_ptr<grpc::ChannelCredentials> creds) {
    auto stub = v1::TileService::NewStub(grpc::CreateChannel(addr, creds));
    auto ctx = Ctx(kAircraft);
    ctx->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
    v1::GetTileResponse resp;
    return stub->GetTile(ctx.get(), TileRequest(10), &resp);
  };
  grpc::SslCredentialsOptions trusted, other;
  trusted.pem_root_certs = Slurp(dir_.Path("server.crt"));
  other.pem_root_certs = Slurp(dir_.Path("impostor.crt"));
  EXPECT_TRUE(call(grpc::SslCredentials(trusted)).ok());
  EXPECT_EQ(call(grpc::InsecureChannelCredentials()).error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(call(grpc::SslCredentials(other)).error_code(), grpc::StatusCode::UNAVAILABLE);
}

std::string Call(grpc::GenericStub& stub, const std::string& method, const std::string& request) {
  grpc::ClientContext ctx;
  grpc::Slice slice(request);
  grpc::ByteBuffer req(&slice, 1), resp;
  std::promise<grpc::Status> done;
  stub.UnaryCall(&ctx, method, grpc::StubOptions(), &req, &resp,
                 [&](grpc::Status s) { done.set_value(std::move(s)); });
  const grpc::Status s = done.get_future().get();
  if (!s.ok()) return "error: " + s.error_message();
  std::vector<grpc::Slice> slices;
  (void)resp.Dump(&slices);
  std::string out;
  for (const auto& sl : slices) out.append(reinterpret_cast<const char*>(sl.begin()), sl.size());
  return out;
}

TEST_F(ServiceTest, StandardHealthServiceAndReflectionAnswer) {
  grpc::GenericStub stub(channel_);
  // grpc.health.v1.HealthCheckResponse{status: SERVING} is the two bytes 08 01.
  EXPECT_EQ(Call(stub, "/grpc.health.v1.Health/Check", ""), std::string("\x08\x01", 2));
  // Reflection: ServerReflectionRequest{list_services: ""} over the bidirectional stream.
  grpc::ClientContext ctx;
  grpc::CompletionQueue cq;
  auto call =
      stub.PrepareCall(&ctx, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq);
  void* tag;
  bool ok;
  call->StartCall(reinterpret_cast<void*>(1));
  ASSERT_TRUE(cq.Next(&tag, &ok) && ok);
  grpc::Slice slice(std::string("\x3a\x00", 2));
  grpc::ByteBuffer req(&slice, 1), resp;
  call->Write(req, reinterpret_cast<void*>(2));
  ASSERT_TRUE(cq.Next(&tag, &ok) && ok);
  call->Read(&resp, reinterpret_cast<void*>(3));
  ASSERT_TRUE(cq.Next(&tag, &ok) && ok);
  std::vector<grpc::Slice> slices;
  (void)resp.Dump(&slices);
  std::string names;
  for (const auto& sl : slices) names.append(reinterpret_cast<const char*>(sl.begin()), sl.size());
  for (const char* svc : {"navmark.v1.TileService", "navmark.v1.ObservationService",
                          "navmark.v1.MaintenanceService", "grpc.health.v1.Health"}) {
    EXPECT_NE(names.find(svc), std::string::npos) << svc;
  }
  call->WritesDone(reinterpret_cast<void*>(4));
  ASSERT_TRUE(cq.Next(&tag, &ok));
  grpc::Status st;
  call->Finish(&st, reinterpret_cast<void*>(5));
  ASSERT_TRUE(cq.Next(&tag, &ok));
  cq.Shutdown();
  while (cq.Next(&tag, &ok)) {
  }
}

}  // namespace
}  // namespace navmark::server::service
