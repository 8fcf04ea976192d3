// The gRPC services end to end: a real server on loopback over a real PostGIS, called through
// real gRPC stubs.
#include <grpcpp/create_channel.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <cmath>
#include <future>
#include <set>

#include "common/navrank.h"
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

  v1::RecomputeNavRankRequest rq;
  v1::RecomputeNavRankResponse rr;
  ASSERT_TRUE(maint_->RecomputeNavRank(Ctx(kOperator).get(), rq, &rr).ok());
  EXPECT_EQ(rr.landmarks_updated(), 3u);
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
