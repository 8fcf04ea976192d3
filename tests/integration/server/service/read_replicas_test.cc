// navmark-server reading tiles from a hot standby (--db-replica): two real clusters, the test
// harness's as the primary and a streaming replica of it started here with the embedded
// tooling. Reads go to the replica; never to one older than a write the server made or the
// primary held a moment ago, nor older than the etag the client holds; a killed replica is
// survived on the primary and used again once it is back; a hung one holds no read for long.
#include <grpcpp/client_context.h>
#include <grpcpp/create_channel.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <optional>
#include <thread>

#include "navmark/v1/observations.grpc.pb.h"
#include "navmark/v1/tiles.grpc.pb.h"
#include "server/embedded/cluster.h"
#include "support/service_fixture.h"

namespace navmark::server::service {
namespace {
namespace fs = std::filesystem;
using testing::kAircraftToken;

class ReadReplicaTest : public testing::ServiceFixture {
 protected:
  void SetUp() override {
    ServiceFixture::SetUp();  // the primary's landmarks, a server without replicas
    testing::LetTheClusterAccountEnter(replica_dir_.path());
    embedded::ClusterOptions o;
    o.root = fs::path(replica_dir_.path()) / "replica";
    o.primary_conninfo = testing::AdminConnInfo();
    auto c = embedded::Cluster::Locate(o);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    replica_.emplace(std::move(*c));
    const auto st = replica_->Start();
    ASSERT_TRUE(st.ok()) << st.ToString();
    dbname_ = db_.Scalar("SELECT current_database()");
    StopServer();
    db_replicas_ = {replica_->ConnInfoFor(dbname_)};
    StartServer();
    tiles_ = v1::TileService::NewStub(channel_);
    obs_ = v1::ObservationService::NewStub(channel_);
  }
  void TearDown() override {
    ServiceFixture::TearDown();
    if (replica_) (void)replica_->Stop();
  }

  grpc::Status Get(const std::string& etag, v1::GetTileResponse* resp) {
    v1::GetTileRequest r;
    r.mutable_tile()->set_z(tile_.z), r.mutable_tile()->set_x(tile_.x);
    r.mutable_tile()->set_y(tile_.y);
    *r.mutable_query() = Query(200);
    r.set_if_none_match(etag);
    return tiles_->GetTile(Ctx(kAircraftToken).get(), r, resp);
  }
  // A statement on the replica (fails the test on error).
  std::string OnReplica(const std::string& sql) {
    auto conn = store::Connection::Open(replica_->ConnInfoFor(dbname_));
    EXPECT_TRUE(conn.ok()) << conn.status().ToString();
    if (!conn.ok()) return "";
    auto r = conn->Query(sql);
    EXPECT_TRUE(r.ok()) << sql << ": " << r.status().ToString();
    return r.ok() && r->rows() > 0 ? std::string(r->Text(0, 0)) : "";
  }
  // The server again, reading the primary's WAL position every `ms`.
  void RestartWithSamplePeriod(int ms) {
    StopServer();
    replica_sample_ms_ = ms;
    StartServer();
    tiles_ = v1::TileService::NewStub(channel_);
    obs_ = v1::ObservationService::NewStub(channel_);
  }
  uint64_t ReplicaReads() const { return server_->read_replica_stats().replica_reads; }
  // Reads until one is served by the replica (it catches up asynchronously); false after 10 s.
  bool EventuallyFromReplica(const std::string& etag, v1::GetTileResponse* resp) {
    for (int i = 0; i < 200; ++i) {
      const uint64_t before = ReplicaReads();
      *resp = {};
      if (Get(etag, resp).ok() && ReplicaReads() > before) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }
  static int NavRankOf(const v1::GetTileResponse& r, int64_t id) {
    for (int i = 0; i < r.landmarks().id_size(); ++i)
      if (r.landmarks().id(i) == id)
        return static_cast<uint8_t>(r.landmarks().navrank()[size_t(i)]);
    return -1;
  }

  // Pauses the replica's replay, then gives landmark `id` another NavRank straight in SQL on the
  // primary (a write this server does not make). Returns the new rank, or -1 if the write failed.
  int PauseReplicaAndRerankOnThePrimary(const v1::GetTileResponse& before, int64_t id) {
    OnReplica("SELECT pg_wal_replay_pause()");
    const int rank = NavRankOf(before, id) == 200 ? 201 : 200;
    const auto st = db_.conn().Execute("UPDATE landmarks SET navrank = " + std::to_string(rank) +
                                       " WHERE id = " + std::to_string(id));
    EXPECT_TRUE(st.ok()) << st.ToString();
    return st.ok() ? rank : -1;
  }

  testing::TempDir replica_dir_;
  std::optional<embedded::Cluster> replica_;
  std::string dbname_;
  std::unique_ptr<v1::TileService::Stub> tiles_;
  std::unique_ptr<v1::ObservationService::Stub> obs_;
};

TEST_F(ReadReplicaTest, ReadsAreServedByTheReplicaAndEqualThePrimarys) {
  v1::GetTileResponse from_replica;
  ASSERT_TRUE(EventuallyFromReplica("", &from_replica));
  ASSERT_GT(from_replica.landmarks().id_size(), 0);
  // The server's connections are on the replica (opened on first use).
  EXPECT_GE(std::stoi(OnReplica("SELECT count(*) FROM pg_stat_activity WHERE datname = "
                                "current_database() AND pid <> pg_backend_pid()")),
            1);
  // The same state is the same reply, wherever it is read: the primary's, with the replica down.
  ASSERT_TRUE(replica_->Stop().ok());
  v1::GetTileResponse from_primary;
  ASSERT_TRUE(Get("", &from_primary).ok());
  EXPECT_EQ(from_primary.etag(), from_replica.etag());
  EXPECT_EQ(from_primary.SerializeAsString(), from_replica.SerializeAsString());
}

TEST_F(ReadReplicaTest, AnUploadIsSeenByTheNextReadEvenWhileTheReplicaLags) {
  // Sampled once a minute, the primary's position cannot be what sends the read after the
  // upload to the primary: the server's note of its own write must.
  RestartWithSamplePeriod(60000);
  v1::GetTileResponse before;
  ASSERT_TRUE(EventuallyFromReplica("", &before));
  const int64_t id = before.landmarks().id(0);
  const int rank_before = NavRankOf(before, id);
  // The replica stops replaying: whatever the primary commits now, it does not have.
  OnReplica("SELECT pg_wal_replay_pause()");
  v1::UploadBatchRequest b;
  b.set_flight_id("replica-flight");
  b.set_seq(1);
  b.mutable_counts()->add_landmark_id(id);
  b.mutable_counts()->add_queried(40);
  b.mutable_counts()->add_inliers(40);
  b.mutable_counts()->add_outliers(0);
  v1::UploadBatchResponse up;
  ASSERT_TRUE(obs_->UploadBatch(Ctx(kAircraftToken).get(), b, &up).ok());
  ASSERT_EQ(up.navrank_updated(), 1u);

  const auto behind_before = server_->read_replica_stats().behind;
  v1::GetTileResponse after;
  ASSERT_TRUE(Get(before.etag(), &after).ok());
  EXPECT_FALSE(after.not_modified()) << "the lagging replica's state is the one the client holds";
  EXPECT_NE(after.etag(), before.etag());
  EXPECT_NE(NavRankOf(after, id), rank_before) << "the upload's NavRank (eq. 80)";
  EXPECT_GT(server_->read_replica_stats().behind, behind_before)
      << "the replica was passed over for being behind this server's write";

  // Replaying again, the replica serves the new state.
  OnReplica("SELECT pg_wal_replay_resume()");
  v1::GetTileResponse caught_up;
  ASSERT_TRUE(EventuallyFromReplica(after.etag(), &caught_up));
  EXPECT_TRUE(caught_up.not_modified());
  EXPECT_EQ(caught_up.etag(), after.etag());
}

TEST_F(ReadReplicaTest, AWriteThroughAnotherServerIsSeenAndNoEtagIsOlderThanHeld) {
  v1::GetTileResponse before;
  ASSERT_TRUE(EventuallyFromReplica("", &before));
  const int64_t id = before.landmarks().id(0);
  // A write this server does not make (another server's, an operator's psql).
  const int rank = PauseReplicaAndRerankOnThePrimary(before, id);
  ASSERT_GE(rank, 0);
  // Within a few sampling periods the server knows the primary has moved on.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  v1::GetTileResponse fresh;
  ASSERT_TRUE(Get("", &fresh).ok());
  EXPECT_NE(fresh.etag(), before.etag());
  EXPECT_EQ(NavRankOf(fresh, id), rank);
  // Holding the new state, the client is never sent the replica's older one.
  for (int i = 0; i < 5; ++i) {
    v1::GetTileResponse again;
    ASSERT_TRUE(Get(fresh.etag(), &again).ok());
    EXPECT_TRUE(again.not_modified());
    EXPECT_EQ(again.etag(), fresh.etag());
  }
  OnReplica("SELECT pg_wal_replay_resume()");
}

// The etag rule alone: a replica that has replayed up to the sampled position (here sampled
// once, a minute's period) but not a write made since through another server, asked by a client
// that already holds that write's state from the other server, must not send its older state.
TEST_F(ReadReplicaTest, NoReplyIsOlderThanTheStateTheClientHolds) {
  RestartWithSamplePeriod(60000);  // the longest allowed: one sample in this test
  v1::GetTileResponse before;
  ASSERT_TRUE(EventuallyFromReplica("", &before));
  const int64_t id = before.landmarks().id(0);
  const int rank = PauseReplicaAndRerankOnThePrimary(before, id);
  ASSERT_GE(rank, 0);
  // The other server reads the primary only.
  ServerOptions so;
  so.listen = "127.0.0.1:0";
  so.db = db_.conninfo();
  so.pool_size = 1;
  so.tokens.Add(kAircraftToken, Role::kAircraft, "aircraft-7");
  auto other = NavmarkServer::Start(std::move(so));
  ASSERT_TRUE(other.ok()) << other.status().ToString();
  auto other_tiles = v1::TileService::NewStub(grpc::CreateChannel(
      "127.0.0.1:" + std::to_string((*other)->port()), grpc::InsecureChannelCredentials()));
  v1::GetTileRequest req;
  req.mutable_tile()->set_z(tile_.z), req.mutable_tile()->set_x(tile_.x);
  req.mutable_tile()->set_y(tile_.y);
  *req.mutable_query() = Query(200);
  v1::GetTileResponse newer;
  ASSERT_TRUE(other_tiles->GetTile(Ctx(kAircraftToken).get(), req, &newer).ok());
  ASSERT_EQ(NavRankOf(newer, id), rank);
  // This server's replica still looks fresh (the one sample predates the write) and holds the
  // older state; the client, holding the newer, gets a 304 under it: the primary's answer.
  const uint64_t reads_before = ReplicaReads();
  v1::GetTileResponse r;
  ASSERT_TRUE(Get(newer.etag(), &r).ok());
  EXPECT_GT(ReplicaReads(), reads_before) << "the replica was asked first";
  EXPECT_TRUE(r.not_modified()) << "sent the replica's older state";
  EXPECT_EQ(r.etag(), newer.etag());
  // Without an etag the replica's state is what it has (a first fetch holds nothing newer).
  OnReplica("SELECT pg_wal_replay_resume()");
}

TEST_F(ReadReplicaTest, AKilledReplicaIsSurvivedAndUsedAgainOnceBack) {
  v1::GetTileResponse before;
  ASSERT_TRUE(EventuallyFromReplica("", &before));
  testing::KillCluster(replica_->data_dir().string());
  const auto down_before = server_->read_replica_stats().down;
  for (int i = 0; i < 10; ++i) {
    v1::GetTileResponse r;
    const auto st = Get("", &r);
    ASSERT_TRUE(st.ok()) << "call " << i << ": " << st.error_message();
    EXPECT_EQ(r.etag(), before.etag());
  }
  EXPECT_GT(server_->read_replica_stats().down, down_before);
  // Restarted (crash recovery as a standby), it serves again.
  const auto st = replica_->Start();
  ASSERT_TRUE(st.ok()) << st.ToString();
  v1::GetTileResponse back;
  ASSERT_TRUE(EventuallyFromReplica(before.etag(), &back));
  EXPECT_TRUE(back.not_modified());
}

TEST_F(ReadReplicaTest, AHungReplicaHoldsNoReadLongAndIsProbedLessAndLessOften) {
  // Every process of the replica stopped, as a machine that froze: its sockets still accept,
  // nothing answers. The server has no statement timeout here, so only the probe's own bound
  // and the connect timeout end a wait on it.
  v1::GetTileResponse before;
  ASSERT_TRUE(EventuallyFromReplica("", &before));
  const auto procs = testing::ClusterProcesses(replica_->data_dir().string());
  ASSERT_FALSE(procs.empty());
  struct Resume {
    const std::vector<pid_t>& procs;
    ~Resume() {
      for (pid_t p : procs) kill(p, SIGCONT);
    }
  } resume{procs};
  for (pid_t p : procs) ASSERT_EQ(kill(p, SIGSTOP), 0);
  const auto down_before = server_->read_replica_stats().down;
  // 9 s of reads, one every 50 ms. Each wait on the hung replica is one probe (1 s, on the
  // open connection) or one connection attempt (2 s, after); failures in a row double its time
  // out (1, 2, 4 s), so it is asked at about 0, 2 and 6 s: 3 slow reads, where a time out of a
  // second each time would give 4 (0, 2, 5, 8 s).
  const auto t0 = std::chrono::steady_clock::now();
  int slow = 0, n = 0;
  double worst = 0;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(9)) {
    const auto t = std::chrono::steady_clock::now();
    v1::GetTileResponse r;
    const auto st = Get("", &r);
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
    ASSERT_TRUE(st.ok()) << "read " << n << ": " << st.error_message();
    EXPECT_EQ(r.etag(), before.etag());
    worst = std::max(worst, took);
    slow += took > 0.5;
    ++n;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_LT(worst, 3.5) << "a read waited on the hung replica";
  EXPECT_GE(slow, 1) << "the hung replica was never asked";
  EXPECT_LE(slow, 3) << "the hung replica was asked as often as a healthy one that failed once";
  EXPECT_GE(server_->read_replica_stats().down, down_before + 1);
  // Woken, it serves again once its time out has run (at most 8 s).
  for (pid_t p : procs) kill(p, SIGCONT);
  v1::GetTileResponse back;
  bool served = false;
  for (int i = 0; i < 2 && !served; ++i) served = EventuallyFromReplica(before.etag(), &back);
  ASSERT_TRUE(served);
  EXPECT_TRUE(back.not_modified());
}

}  // namespace
}  // namespace navmark::server::service
