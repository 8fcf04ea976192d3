// The service under a fleet at once and under hostile input: concurrent uploads of any overlap,
// malformed regions and counts, forged resume tokens, replies within the message limit. A real
// server on loopback over a real PostGIS, called through real gRPC stubs.
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <future>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "common/log.h"
#include "common/navrank.h"
#include "navmark/v1/maintenance.grpc.pb.h"
#include "navmark/v1/observations.grpc.pb.h"
#include "navmark/v1/tiles.grpc.pb.h"
#include "server/store/connection.h"
#include "support/service_fixture.h"

namespace navmark::server::service {
namespace {
using testing::kAircraftToken;
using testing::kOperatorToken;
using testing::kPlannerToken;

class HostileInputTest : public testing::ServiceFixture {
 protected:
  void SetUp() override {
    ServiceFixture::SetUp();
    // As many connections as senders, so the store sees them all at once.
    StopServer();
    pool_size_ = 8;
    StartServer();
    tiles_ = v1::TileService::NewStub(channel_);
    obs_ = v1::ObservationService::NewStub(channel_);
    maint_ = v1::MaintenanceService::NewStub(channel_);
  }

  // A corner of the source's footprint, a hundredth of its width and height: the paging tests
  // apply dozens of corrections, and one over the whole source moves all its landmarks (0.5 s).
  v1::BoundingBox CornerOfFootprint() {
    const auto fp = Footprint();
    v1::BoundingBox b;
    b.set_west(fp.min_lon), b.set_south(fp.min_lat);
    b.set_east(fp.min_lon + (fp.max_lon - fp.min_lon) / 100);
    b.set_north(fp.min_lat + (fp.max_lat - fp.min_lat) / 100);
    return b;
  }

  std::vector<int64_t> LandmarkIds(int n) {
    std::vector<int64_t> ids;
    auto r = db_.conn().Query("SELECT id FROM landmarks ORDER BY id LIMIT " + std::to_string(n));
    EXPECT_TRUE(r.ok());
    for (int i = 0; i < r->rows(); ++i) ids.push_back(r->Int(i, 0));
    return ids;
  }

  grpc::Status Stream(const v1::StreamRegionRequest& req, std::vector<v1::RegionTile>* out,
                      size_t stop_after = SIZE_MAX) {
    auto ctx = Ctx(kPlannerToken);
    auto reader = tiles_->StreamRegion(ctx.get(), req);
    v1::RegionTile t;
    while (out->size() < stop_after && reader->Read(&t)) out->push_back(t);
    if (out->size() >= stop_after) ctx->TryCancel();
    return reader->Finish();
  }

  v1::StreamRegionRequest Corridor(std::vector<std::pair<double, double>> lonlat) {
    v1::StreamRegionRequest r;
    r.set_zoom(15);
    *r.mutable_query() = Query(10);
    r.mutable_corridor()->set_width_m(500);
    for (auto [lon, lat] : lonlat) {
      auto* p = r.mutable_corridor()->add_line();
      p->set_lon(lon), p->set_lat(lat);
    }
    return r;
  }

  // Every landmark's counts are `want` (q, i, o) exactly, none awaits a recompute, and every
  // NavRank is eq. 80 of its final counts.
  void ExpectCountsAndNavRank(const std::map<int64_t, std::array<int64_t, 3>>& want) {
    EXPECT_EQ(db_.Scalar("SELECT count(*) FROM landmark_stats WHERE dirty"), "0");
    auto rows = db_.conn().Query(
        "SELECT s.landmark_id, s.queried, s.inliers, s.outliers, l.response, l.navrank, "
        "k.max_response FROM landmark_stats s JOIN landmarks l ON l.id = s.landmark_id "
        "JOIN descriptor_kinds k ON k.id = l.descriptor_kind");
    ASSERT_TRUE(rows.ok());
    ASSERT_EQ(size_t(rows->rows()), want.size());
    int wrong_counts = 0, wrong_ranks = 0;
    for (int i = 0; i < rows->rows(); ++i) {
      const auto& w = want.at(rows->Int(i, 0));
      if (rows->Int(i, 1) != w[0] || rows->Int(i, 2) != w[1] || rows->Int(i, 3) != w[2])
        ++wrong_counts;
      const int rank =
          common::NavRank(static_cast<float>(rows->Double(i, 4)),
                          static_cast<float>(rows->Double(i, 6)), w[0], w[1], w[2], {});
      if (rows->Int(i, 5) != rank) ++wrong_ranks;
    }
    EXPECT_EQ(wrong_counts, 0);
    EXPECT_EQ(wrong_ranks, 0);
  }

  std::unique_ptr<v1::TileService::Stub> tiles_;
  std::unique_ptr<v1::ObservationService::Stub> obs_;
  std::unique_ptr<v1::MaintenanceService::Stub> maint_;
};

// Eight aircraft at once, overlapping landmark sets in opposite orders: every batch is
// acknowledged, each exactly once, and every NavRank is eq. 80 of the final counts.
TEST_F(HostileInputTest, ConcurrentUploadsOfAnyOverlapAllSucceedAndNavRankFollowsEq80) {
  const auto ids = LandmarkIds(300);
  ASSERT_EQ(ids.size(), 300u);
  constexpr int kSenders = 8, kBatches = 12, kPerBatch = 120;
  std::map<int64_t, std::array<int64_t, 3>> want;  // q, i, o
  std::vector<std::vector<v1::UploadBatchRequest>> plan(kSenders);
  for (int s = 0; s < kSenders; ++s) {
    for (int b = 0; b < kBatches; ++b) {
      v1::UploadBatchRequest req;
      req.set_flight_id("fleet-" + std::to_string(s));
      req.set_seq(static_cast<uint32_t>(b));
      for (int k = 0; k < kPerBatch; ++k) {
        // Even senders walk up, odd ones down: the orders that deadlocked.
        const int j = (s % 2 == 0 ? k : kPerBatch - 1 - k);
        const int64_t id = ids[size_t((s * 23 + b * 17 + j) % 300)];
        const int q = 1 + (s + b + k) % 4, in = (s + k) % (q + 1), out = (q - in) / 2;
        req.mutable_counts()->add_landmark_id(id);
        req.mutable_counts()->add_queried(uint32_t(q));
        req.mutable_counts()->add_inliers(uint32_t(in));
        req.mutable_counts()->add_outliers(uint32_t(out));
        auto& w = want[id];
        w[0] += q, w[1] += in, w[2] += out;
      }
      plan[size_t(s)].push_back(req);
    }
  }
  std::vector<std::string> failures(kSenders);
  std::vector<std::thread> senders;
  for (int s = 0; s < kSenders; ++s) {
    senders.emplace_back([&, s] {
      auto stub = v1::ObservationService::NewStub(NewChannel());
      for (const auto& req : plan[size_t(s)]) {
        v1::UploadBatchResponse resp;
        const auto st = stub->UploadBatch(Ctx(kAircraftToken).get(), req, &resp);
        if (!st.ok()) failures[size_t(s)] += st.error_message() + "; ";
        if (resp.already_applied()) failures[size_t(s)] += "applied before?; ";
      }
    });
  }
  for (auto& t : senders) t.join();
  for (int s = 0; s < kSenders; ++s) EXPECT_EQ(failures[size_t(s)], "") << "sender " << s;
  EXPECT_EQ(db_.Scalar("SELECT count(*) FROM upload_batches"), std::to_string(kSenders * kBatches));
  ExpectCountsAndNavRank(want);
}

// The soak: 8 aircraft uploading while 16 clients fetch tiles (revalidating with the etags they
// hold half the time) and a planner streams a corridor over and over, for a bounded time
// (NAVMARK_SOAK_SECONDS, default 12). Nothing fails, every acknowledged batch is counted once,
// NavRank is eq. 80 of the final counts, every stream is whole and in order; GetTile's latency
// percentiles are printed.
TEST_F(HostileInputTest, SoakUploadsTilesAndAStreamAtOnce) {
  const char* env = std::getenv("NAVMARK_SOAK_SECONDS");
  const auto soak = std::chrono::seconds(env ? std::atoi(env) : 12);
  const auto ids = LandmarkIds(400);
  ASSERT_EQ(ids.size(), 400u);
  std::vector<common::TileId> tiles;
  auto rows = db_.conn().Query("SELECT DISTINCT base_tile FROM landmarks ORDER BY 1");
  ASSERT_TRUE(rows.ok());
  for (int i = 0; i < rows->rows(); ++i)
    tiles.push_back(*common::UnpackTileId(static_cast<uint64_t>(rows->Int(i, 0))));
  ASSERT_GE(tiles.size(), 4u);
  const auto fp = Footprint();
  const auto corridor = Corridor({{fp.min_lon, fp.min_lat}, {fp.max_lon, fp.max_lat}});

  const auto end = std::chrono::steady_clock::now() + soak;
  std::mutex mu;  // guards what the threads report
  std::vector<std::string> failures;
  std::map<int64_t, std::array<int64_t, 3>> want;  // of acknowledged batches
  std::vector<double> get_ms;
  int64_t batches = 0, not_modified = 0, streams = 0;
  auto fail = [&](const std::string& what) {
    std::lock_guard lock(mu);
    if (failures.size() < 20) failures.push_back(what);
  };
  std::vector<std::thread> threads;
  for (int a = 0; a < 8; ++a) {
    threads.emplace_back([&, a] {
      auto stub = v1::ObservationService::NewStub(NewChannel());
      for (uint32_t seq = 0; std::chrono::steady_clock::now() < end; ++seq) {
        v1::UploadBatchRequest req;
        req.set_flight_id("soak-" + std::to_string(a));
        req.set_seq(seq);
        std::map<int64_t, std::array<int64_t, 3>> mine;
        for (int k = 0; k < 40; ++k) {
          const int64_t id = ids[size_t((a * 37 + int(seq) * 11 + k * (a % 2 ? 3 : 7)) % 400)];
          if (mine.count(id)) continue;  // one entry per landmark per batch
          const int q = 1 + (a + int(seq) + k) % 5, in = (a + k) % (q + 1), out = (q - in) / 2;
          req.mutable_counts()->add_landmark_id(id);
          req.mutable_counts()->add_queried(uint32_t(q));
          req.mutable_counts()->add_inliers(uint32_t(in));
          req.mutable_counts()->add_outliers(uint32_t(out));
          mine[id] = {q, in, out};
        }
        v1::UploadBatchResponse resp;
        const auto st = stub->UploadBatch(Ctx(kAircraftToken).get(), req, &resp);
        if (!st.ok()) {
          fail("upload " + req.flight_id() + "/" + std::to_string(seq) + ": " + st.error_message());
          continue;
        }
        std::lock_guard lock(mu);
        ++batches;
        for (const auto& [id, c] : mine)
          for (int j = 0; j < 3; ++j) want[id][size_t(j)] += c[size_t(j)];
      }
    });
  }
  for (int c = 0; c < 16; ++c) {
    threads.emplace_back([&, c] {
      auto stub = v1::TileService::NewStub(NewChannel());
      std::map<size_t, std::string> etags;  // what this client holds
      std::vector<double> ms;
      int64_t nm = 0;
      for (size_t i = size_t(c); std::chrono::steady_clock::now() < end; ++i) {
        const size_t t = i % tiles.size();
        v1::GetTileRequest req;
        req.mutable_tile()->set_z(uint32_t(tiles[t].z));
        req.mutable_tile()->set_x(tiles[t].x), req.mutable_tile()->set_y(tiles[t].y);
        *req.mutable_query() = Query(1000);
        if (i % 2 && etags.count(t)) req.set_if_none_match(etags[t]);
        v1::GetTileResponse resp;
        const auto t0 = std::chrono::steady_clock::now();
        const auto st = stub->GetTile(Ctx(kPlannerToken).get(), req, &resp);
        ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count());
        if (!st.ok()) {
          fail("GetTile " + common::ToString(tiles[t]) + ": " + st.error_message());
          continue;
        }
        if (resp.etag().empty()) fail("GetTile without an etag");
        if (resp.not_modified()) {
          ++nm;
          if (resp.etag() != req.if_none_match()) fail("not modified under another etag");
        } else if (resp.landmarks().id_size() == 0) {
          fail("GetTile " + common::ToString(tiles[t]) + " came back empty");
        }
        etags[t] = resp.etag();
      }
      std::lock_guard lock(mu);
      get_ms.insert(get_ms.end(), ms.begin(), ms.end());
      not_modified += nm;
    });
  }
  threads.emplace_back([&] {
    while (std::chrono::steady_clock::now() < end) {
      std::vector<v1::RegionTile> got;
      const auto st = Stream(corridor, &got);
      if (!st.ok()) {
        fail("StreamRegion: " + st.error_message());
        continue;
      }
      for (size_t i = 0; i < got.size(); ++i)
        if (got[i].index() != i || got[i].total() != got.size())
          fail("StreamRegion: tile " + std::to_string(i) + " came as " +
               std::to_string(got[i].index()) + " of " + std::to_string(got[i].total()));
      std::lock_guard lock(mu);
      ++streams;
    }
  });
  for (auto& t : threads) t.join();
  for (const auto& f : failures) ADD_FAILURE() << f;
  EXPECT_GE(batches, 8) << "every aircraft should get batches through";
  EXPECT_GE(streams, 1);
  ASSERT_GE(get_ms.size(), 16u);
  EXPECT_EQ(db_.Scalar("SELECT count(*) FROM upload_batches"), std::to_string(batches));
  ExpectCountsAndNavRank(want);
  std::sort(get_ms.begin(), get_ms.end());
  auto pct = [&](double p) { return get_ms[size_t(p * double(get_ms.size() - 1))]; };
  std::printf(
      "soak %lld s: %lld batches, %zu GetTile (%lld not modified), %lld corridor streams; "
      "GetTile p50 %.1f ms, p99 %.1f ms, max %.1f ms\n",
      static_cast<long long>(soak.count()), static_cast<long long>(batches), get_ms.size(),
      static_cast<long long>(not_modified), static_cast<long long>(streams), pct(0.5), pct(0.99),
      get_ms.back());
}

TEST_F(HostileInputTest, ImplausibleCountsAndEveryUint32SeqAreHandled) {
  const auto ids = LandmarkIds(2);
  v1::UploadBatchRequest req;
  req.set_flight_id("big-seq");
  req.set_seq(std::numeric_limits<uint32_t>::max());  // valid on the wire, beyond int4
  req.mutable_counts()->add_landmark_id(ids[0]);
  req.mutable_counts()->add_queried(2);
  req.mutable_counts()->add_inliers(1);
  req.mutable_counts()->add_outliers(0);
  v1::UploadBatchResponse resp;
  auto st = obs_->UploadBatch(Ctx(kAircraftToken).get(), req, &resp);
  EXPECT_TRUE(st.ok()) << st.error_message();
  // queried = -1 as a varint reads as 4294967295: no landmark is queried that often.
  req.set_seq(0);
  req.mutable_counts()->set_queried(0, std::numeric_limits<uint32_t>::max());
  st = obs_->UploadBatch(Ctx(kAircraftToken).get(), req, &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("plausible"), std::string::npos) << st.error_message();
  EXPECT_EQ(db_.Scalar("SELECT sum(queried) FROM landmark_stats"), "2");
}

TEST_F(HostileInputTest, RegionsOffTheGlobeOrWithoutAreaAreInvalidArguments) {
  struct Case {
    const char* name;
    v1::StreamRegionRequest req;
  };
  std::vector<Case> cases = {
      {"latitude 1e10", Corridor({{-99, 47}, {-99, 1e10}})},
      {"longitude 540", Corridor({{540, 47}, {-99, 47}})},
      {"latitude -1e300", Corridor({{-99, -1e300}, {-99, 47}})},
      {"latitude 91", Corridor({{-99, 47}, {-99, 91}})},
  };
  v1::StreamRegionRequest box;
  box.set_zoom(15);
  *box.mutable_query() = Query(10);
  box.mutable_bbox()->set_west(-99), box.mutable_bbox()->set_east(-98.9);
  box.mutable_bbox()->set_south(47), box.mutable_bbox()->set_north(91);
  cases.push_back({"bbox north 91", box});
  auto polygon = [&](std::vector<std::pair<double, double>> pts) {
    v1::StreamRegionRequest r;
    r.set_zoom(15);
    *r.mutable_query() = Query(10);
    for (auto [lon, lat] : pts) {
      auto* p = r.mutable_polygon()->add_ring();
      p->set_lon(lon), p->set_lat(lat);
    }
    return r;
  };
  cases.push_back({"polygon of 2 distinct points", polygon({{-99, 47}, {-99, 47}, {-98.9, 47}})});
  cases.push_back({"polygon on a line", polygon({{-99, 47}, {-98.95, 47}, {-98.9, 47}})});
  cases.push_back({"polygon point at 200", polygon({{-99, 47}, {200, 47}, {-98.9, 47.1}})});
  for (const auto& c : cases) {
    std::vector<v1::RegionTile> got;
    const auto st = Stream(c.req, &got);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << c.name << ": " << st.error_message();
    EXPECT_TRUE(got.empty()) << c.name;
    // The client reads our words, never PostGIS's or SQL.
    for (const char* internal : {"SQL", "ST_", "parse error", "geometry"}) {
      EXPECT_EQ(st.error_message().find(internal), std::string::npos)
          << c.name << ": " << st.error_message();
    }
  }
}

// A corridor of 20,000 points at zoom 20 is refused, or planned, at once: no core stays busy.
TEST_F(HostileInputTest, AHugeCorridorIsBoundedBeforeAnyTileIsListed) {
  std::vector<std::pair<double, double>> line;
  for (int i = 0; i < 20000; ++i) line.emplace_back(-100 + i * 1e-3, 40 + (i % 2) * 0.5);
  auto req = Corridor(line);
  req.set_zoom(20);
  std::vector<v1::RegionTile> got;
  const auto start = std::chrono::steady_clock::now();
  const auto st = Stream(req, &got);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(st.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << st.error_message();
  EXPECT_LT(s, 5.0);
}

TEST_F(HostileInputTest, ResumeTokensAreCheckedNotParsedLoosely) {
  const auto fp = Footprint();
  v1::StreamRegionRequest req;
  req.set_zoom(15);
  *req.mutable_query() = Query(10);
  req.mutable_bbox()->set_west(fp.min_lon), req.mutable_bbox()->set_east(fp.max_lon);
  req.mutable_bbox()->set_south(fp.min_lat), req.mutable_bbox()->set_north(fp.max_lat);
  std::vector<v1::RegionTile> first;
  Stream(req, &first, 2);
  ASSERT_EQ(first.size(), 2u);
  const std::string token = first[1].resume_token();
  // The genuine token resumes at tile 2.
  {
    auto again = req;
    again.set_resume_token(token);
    std::vector<v1::RegionTile> rest;
    ASSERT_TRUE(Stream(again, &rest).ok());
    ASSERT_FALSE(rest.empty());
    EXPECT_EQ(rest.front().index(), 2u);
  }
  // Those that resumed before: a suffix, a space, a short one, the old format's loose numbers.
  std::vector<std::string> forged = {
      token + "garbage",   token + " ",        token.substr(0, token.size() - 1),
      "r1.e6b3dae884.1e3", "r1.e6b3dae884. 2", "r1.e6b3dae884.+2"};
  std::string flipped = token;
  flipped[4] = flipped[4] == '0' ? '1' : '0';  // another index, same MAC
  forged.push_back(flipped);
  std::string upper = token;
  for (auto& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  forged.push_back(upper);
  for (const auto& t : forged) {
    auto bad = req;
    bad.set_resume_token(t);
    std::vector<v1::RegionTile> got;
    const auto st = Stream(bad, &got);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << "'" << t << "'";
    EXPECT_TRUE(got.empty()) << "'" << t << "'";
  }
  // A token of this region does not resume another.
  auto other = req;
  other.mutable_query()->set_k(11);
  other.set_resume_token(token);
  std::vector<v1::RegionTile> got;
  EXPECT_EQ(Stream(other, &got).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  // Tokens outlive the server: a restarted one over the same store takes them.
  StopServer();
  StartServer();
  tiles_ = v1::TileService::NewStub(channel_);
  auto again = req;
  again.set_resume_token(token);
  std::vector<v1::RegionTile> rest;
  ASSERT_TRUE(Stream(again, &rest).ok());
  EXPECT_EQ(rest.front().index(), 2u);
}

TEST_F(HostileInputTest, CorrectionsRefuseSubnormalOrHugeInputAndListInPages) {
  auto apply = [&](double n, double e, double d, const std::string& origin, v1::Correction* c) {
    v1::ApplyCorrectionRequest req;
    req.set_source_id(1);
    req.set_bias_north_m(n), req.set_bias_east_m(e), req.set_bias_down_m(d);
    req.set_origin(origin);
    return maint_->ApplyCorrection(Ctx(kOperatorToken).get(), req, c);
  };
  v1::Correction c;
  const double sub = std::numeric_limits<double>::denorm_min();
  auto st = apply(sub, sub, sub, "subnormal", &c);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << st.error_message();
  EXPECT_EQ(db_.Scalar("SELECT count(*) FROM position_corrections"), "0");
  // A subnormal beside a real component is zero, and the call succeeds.
  st = apply(sub, 0.5, 0, "test", &c);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(c.bias_north_m(), 0.0);
  st = apply(0.5, 0, 0, std::string(5000, 'x'), &c);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  // 45 corrections list in pages of 20, each its own call, all of them once. The 44 more are of
  // a corner of the source (what they move does not matter to the listing).
  const v1::BoundingBox corner = CornerOfFootprint();
  for (int i = 0; i < 44; ++i) {
    v1::ApplyCorrectionRequest req;
    req.set_source_id(1);
    *req.mutable_region() = corner;
    req.set_bias_north_m(0.01 * (i % 2 ? 1 : -1));
    req.set_origin("page test " + std::to_string(i));
    ASSERT_TRUE(maint_->ApplyCorrection(Ctx(kOperatorToken).get(), req, &c).ok());
  }
  v1::ListCorrectionsRequest lr;
  lr.set_page_size(20);
  std::set<uint32_t> seen;
  int pages = 0;
  do {
    v1::ListCorrectionsResponse page;
    ASSERT_TRUE(maint_->ListCorrections(Ctx(kOperatorToken).get(), lr, &page).ok());
    EXPECT_LE(page.corrections_size(), 20);
    for (const auto& x : page.corrections()) EXPECT_TRUE(seen.insert(x.id()).second);
    lr.set_page_token(page.next_page_token());
    ++pages;
  } while (!lr.page_token().empty() && pages < 10);
  EXPECT_EQ(seen.size(), 45u);
  EXPECT_EQ(pages, 3);
  lr.set_page_token("1e3");
  v1::ListCorrectionsResponse page;
  EXPECT_EQ(maint_->ListCorrections(Ctx(kOperatorToken).get(), lr, &page).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
}

// Under the smallest message limit a server takes, a page of corrections still fits: the page is
// cut by size, and nothing committed is reported as failed.
TEST_F(HostileInputTest, RepliesFitTheMessageLimit) {
  StopServer();
  max_message_bytes_ = 64 << 10;
  StartServer();
  maint_ = v1::MaintenanceService::NewStub(channel_);
  // 45 of 900 bytes each: more than half the limit, so at least two pages (each of a corner of
  // the source, as above).
  const v1::BoundingBox corner = CornerOfFootprint();
  for (int i = 0; i < 45; ++i) {
    v1::ApplyCorrectionRequest req;
    req.set_source_id(1);
    *req.mutable_region() = corner;
    req.set_bias_east_m(i % 2 ? 0.01 : -0.01);
    req.set_origin(std::string(900, 'a' + i % 26));
    v1::Correction c;
    const auto st = maint_->ApplyCorrection(Ctx(kOperatorToken).get(), req, &c);
    ASSERT_TRUE(st.ok()) << i << ": " << st.error_message();
  }
  v1::ListCorrectionsRequest lr;
  size_t listed = 0;
  int pages = 0;
  do {
    v1::ListCorrectionsResponse page;
    const auto st = maint_->ListCorrections(Ctx(kOperatorToken).get(), lr, &page);
    ASSERT_TRUE(st.ok()) << st.error_message();
    EXPECT_LE(page.ByteSizeLong(), size_t(64 << 10));
    listed += size_t(page.corrections_size());
    lr.set_page_token(page.next_page_token());
    ++pages;
  } while (!lr.page_token().empty() && pages < 20);
  EXPECT_EQ(listed, 45u);
  EXPECT_GE(pages, 2);
  // A tile's reply over the limit is refused with what to ask instead, before anything is sent;
  // a smaller k of the same tile fits.
  auto tiles = v1::TileService::NewStub(channel_);
  v1::GetTileRequest get;
  get.mutable_tile()->set_z(static_cast<uint32_t>(tile_.z));
  get.mutable_tile()->set_x(tile_.x), get.mutable_tile()->set_y(tile_.y);
  *get.mutable_query() = Query(50000);
  v1::GetTileResponse whole;
  const auto too_big = tiles->GetTile(Ctx(kAircraftToken).get(), get, &whole);
  EXPECT_EQ(too_big.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(too_big.error_message().find("message limit; ask for fewer landmarks"),
            std::string::npos)
      << too_big.error_message();
  *get.mutable_query() = Query(100);
  v1::GetTileResponse some;
  const auto fits = tiles->GetTile(Ctx(kAircraftToken).get(), get, &some);
  ASSERT_TRUE(fits.ok()) << fits.error_message();
  EXPECT_EQ(some.landmarks().id_size(), 100);
  // Too small a limit is refused at start, with the reason.
  StopServer();
  max_message_bytes_ = 1000;
  server::service::ServerOptions so;
  so.listen = "127.0.0.1:0";
  so.db = db_.conninfo();
  so.max_message_bytes = 1000;
  so.tokens.Add(kOperatorToken, Role::kOperator, "operator");
  auto srv = server::service::NavmarkServer::Start(std::move(so));
  ASSERT_FALSE(srv.ok());
  EXPECT_NE(srv.status().message().find("max-message-bytes"), std::string::npos);
}

// Each RPC x {no token, an unknown token, a malformed header, each role}: the right status, the
// token never echoed, and nothing written by a refused call.
TEST_F(HostileInputTest, EveryRpcUnderEveryCredentialGetsTheRightStatusAndWritesNothing) {
  const auto ids = LandmarkIds(1);
  const auto fp = Footprint();
  v1::GetTileRequest get;
  get.mutable_tile()->set_z(tile_.z), get.mutable_tile()->set_x(tile_.x);
  get.mutable_tile()->set_y(tile_.y);
  *get.mutable_query() = Query(10);
  v1::StreamRegionRequest region;
  region.set_zoom(15);
  *region.mutable_query() = Query(10);
  region.mutable_bbox()->set_west(fp.min_lon), region.mutable_bbox()->set_east(fp.max_lon);
  region.mutable_bbox()->set_south(fp.min_lat), region.mutable_bbox()->set_north(fp.max_lat);
  int upload_seq = 0;
  auto upload = [&] {
    v1::UploadBatchRequest b;
    b.set_flight_id("auth-matrix");
    b.set_seq(uint32_t(upload_seq++));
    b.mutable_counts()->add_landmark_id(ids[0]);
    b.mutable_counts()->add_queried(1);
    b.mutable_counts()->add_inliers(1);
    b.mutable_counts()->add_outliers(0);
    return b;
  };
  v1::ApplyCorrectionRequest correct;
  correct.set_source_id(1);
  correct.set_bias_east_m(0.1);
  correct.set_origin("auth matrix");
  enum Rpc { kGet, kStream, kUpload, kApply, kList, kUndo, kRecompute, kSurvey };  // kSurvey last
  const char* names[] = {"GetTile",         "StreamRegion",   "UploadBatch",      "ApplyCorrection",
                         "ListCorrections", "UndoCorrection", "RecomputeNavRank", "SurveyRegion"};
  // Who may call what (the operator may call everything).
  const std::map<Rpc, std::set<std::string>> allowed = {{kGet, {"planner", "aircraft"}},
                                                        {kStream, {"planner", "aircraft"}},
                                                        {kUpload, {"aircraft"}},
                                                        {kApply, {}},
                                                        {kList, {}},
                                                        {kUndo, {}},
                                                        {kRecompute, {}},
                                                        {kSurvey, {"planner", "aircraft"}}};
  auto call = [&](Rpc rpc, const std::string& header) -> grpc::Status {
    grpc::ClientContext ctx;
    if (!header.empty()) ctx.AddMetadata("authorization", header);
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
    switch (rpc) {
      case kGet: {
        v1::GetTileResponse r;
        return tiles_->GetTile(&ctx, get, &r);
      }
      case kStream: {
        auto reader = tiles_->StreamRegion(&ctx, region);
        v1::RegionTile t;
        while (reader->Read(&t)) {
        }
        return reader->Finish();
      }
      case kUpload: {
        v1::UploadBatchResponse r;
        return obs_->UploadBatch(&ctx, upload(), &r);
      }
      case kApply: {
        v1::Correction r;
        return maint_->ApplyCorrection(&ctx, correct, &r);
      }
      case kList: {
        v1::ListCorrectionsResponse r;
        return maint_->ListCorrections(&ctx, {}, &r);
      }
      case kUndo: {
        v1::UndoCorrectionRequest q;
        q.set_id(1);
        v1::Correction r;
        return maint_->UndoCorrection(&ctx, q, &r);
      }
      case kRecompute: {
        v1::RecomputeNavRankResponse r;
        return maint_->RecomputeNavRank(&ctx, {}, &r);
      }
      case kSurvey: {
        auto reader = tiles_->SurveyRegion(&ctx, region);
        v1::TileSurvey t;
        while (reader->Read(&t)) {
        }
        return reader->Finish();
      }
    }
    return grpc::Status(grpc::StatusCode::INTERNAL, "no such rpc");
  };
  auto written = [&] {
    return db_.Scalar(
        "SELECT (SELECT count(*) FROM upload_batches) || '/' || (SELECT count(*) FROM "
        "position_corrections) || '/' || (SELECT coalesce(sum(version), 0) FROM tile_versions) "
        "|| '/' || (SELECT coalesce(sum(queried), 0) FROM landmark_stats)");
  };
  const std::string before = written();
  const std::string wrong = "wrong-token-0123456789";
  std::string near = kOperatorToken;  // the operator's token with its last character changed
  near.back() = near.back() == '1' ? '2' : '1';
  const std::map<std::string, std::string> roles = {{"planner", kPlannerToken},
                                                    {"aircraft", kAircraftToken}};
  // Tokens never reach the server's log, even at its most verbose.
  const auto level = common::log::GetLevel();
  common::log::SetLevel(common::log::Level::kDebug);
  ::testing::internal::CaptureStderr();
  for (int i = 0; i <= kSurvey; ++i) {
    const Rpc rpc = static_cast<Rpc>(i);
    for (const std::string& header :
         {std::string(), "Bearer " + wrong, "Basic " + wrong, std::string("Bearer"),
          "Bearer " + near, std::string(kOperatorToken), "bearer " + near}) {
      const auto st = call(rpc, header);
      EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAUTHENTICATED)
          << names[i] << " with '" << header << "': " << st.error_message();
      EXPECT_EQ(st.error_message().find(wrong), std::string::npos) << st.error_message();
    }
    for (const auto& [role, token] : roles) {
      if (allowed.at(rpc).count(role)) continue;
      const auto st = call(rpc, std::string("Bearer ") + token);
      EXPECT_EQ(st.error_code(), grpc::StatusCode::PERMISSION_DENIED)
          << names[i] << " as " << role << ": " << st.error_message();
      EXPECT_EQ(st.error_message().find(token), std::string::npos) << st.error_message();
      // It says what was refused and what it takes: "UploadBatch needs the role aircraft,
      // operator; 'planner' is planner".
      EXPECT_NE(st.error_message().find(std::string(names[i]) + " needs the role"),
                std::string::npos)
          << st.error_message();
      EXPECT_NE(st.error_message().find("is " + role), std::string::npos) << st.error_message();
    }
  }
  EXPECT_EQ(written(), before) << "a refused call wrote to the store";
  // Health answers anyone (a load balancer asks it without a token).
  grpc::GenericStub generic(channel_);
  for (const std::string& header : {std::string(), "Bearer " + wrong}) {
    grpc::ClientContext ctx;
    if (!header.empty()) ctx.AddMetadata("authorization", header);
    grpc::Slice empty(std::string(""));
    grpc::ByteBuffer req(&empty, 1), resp;
    std::promise<grpc::Status> done;
    generic.UnaryCall(&ctx, "/grpc.health.v1.Health/Check", grpc::StubOptions(), &req, &resp,
                      [&](grpc::Status st) { done.set_value(std::move(st)); });
    const grpc::Status st = done.get_future().get();
    EXPECT_TRUE(st.ok()) << "health with '" << header << "': " << st.error_message();
  }
  // And those allowed get past the door (the operator everywhere).
  for (int i = 0; i <= kSurvey; ++i) {
    const Rpc rpc = static_cast<Rpc>(i);
    std::vector<std::pair<std::string, std::string>> callers = {{"operator", kOperatorToken}};
    for (const auto& [role, token] : roles) {
      if (allowed.at(rpc).count(role)) callers.emplace_back(role, token);
    }
    for (const auto& [role, token] : callers) {
      const auto st = call(rpc, std::string("Bearer ") + token);
      EXPECT_NE(st.error_code(), grpc::StatusCode::UNAUTHENTICATED) << names[i] << " as " << role;
      EXPECT_NE(st.error_code(), grpc::StatusCode::PERMISSION_DENIED) << names[i] << " as " << role;
      if (rpc != kUndo) {
        EXPECT_TRUE(st.ok()) << names[i] << " as " << role << ": " << st.error_message();
      }
    }
  }
  // The scheme is case-insensitive (RFC 7235): "bearer" is "Bearer".
  for (const char* scheme : {"bearer ", "BEARER "}) {
    const auto st = call(kGet, scheme + std::string(kPlannerToken));
    EXPECT_TRUE(st.ok()) << scheme << ": " << st.error_message();
  }
  const std::string log = ::testing::internal::GetCapturedStderr();
  common::log::SetLevel(level);
  for (const std::string& token : {std::string(kPlannerToken), std::string(kAircraftToken),
                                   std::string(kOperatorToken), wrong, near})
    EXPECT_EQ(log.find(token), std::string::npos) << token << " in the server's log:\n" << log;
}

}  // namespace
}  // namespace navmark::server::service
