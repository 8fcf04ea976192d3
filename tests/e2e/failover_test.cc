// The primary dies under load and Patroni replaces it: a three-node highly available PostGIS
// (Patroni + etcd, server/embedded/ha_cluster), a real navmark-server process given the
// multi-host connection string and the three nodes as read replicas, 8 aircraft uploading and
// 16 readers fetching tiles. The primary is SIGKILLed (its postmaster), its postmaster alone
// stopped (SIGSTOP), then hung (every process of its node stopped), then cut off from etcd. Each
// time: writes come back within 30 s, no acknowledged batch is lost or doubled, the old primary
// rejoins as a standby, and a hung primary that wakes up refuses writes (no split brain).
// NAVMARK_FAILOVER_KILLS sets how many SIGKILLs (default 2; SCALING.md has a longer run).
#include <grpcpp/create_channel.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <thread>

#include "common/navrank.h"
#include "common/tiles.h"
#include "navmark/v1/observations.grpc.pb.h"
#include "navmark/v1/tiles.grpc.pb.h"
#include "server/embedded/ha_cluster.h"
#include "server/store/connection.h"
#include "support/synthetic_ingest.h"
#include "support/tcp_proxy.h"
#include "support/test_files.h"

namespace navmark {
namespace {
using Clock = std::chrono::steady_clock;
constexpr const char* kToken = "aircraft-token-0042";

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The uploads of the whole run: every acknowledgement, with when its call was sent.
struct Acks {
  std::mutex mu;
  std::vector<std::pair<Clock::time_point, Clock::time_point>> sent_acked;
  // Seconds from `t` to the first acknowledgement of a call sent after `t`; -1 if none yet.
  double FirstAfter(Clock::time_point t) {
    std::lock_guard<std::mutex> lock(mu);
    double best = -1;
    for (const auto& [s, a] : sent_acked) {
      if (s < t) continue;
      const double d = std::chrono::duration<double>(a - t).count();
      if (best < 0 || d < best) best = d;
    }
    return best;
  }
  size_t Count() {
    std::lock_guard<std::mutex> lock(mu);
    return sent_acked.size();
  }
};

class Failover : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::LetTheClusterAccountEnter(dir_.path());
    for (int i = 0; i < 3; ++i) proxies_.push_back(nullptr);
  }
  void TearDown() override {
    if (server_ > 0) {
      kill(server_, SIGKILL);
      waitpid(server_, nullptr, 0);
    }
    if (cluster_) (void)cluster_->Stop();  // also when the test failed halfway
  }

  // Writes one batch through the old primary's own socket, bypassing the server: a primary that
  // woke up after it was replaced must not take it. true if it committed.
  bool WriteDirectly(int node) {
    auto c = server::store::Connection::Open(cluster_->NodeConnInfo(node, "navmark"));
    if (!c.ok()) return false;
    c->set_reply_timeout(std::chrono::seconds(40));
    return c
        ->Execute(
            "CREATE TABLE IF NOT EXISTS split_brain_probe (x int); "
            "INSERT INTO split_brain_probe VALUES (1)")
        .ok();
  }

  // The primary now, asked again for up to 10 s while a node is between roles; -1 if none.
  int PrimaryNow() const {
    for (int i = 0; i < 50; ++i) {
      if (const auto p = cluster_->Primary()) return *p;
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    return -1;
  }

  testing::TempDir dir_;
  std::vector<std::unique_ptr<testing::TcpProxy>> proxies_;
  std::optional<server::embedded::HaCluster> cluster_;
  pid_t server_ = -1;
};

TEST_F(Failover, ThePrimaryDiesHangsAndIsCutOffAndNoAcknowledgedUploadIsLost) {
  const char* env = std::getenv("NAVMARK_FAILOVER_KILLS");
  const int kKills = env ? std::max(1, std::atoi(env)) : 2;
  // A proxy between each node's Patroni and etcd, to cut the primary off.
  server::embedded::HaClusterOptions o;
  o.root = dir_.Path("ha");
  o.end_with_caller = true;  // an aborted test leaves no cluster behind
  auto located = server::embedded::HaCluster::Locate(o);
  ASSERT_TRUE(located.ok()) << located.status().ToString();
  cluster_.emplace(std::move(*located));
  std::vector<int> routes;
  for (int i = 0; i < 3; ++i) {
    proxies_[i] = std::make_unique<testing::TcpProxy>(cluster_->etcd_port());
    routes.push_back(proxies_[i]->port());
  }
  cluster_->RouteNodesToEtcd(routes);
  const auto t_start = Clock::now();
  const auto started = cluster_->Start();
  ASSERT_TRUE(started.ok()) << started.ToString();
  std::printf("3-node cluster up in %.1f s\n", Since(t_start));

  // A synthetic orthoimage's landmarks, ingested through the multi-host string.
  std::vector<int64_t> ids;
  common::TileId tile{};
  {
    auto conn = server::store::Connection::Open(cluster_->ConnInfo());
    ASSERT_TRUE(conn.ok()) << conn.status().ToString();
    const auto st = testing::IngestSyntheticOrthoimage(*conn, dir_.path(), 400, &ids);
    ASSERT_TRUE(st.ok()) << st.ToString();
    auto busiest =
        conn->Query("SELECT base_tile FROM landmarks GROUP BY 1 ORDER BY count(*) DESC, 1 LIMIT 1");
    ASSERT_TRUE(busiest.ok());
    tile = *common::UnpackTileId(static_cast<uint64_t>(busiest->Int(0, 0)));
  }
  ASSERT_EQ(ids.size(), 400u);
  std::ofstream(dir_.Path("tokens.txt")) << kToken << " aircraft test-aircraft\n";

  const std::string listen = "127.0.0.1:" + std::to_string(testing::FreePort());
  std::vector<std::string> argv = {NAVMARK_SERVER_BINARY,
                                   "--db",
                                   cluster_->ConnInfo(),
                                   "--tokens",
                                   dir_.Path("tokens.txt"),
                                   "--listen",
                                   listen,
                                   "--pool",
                                   "8",
                                   "--statement-timeout-ms",
                                   "5000"};
  for (int i = 0; i < 3; ++i) {
    argv.push_back("--db-replica");
    argv.push_back(cluster_->StandbyConnInfo(i));
  }
  const pid_t server = testing::SpawnProcess(argv, dir_.Path("server.log"));
  ASSERT_GT(server, 0);
  server_ = server;
  auto ch = grpc::CreateChannel(listen, grpc::InsecureChannelCredentials());
  ASSERT_TRUE(ch->WaitForConnected(std::chrono::system_clock::now() + std::chrono::seconds(20)));

  // 8 aircraft, each its own flight of numbered batches, resending from the first batch not
  // acknowledged, as `navmark upload` does.
  constexpr int kAircraft = 8, kReaders = 16;
  auto batch = [&](int a, int b) {
    v1::UploadBatchRequest r;
    r.set_flight_id("ha-" + std::to_string(a));
    r.set_seq(static_cast<uint32_t>(b));
    for (int j = 0; j < 5; ++j) {
      r.mutable_counts()->add_landmark_id(ids[size_t((a * 53 + b * 7 + j * 3) % ids.size())]);
      r.mutable_counts()->add_queried(3 + b % 5);
      r.mutable_counts()->add_inliers(1 + (a + b) % 2);
      r.mutable_counts()->add_outliers((a + b) % 2);
    }
    return r;
  };
  std::atomic<bool> stop{false};
  Acks acks;
  std::vector<std::thread> threads;
  std::vector<int> sent(kAircraft, 0);
  std::atomic<int64_t> failed_uploads{0};
  std::atomic<int64_t> reads{0}, read_failures{0}, failed_retries{0};
  // Reads that rode through a failover are slower rather than failed: how much slower.
  std::atomic<int64_t> slowest_read_ms{0}, reads_over_1s{0};
  // The reads' failures by phase of the test (steady, each kill, the stop, the freeze, the
  // cut-off), with the first error of each, so that a failure says which failover caused it.
  constexpr int kMaxPhases = 32;
  std::vector<std::string> phase_names = {"steady"};
  std::atomic<int> phase{0};
  std::array<std::atomic<int64_t>, kMaxPhases> phase_failures{}, phase_double{};
  std::array<std::string, kMaxPhases> phase_error;
  std::mutex phase_mu;
  auto begin_phase = [&](const std::string& name) {
    std::lock_guard<std::mutex> lock(phase_mu);
    if (static_cast<int>(phase_names.size()) >= kMaxPhases) return;
    phase_names.push_back(name);
    phase = static_cast<int>(phase_names.size()) - 1;
  };
  // Joins the load's threads however the test ends (an ASSERT returns early).
  struct Joiner {
    std::atomic<bool>& stop;
    std::vector<std::thread>& threads;
    ~Joiner() {
      stop = true;
      for (auto& t : threads)
        if (t.joinable()) t.join();
    }
  } joiner{stop, threads};
  for (int a = 0; a < kAircraft; ++a) {
    threads.emplace_back([&, a] {
      auto stub = v1::ObservationService::NewStub(ch);
      while (!stop) {
        grpc::ClientContext ctx;
        ctx.AddMetadata("authorization", std::string("Bearer ") + kToken);
        ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(15));
        v1::UploadBatchResponse resp;
        const auto t0 = Clock::now();
        const auto st = stub->UploadBatch(&ctx, batch(a, sent[a]), &resp);
        if (!st.ok()) {
          ++failed_uploads;
          std::this_thread::sleep_for(std::chrono::milliseconds(100));
          continue;
        }
        ++sent[a];
        {
          std::lock_guard<std::mutex> lock(acks.mu);
          acks.sent_acked.emplace_back(t0, Clock::now());
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    });
  }
  // 16 readers: a read that fails is retried once at once; the retry must not fail too.
  for (int k = 0; k < kReaders; ++k) {
    threads.emplace_back([&] {
      auto stub = v1::TileService::NewStub(ch);
      v1::GetTileRequest req;
      req.mutable_tile()->set_z(tile.z);
      req.mutable_tile()->set_x(tile.x);
      req.mutable_tile()->set_y(tile.y);
      req.mutable_query()->set_kind(v1::DESCRIPTOR_KIND_BRISK);
      req.mutable_query()->set_k(50);
      bool last_failed = false;
      while (!stop) {
        grpc::ClientContext ctx;
        ctx.AddMetadata("authorization", std::string("Bearer ") + kToken);
        ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
        v1::GetTileResponse resp;
        const int ph = phase.load();
        const auto t0 = Clock::now();
        const auto st = stub->GetTile(&ctx, req, &resp);
        const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t0);
        int64_t seen = slowest_read_ms.load();
        while (ms.count() > seen && !slowest_read_ms.compare_exchange_weak(seen, ms.count())) {
        }
        if (ms.count() > 1000) ++reads_over_1s;
        const bool ok = st.ok() && resp.landmarks().id_size() > 0;
        ++reads;
        if (!ok) {
          ++read_failures;
          ++phase_failures[ph];
          if (last_failed) ++failed_retries, ++phase_double[ph];
          std::lock_guard<std::mutex> lock(phase_mu);
          if (phase_error[ph].empty())
            phase_error[ph] = st.ok() ? "an empty tile" : st.error_message();
        }
        last_failed = !ok;
        std::this_thread::sleep_for(std::chrono::milliseconds(ok ? 50 : 0));
      }
    });
  }
  auto wait_for_writes = [&](const char* when) {
    const size_t before = acks.Count();
    const auto until = Clock::now() + std::chrono::seconds(60);
    while (acks.Count() < before + 20 && Clock::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    ASSERT_GE(acks.Count(), before + 20) << "uploads do not flow " << when;
  };
  std::vector<double> recovery;
  // Waits for the writes after `t0` (the failure) and for the failed node to be a standby again.
  auto recover = [&](Clock::time_point t0, int old_primary, const std::string& what) {
    double r = -1;
    while (r < 0 && Since(t0) < 60) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      r = acks.FirstAfter(t0);
    }
    ASSERT_GE(r, 0) << what << ": no write was acknowledged within 60 s";
    recovery.push_back(r);
    const auto settled = cluster_->WaitForPrimary(2, 120);
    ASSERT_TRUE(settled.ok()) << what << ": " << settled.ToString();
    const auto members = cluster_->Members();
    EXPECT_EQ(members[old_primary].role, "standby") << what << ": the old primary did not rejoin";
    std::printf("%s: writes again after %.2f s; new primary node%d, node%d rejoined as standby\n",
                what.c_str(), r, PrimaryNow() + 1, old_primary + 1);
  };

  wait_for_writes("before the first kill");
  // 1. SIGKILL of the primary's postmaster (its backends exit with it).
  for (int k = 0; k < kKills; ++k) {
    const int p = PrimaryNow();
    ASSERT_GE(p, 0) << "no primary";
    const pid_t pm = cluster_->Members()[p].postmaster_pid;
    ASSERT_GT(pm, 0);
    const auto t0 = Clock::now();
    begin_phase("kill " + std::to_string(k + 1));
    ASSERT_EQ(kill(pm, SIGKILL), 0);
    recover(t0, p, "kill " + std::to_string(k + 1));
    wait_for_writes("after a kill");
  }

  // 2a. The primary's postmaster alone stopped: Patroni 3.0 does not notice (its own
  // connection, a backend, still answers), and neither do the server's pooled connections. No
  // failover, then, and none is needed: writes go on through the connections already open, and
  // no second primary appears. (New connections wait for connect_timeout: docs/operator.md.)
  {
    const int p = PrimaryNow();
    ASSERT_GE(p, 0) << "no primary";
    const pid_t pm = cluster_->Members()[p].postmaster_pid;
    const auto t0 = Clock::now();
    begin_phase("postmaster stopped");
    ASSERT_EQ(kill(pm, SIGSTOP), 0);
    std::this_thread::sleep_for(std::chrono::seconds(8));
    const double r = acks.FirstAfter(t0);
    const auto members = cluster_->Members();
    kill(pm, SIGCONT);
    EXPECT_GE(r, 0) << "no write went through while the postmaster alone was stopped";
    int primaries = 0;
    for (const auto& m : members) primaries += m.role == "primary";
    EXPECT_LE(primaries, 1) << "two primaries while the postmaster was stopped";
    ASSERT_TRUE(cluster_->WaitForPrimary(2, 60).ok());
    EXPECT_EQ(PrimaryNow(), p) << "a stopped postmaster alone should not fail over";
    std::printf("postmaster alone stopped 8 s: writes went on (first after %.2f s), no failover\n",
                r);
    wait_for_writes("after the stopped postmaster");
  }

  // 2. A hung primary: every process of its node stopped (Patroni, the postmaster and its
  // backends), as a machine that freezes. Its leader key runs out and a standby takes over.
  {
    const int p = PrimaryNow();
    ASSERT_GE(p, 0) << "no primary";
    auto procs = testing::ClusterProcesses((cluster_->node_dir(p) / "data").string());
    procs.push_back(cluster_->Members()[p].patroni_pid);
    const auto t0 = Clock::now();
    begin_phase("node frozen");
    for (pid_t q : procs) kill(q, SIGSTOP);
    double r = -1;
    while (r < 0 && Since(t0) < 60) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      r = acks.FirstAfter(t0);
    }
    // Wake it: Patroni finds another leader and demotes it. Meanwhile a write on it directly
    // must not commit (synchronous replication: no standby acknowledges it any more).
    for (pid_t q : procs) kill(q, SIGCONT);
    ASSERT_GE(r, 0) << "hung primary: no write within 60 s";
    EXPECT_FALSE(WriteDirectly(p)) << "the old primary took a write after it was replaced";
    recovery.push_back(r);
    ASSERT_TRUE(cluster_->WaitForPrimary(2, 120).ok());
    EXPECT_EQ(cluster_->Members()[p].role, "standby");
    EXPECT_FALSE(WriteDirectly(p)) << "the old primary, a standby now, took a write";
    std::printf("hung primary: writes again after %.2f s; node%d rejoined as standby\n", r, p + 1);
    wait_for_writes("after the hung primary");
  }

  // 3. The primary cut off from etcd (its Patroni's link only): it demotes itself, the key runs
  // out, a standby takes over; the link comes back and it rejoins.
  {
    const int p = PrimaryNow();
    ASSERT_GE(p, 0) << "no primary";
    const auto t0 = Clock::now();
    begin_phase("cut off from etcd");
    proxies_[p]->Cut();
    // The cut-off primary goes on taking writes (its synchronous standby has each of them)
    // until it demotes itself; what counts is the first write after another node took over.
    const auto until = Clock::now() + std::chrono::seconds(60);
    std::optional<int> now_primary;
    while (Clock::now() < until) {
      now_primary = cluster_->Primary();
      if (now_primary && *now_primary != p) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ASSERT_TRUE(now_primary && *now_primary != p) << "no other node became primary";
    const auto t_new = Clock::now();
    double r = -1;
    while (r < 0 && Since(t_new) < 60) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      r = acks.FirstAfter(t_new);
    }
    ASSERT_GE(r, 0) << "cut-off primary: no write after the new primary took over";
    r += std::chrono::duration<double>(t_new - t0).count();
    // No split brain while cut off: once another node is primary, the cut-off one is not.
    EXPECT_NE(cluster_->Members()[p].role, "primary");
    EXPECT_FALSE(WriteDirectly(p)) << "the cut-off primary took a write";
    proxies_[p]->Restore();
    recovery.push_back(r);
    ASSERT_TRUE(cluster_->WaitForPrimary(2, 120).ok());
    EXPECT_EQ(cluster_->Members()[p].role, "standby");
    std::printf("primary cut off from etcd: writes again after %.2f s\n", r);
    wait_for_writes("after the cut-off");
  }
  stop = true;
  for (auto& t : threads) t.join();
  threads.clear();

  for (size_t i = 0; i < recovery.size(); ++i) {
    EXPECT_LT(recovery[i], 30.0) << "failover " << i + 1 << " took too long";
  }
  auto sorted = recovery;
  std::sort(sorted.begin(), sorted.end());
  std::printf(
      "%zu failovers: writes again after p50 %.2f s, worst %.2f s; %lld upload calls failed and "
      "were retried; %lld of %lld tile reads failed, %lld retries failed\n",
      sorted.size(), sorted[sorted.size() / 2], sorted.back(),
      static_cast<long long>(failed_uploads.load()), static_cast<long long>(read_failures.load()),
      static_cast<long long>(reads.load()), static_cast<long long>(failed_retries.load()));
  std::printf("  the slowest tile read took %.2f s; %lld reads took over 1 s\n",
              slowest_read_ms.load() / 1000.0, static_cast<long long>(reads_over_1s.load()));
  for (size_t i = 0; i < phase_names.size(); ++i) {
    std::printf("  %-20s %lld reads failed, %lld retries failed%s%s\n", phase_names[i].c_str(),
                static_cast<long long>(phase_failures[i].load()),
                static_cast<long long>(phase_double[i].load()),
                phase_error[i].empty() ? "" : "; first: ", phase_error[i].c_str());
  }
  // Tile reads never fail for longer than one retry.
  EXPECT_EQ(failed_retries.load(), 0) << "tile reads failed twice in a row";
  EXPECT_GT(reads.load(), 1000);

  // Every acknowledged batch is in the store exactly once; the stats are their sums; NavRank
  // is eq. 80 over them.
  auto conn = server::store::Connection::Open(cluster_->ConnInfo());
  ASSERT_TRUE(conn.ok()) << conn.status().ToString();
  int64_t want_q = 0, want_i = 0, want_o = 0;
  for (int a = 0; a < kAircraft; ++a) {
    auto n = conn->Query(
        "SELECT count(*), coalesce(max(seq), -1) FROM upload_batches WHERE "
        "flight_id = $1",
        {"ha-" + std::to_string(a)});
    ASSERT_TRUE(n.ok()) << n.status().ToString();
    // Acknowledged: sent[a]; one more may have committed with its answer lost (and would come
    // again first on the next upload, as already applied).
    const int64_t got = n->Int(0, 0);
    EXPECT_TRUE(got == sent[a] || got == sent[a] + 1)
        << "aircraft " << a << ": " << got << " batches stored, " << sent[a] << " acked";
    EXPECT_EQ(n->Int(0, 1), got - 1) << "batch numbers with a gap";
    for (int b = 0; b < got; ++b) {
      const auto r = batch(a, b);
      for (int j = 0; j < r.counts().landmark_id_size(); ++j) {
        want_q += r.counts().queried(j), want_i += r.counts().inliers(j),
            want_o += r.counts().outliers(j);
      }
    }
  }
  auto sums = conn->Query("SELECT sum(queried), sum(inliers), sum(outliers) FROM landmark_stats");
  ASSERT_TRUE(sums.ok());
  EXPECT_EQ(sums->Int(0, 0), want_q);
  EXPECT_EQ(sums->Int(0, 1), want_i);
  EXPECT_EQ(sums->Int(0, 2), want_o);
  EXPECT_EQ(conn->Query("SELECT * FROM split_brain_probe").status().code(),
            common::StatusCode::kInternal)
      << "a write on a replaced primary survived";
  auto ranks = conn->Query(
      "SELECT l.response, k.max_response, s.queried, s.inliers, s.outliers, l.navrank "
      "FROM landmark_stats s JOIN landmarks l ON l.id = s.landmark_id "
      "JOIN descriptor_kinds k ON k.id = l.descriptor_kind WHERE NOT s.dirty");
  ASSERT_TRUE(ranks.ok()) << ranks.status().ToString();
  ASSERT_GT(ranks->rows(), 100);
  int wrong = 0;
  for (int r = 0; r < ranks->rows(); ++r) {
    const int want = common::NavRank(static_cast<float>(ranks->Double(r, 0)),
                                     static_cast<float>(ranks->Double(r, 1)), ranks->Int(r, 2),
                                     ranks->Int(r, 3), ranks->Int(r, 4), {});
    wrong += want != ranks->Int(r, 5);
  }
  EXPECT_EQ(wrong, 0) << "landmarks whose NavRank is not eq. 80 over their stats";

  kill(server, SIGTERM);
  int status = 0;
  waitpid(server, &status, 0);
  server_ = -1;
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "server exit " << status;
}

}  // namespace
}  // namespace navmark
