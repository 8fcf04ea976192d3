// navmark-server as a real process: SIGKILLed in the middle of an upload, restarted, the
// upload retried in full: the store ends exactly as after one clean upload. Then SIGTERM
// stops it gracefully. Then 100 kills at random points of one upload stream: nothing lost,
// nothing doubled. Then two stateless servers over one store behind one round-robin channel,
// one SIGKILLed in the middle of a preload: the preload completes on the other, every tile once.
#include <grpcpp/create_channel.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <fstream>
#include <random>
#include <set>
#include <thread>

#include "client/cache/preload.h"
#include "client/cache/server_channel.h"
#include "client/cache/tile_cache.h"
#include "navmark/v1/observations.grpc.pb.h"
#include "navmark/v1/tiles.grpc.pb.h"
#include "server/ingest/ingest.h"
#include "support/postgis_env.h"
#include "support/raster_fixtures.h"

namespace navmark {
namespace {

using testing::FreePort;

// The same server, configured by a file instead of flags.
pid_t StartServerFromConfig(const std::string& config) {
  return testing::SpawnProcess({NAVMARK_SERVER_BINARY, "--config", config});
}

pid_t StartServer(const std::string& db, const std::string& tokens, int port) {
  return testing::SpawnProcess({NAVMARK_SERVER_BINARY, "--db", db, "--tokens", tokens, "--listen",
                                "127.0.0.1:" + std::to_string(port), "--pool", "2"});
}

bool WaitReady(const std::shared_ptr<grpc::Channel>& ch) {
  return ch->WaitForConnected(std::chrono::system_clock::now() + std::chrono::seconds(20));
}

// A store holding the landmarks of a synthetic orthoimage, and an aircraft's token.
class ServerProcess : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::GeoTiffSpec s;
    s.geotransform = {600000, 2, 0, 5250000, 0, -2};
    ASSERT_TRUE(testing::WriteGeoTiff(dir.Path("o.tif"), testing::MakeTexture(1200, 900, 9), s));
    server::ingest::IngestOptions o;
    o.raster = dir.Path("o.tif");
    ASSERT_TRUE(server::ingest::Ingest(db.conn(), o).ok());
    auto rows = db.conn().Query("SELECT id FROM landmarks ORDER BY id LIMIT 3000");
    ASSERT_TRUE(rows.ok());
    for (int r = 0; r < rows->rows(); ++r) ids.push_back(rows->Int(r, 0));
    ASSERT_GE(ids.size(), 1200u);
    tokens = dir.Path("tokens.txt");
    std::ofstream(tokens) << "aircraft-token-0042 aircraft test-aircraft\n";
  }
  testing::TempDir dir;
  testing::ScratchDatabase db;
  std::vector<int64_t> ids;  // the first landmarks by id
  std::string tokens;        // the token file
};

TEST_F(ServerProcess, KilledMidUploadThenRetriedCountsOnce) {
  // 120 batches of 10 landmarks; landmark j of batch b gets (q, i, o) = (3, 2, 1) + b % 3.
  constexpr int kBatches = 120, kPer = 10;
  auto batch = [&](int b) {
    v1::UploadBatchRequest r;
    r.set_flight_id("kill-test");
    r.set_seq(static_cast<uint32_t>(b));
    for (int j = 0; j < kPer; ++j) {
      r.mutable_counts()->add_landmark_id(ids[size_t(b * kPer + j)]);
      r.mutable_counts()->add_queried(3 + b % 3);
      r.mutable_counts()->add_inliers(2);
      r.mutable_counts()->add_outliers(1);
    }
    return r;
  };
  int64_t want_q = 0;
  for (int b = 0; b < kBatches; ++b) want_q += kPer * (3 + b % 3);

  const int port = FreePort();
  pid_t pid = StartServer(db.conninfo(), tokens, port);
  auto ch =
      grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials());
  ASSERT_TRUE(WaitReady(ch));
  auto stub = v1::ObservationService::NewStub(ch);
  std::atomic<int> acked{0};
  std::thread killer([&] {
    while (acked.load() < 40) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    kill(pid, SIGKILL);
  });
  for (int b = 0; b < kBatches; ++b) {
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", "Bearer aircraft-token-0042");
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
    v1::UploadBatchResponse resp;
    if (!stub->UploadBatch(&ctx, batch(b), &resp).ok()) break;  // the server died
    ++acked;
  }
  killer.join();
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the server was killed mid-upload";
  const int before = acked.load();
  EXPECT_GE(before, 40);
  EXPECT_LT(before, kBatches) << "the kill came before the upload finished";

  // Restart (from a configuration file this time); the aircraft retries the whole flight.
  const std::string config = dir.Path("server.ini");
  std::ofstream(config) << "db = \"" << db.conninfo() << "\"\ntokens = \"" << tokens
                        << "\"\nlisten = \"127.0.0.1:" << port << "\"\npool = 2\n";
  pid = StartServerFromConfig(config);
  ch = grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials());
  ASSERT_TRUE(WaitReady(ch));
  stub = v1::ObservationService::NewStub(ch);
  int already = 0;
  for (int b = 0; b < kBatches; ++b) {
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", "Bearer aircraft-token-0042");
    v1::UploadBatchResponse resp;
    const auto st = stub->UploadBatch(&ctx, batch(b), &resp);
    ASSERT_TRUE(st.ok()) << b << ": " << st.error_message();
    already += resp.already_applied();
  }
  EXPECT_GE(already, before);  // every acknowledged batch was durable
  EXPECT_EQ(db.Scalar("SELECT sum(queried) FROM landmark_stats"), std::to_string(want_q));
  EXPECT_EQ(db.Scalar("SELECT sum(inliers) FROM landmark_stats"),
            std::to_string(kBatches * kPer * 2));
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM upload_batches"), std::to_string(kBatches));

  // SIGTERM: graceful stop, exit status 0.
  kill(pid, SIGTERM);
  waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
}

// Issue (faults): SIGKILL at random points of an upload stream, not one fixed point. The
// aircraft sends its batches in order and, after each kill, resends from the first one not
// acknowledged (so a batch committed but not acknowledged comes again). The kill lands anywhere
// from the server's first second of life to the middle of a commit.
TEST_F(ServerProcess, AHundredKillsAtRandomPointsLoseNothingAndDoubleNothing) {
  // 600 batches of 5 landmarks (overlapping: batch b starts at landmark 5b mod 500), each with
  // counts that differ by batch, so a lost or doubled batch changes the sums.
  constexpr int kBatches = 600, kPer = 5, kKills = 100;
  auto batch = [&](int b) {
    v1::UploadBatchRequest r;
    r.set_flight_id("random-kills");
    r.set_seq(static_cast<uint32_t>(b));
    for (int j = 0; j < kPer; ++j) {
      r.mutable_counts()->add_landmark_id(ids[size_t((b * kPer + j) % 500)]);
      r.mutable_counts()->add_queried(4 + b % 7);
      r.mutable_counts()->add_inliers(1 + b % 2);
      r.mutable_counts()->add_outliers(b % 3);
    }
    return r;
  };
  int64_t want_q = 0, want_i = 0, want_o = 0;
  for (int b = 0; b < kBatches; ++b)
    want_q += kPer * (4 + b % 7), want_i += kPer * (1 + b % 2), want_o += kPer * (b % 3);

  std::mt19937 rng(20261216);
  // Reconnect within 50 ms of the restarted server listening, not after gRPC's default 1 s.
  grpc::ChannelArguments quick;
  quick.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 50);
  quick.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 50);
  quick.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 100);
  const int port = FreePort();
  const std::string addr = "127.0.0.1:" + std::to_string(port);
  std::atomic<int> next{0};  // the first batch not acknowledged
  int kills = 0, mid_stream = 0;
  int64_t already = 0;
  std::string last_error;
  auto send_from = [&](v1::ObservationService::Stub& stub, int deadline_s) {
    while (next < kBatches) {
      grpc::ClientContext ctx;
      ctx.AddMetadata("authorization", "Bearer aircraft-token-0042");
      ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(deadline_s));
      v1::UploadBatchResponse resp;
      const auto st = stub.UploadBatch(&ctx, batch(next), &resp);
      if (!st.ok()) {
        last_error = "batch " + std::to_string(next) + ": " + st.error_message();
        return false;
      }
      already += resp.already_applied();
      ++next;
    }
    return true;
  };
  for (; kills < kKills && next < kBatches; ++kills) {
    const pid_t pid = StartServer(db.conninfo(), tokens, port);
    auto ch = grpc::CreateCustomChannel(addr, grpc::InsecureChannelCredentials(), quick);
    ASSERT_TRUE(WaitReady(ch)) << "the server did not come back after kill " << kills;
    auto stub = v1::ObservationService::NewStub(ch);
    const int before = next;
    // One kill in five while the stream starts (connecting, the first call's database
    // connection); the others a random 0-40 ms into a flowing stream.
    const bool at_start = std::uniform_int_distribution<int>(0, 4)(rng) == 0;
    const int at_us = std::uniform_int_distribution<int>(0, at_start ? 20000 : 40000)(rng);
    std::thread killer([&, pid] {
      const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      while (!at_start && next == before && std::chrono::steady_clock::now() < give_up)
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      std::this_thread::sleep_for(std::chrono::microseconds(at_us));
      kill(pid, SIGKILL);
    });
    send_from(*stub, 5);
    killer.join();
    int status = 0;
    waitpid(pid, &status, 0);
    if (!WIFSIGNALED(status)) kill(pid, SIGKILL);
    ASSERT_TRUE(WIFSIGNALED(status)) << "kill " << kills << " found the server already gone";
    if (next > before) ++mid_stream;
  }
  EXPECT_EQ(kills, kKills) << "the upload finished before the kills did: lengthen it";
  EXPECT_GE(mid_stream, kKills / 2) << "most kills should land after some batches went through";
  EXPECT_LT(mid_stream, kKills) << "some kills should land before any batch went through";
  // The last server lives; the aircraft finishes the flight.
  const pid_t pid = StartServer(db.conninfo(), tokens, port);
  auto ch = grpc::CreateCustomChannel(addr, grpc::InsecureChannelCredentials(), quick);
  ASSERT_TRUE(WaitReady(ch));
  auto stub = v1::ObservationService::NewStub(ch);
  const bool finished = send_from(*stub, 30);
  if (!finished) kill(pid, SIGKILL), waitpid(pid, nullptr, 0);
  ASSERT_TRUE(finished) << last_error;
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM upload_batches WHERE flight_id = 'random-kills'"),
            std::to_string(kBatches));
  EXPECT_EQ(db.Scalar("SELECT sum(queried) FROM landmark_stats"), std::to_string(want_q));
  EXPECT_EQ(db.Scalar("SELECT sum(inliers) FROM landmark_stats"), std::to_string(want_i));
  EXPECT_EQ(db.Scalar("SELECT sum(outliers) FROM landmark_stats"), std::to_string(want_o));
  std::printf(
      "%d kills, %d after some batches of the stream; %lld batches came again after a "
      "kill between their commit and its acknowledgement\n",
      kills, mid_stream, static_cast<long long>(already));
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
}

// Issue (serve a fleet): stateless servers. Two navmark-server processes over the same store,
// one channel to both (client::cache::ServerChannel: round robin, retries). A preload's stream
// lands on one of them; when it is the one SIGKILLed after a third of the tiles, the stream
// resumes with its token on the other, and the preload ends with every tile fetched exactly
// once. Streams alternate between the servers, so a round whose stream was on the survivor
// restarts the victim and goes again (round robin makes that at most a round or two).
TEST_F(ServerProcess, TwoServersOneKilledMidPreloadEveryTileOnce) {
  auto ext = db.conn().Query(
      "SELECT ST_XMin(e), ST_YMin(e), ST_XMax(e), ST_YMax(e) FROM "
      "(SELECT ST_Extent(position)::geometry AS e FROM landmarks) s");
  ASSERT_TRUE(ext.ok()) << ext.status().ToString();
  v1::StreamRegionRequest req;
  req.mutable_bbox()->set_west(ext->Double(0, 0)), req.mutable_bbox()->set_south(ext->Double(0, 1));
  req.mutable_bbox()->set_east(ext->Double(0, 2)), req.mutable_bbox()->set_north(ext->Double(0, 3));
  req.set_zoom(17);
  req.mutable_query()->set_kind(v1::DESCRIPTOR_KIND_BRISK);
  req.mutable_query()->set_k(400);
  const auto want = client::cache::TilesInBox(
      {ext->Double(0, 0), ext->Double(0, 1), ext->Double(0, 2), ext->Double(0, 3)}, 17);
  ASSERT_TRUE(want.ok());
  const int64_t total = static_cast<int64_t>(want->size());
  ASSERT_GE(total, 30) << "the region should take a stream long enough to be cut";

  const int port_a = FreePort(), port_b = FreePort();
  ASSERT_NE(port_a, port_b);
  pid_t a = StartServer(db.conninfo(), tokens, port_a);
  pid_t b = StartServer(db.conninfo(), tokens, port_b);
  // A failed assertion leaves no server behind.
  struct Reap {
    pid_t *a, *b;
    ~Reap() {
      for (pid_t* p : {a, b})
        if (*p > 0 && kill(*p, SIGKILL) == 0) waitpid(*p, nullptr, 0);
    }
  } reap{&a, &b};
  for (int port : {port_a, port_b})
    ASSERT_TRUE(WaitReady(grpc::CreateChannel("127.0.0.1:" + std::to_string(port),
                                              grpc::InsecureChannelCredentials())));
  grpc::ChannelArguments quick;  // reconnect to a restarted server within 100 ms
  quick.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 50);
  quick.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 50);
  quick.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 100);
  quick.SetMaxReceiveMessageSize(64 << 20);
  auto ch = client::cache::ServerChannel(
      "127.0.0.1:" + std::to_string(port_a) + ",127.0.0.1:" + std::to_string(port_b),
      grpc::InsecureChannelCredentials(), quick);
  ASSERT_TRUE(ch.ok()) << ch.status().ToString();
  ASSERT_TRUE(WaitReady(*ch));
  // One GetTile through the shared channel; the port of the server that answered it.
  auto stub = v1::TileService::NewStub(*ch);
  auto get_peer_port = [&](int i, std::string* error) {
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", "Bearer aircraft-token-0042");
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
    v1::GetTileRequest g;
    const auto& t = (*want)[size_t(i) % want->size()];
    g.mutable_tile()->set_z(static_cast<uint32_t>(t.z));
    g.mutable_tile()->set_x(t.x), g.mutable_tile()->set_y(t.y);
    *g.mutable_query() = req.query();
    v1::GetTileResponse r;
    const auto st = stub->GetTile(&ctx, g, &r);
    if (!st.ok()) {
      if (error) *error = st.error_message();
      return -1;
    }
    const std::string peer = ctx.peer();  // ipv4:127.0.0.1:PORT
    return std::stoi(peer.substr(peer.rfind(':') + 1));
  };
  // Round robin: with both up, consecutive calls go to both servers.
  std::set<int> answered;
  for (int i = 0; i < 8; ++i) answered.insert(get_peer_port(i, nullptr));
  EXPECT_EQ(answered, (std::set<int>{port_a, port_b})) << "calls were not spread over both";

  bool failed_over = false;
  for (int round = 0; round < 6 && !failed_over; ++round) {
    testing::TempDir cache_dir;
    auto cache = client::cache::TileCache::Open(cache_dir.path(), 256 << 20);
    ASSERT_TRUE(cache.ok());
    std::vector<int64_t> seen;  // `done` after each tile: 1, 2, ..., total when each comes once
    bool killed = false;
    client::cache::StreamPreloadOptions opt;
    opt.progress = [&](int64_t done, int64_t) {
      seen.push_back(done);
      if (done == total / 3 && !killed) killed = kill(a, SIGKILL) == 0;
    };
    const auto rep = client::cache::PreloadRegion(*ch, "aircraft-token-0042", **cache, req, opt);
    ASSERT_TRUE(killed) << "round " << round << ": the preload never reached a third";
    waitpid(a, nullptr, 0);
    a = -1;
    ASSERT_EQ(rep.failed, 0) << (rep.errors.empty() ? "" : rep.errors[0]);
    EXPECT_EQ(rep.tiles, total);
    EXPECT_EQ(rep.fetched + rep.not_modified, total) << "round " << round;
    EXPECT_EQ(rep.fetched, total) << "a fresh cache holds nothing: every tile is fetched";
    ASSERT_EQ(static_cast<int64_t>(seen.size()), total) << "each tile reported once";
    for (int64_t i = 0; i < total; ++i) ASSERT_EQ(seen[size_t(i)], i + 1);
    for (const auto& t : *want)
      EXPECT_TRUE((*cache)->Get(t, req.query()).ok()) << common::ToString(t) << " not cached";
    failed_over = rep.resumes > 0;
    std::printf("round %d: %lld tiles, %lld resume(s): the stream was on the %s server\n", round,
                static_cast<long long>(total), static_cast<long long>(rep.resumes),
                failed_over ? "killed" : "surviving");
    if (!failed_over) {
      // With the victim down, calls keep working, all on the survivor.
      for (int i = 0; i < 10; ++i) {
        std::string error;
        EXPECT_EQ(get_peer_port(i, &error), port_b) << "call " << i << ": " << error;
      }
      a = StartServer(db.conninfo(), tokens, port_a);
      // The shared channel reconnects to it: calls reach it again, so the next stream may too.
      bool back = false;
      for (int i = 0; i < 200 && !back; ++i) {
        back = get_peer_port(i, nullptr) == port_a;
        if (!back) std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
      ASSERT_TRUE(back) << "the restarted server got no calls in 10 s";
      // Round robin alternates: after a call on the victim one on the survivor, so that the
      // next round's stream is put on the victim.
      EXPECT_EQ(get_peer_port(0, nullptr), port_b);
    }
  }
  EXPECT_TRUE(failed_over) << "no stream in six rounds was on the server killed";
  kill(b, SIGTERM);
  int status = 0;
  waitpid(b, &status, 0);
  b = -1;
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
}

}  // namespace
}  // namespace navmark
