// PostgreSQL SIGKILLed at random points of an upload stream, with every process of the cluster
// (the postmaster and its backends, as a power loss of the database machine), and restarted by
// crash recovery each time. navmark-server, a real process, is never restarted: it recovers by
// itself. The aircraft resends from its first unacknowledged batch, so a batch whose commit
// the kill raced comes again: nothing lost, nothing doubled. NAVMARK_PG_KILLS sets how many
// kills (default 8 in the suite, as each restart is a crash recovery; README has a 100-kill run).
#include <fcntl.h>
#include <grpcpp/create_channel.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "navmark/v1/observations.grpc.pb.h"
#include "server/embedded/cluster.h"
#include "support/synthetic_ingest.h"
#include "support/test_files.h"

namespace navmark {
namespace {
namespace fs = std::filesystem;

using testing::FreePort;
using testing::KillCluster;

TEST(PostgresKill, RandomKillsOfTheStoreLoseNothingAndDoubleNothing) {
  const char* env = std::getenv("NAVMARK_PG_KILLS");
  const int kKills = env ? std::atoi(env) : 8;
  testing::TempDir dir;
  testing::LetTheClusterAccountEnter(dir.path());
  server::embedded::ClusterOptions co;
  co.root = dir.Path("db");
  auto cluster = server::embedded::Cluster::Locate(co);
  ASSERT_TRUE(cluster.ok()) << cluster.status().ToString();
  ASSERT_TRUE(cluster->Start().ok());
  std::vector<int64_t> ids;
  {
    auto conn = server::store::Connection::Open(cluster->ConnInfo());
    ASSERT_TRUE(conn.ok()) << conn.status().ToString();
    const auto st = testing::IngestSyntheticOrthoimage(*conn, dir.path(), 300, &ids);
    ASSERT_TRUE(st.ok()) << st.ToString();
  }
  ASSERT_EQ(ids.size(), 300u);
  const std::string tokens = dir.Path("tokens.txt");
  std::ofstream(tokens) << "aircraft-token-0042 aircraft test-aircraft\n";

  const int port = FreePort();
  const std::string listen = "127.0.0.1:" + std::to_string(port);
  const std::string db = cluster->ConnInfo();
  const std::string log = dir.Path("server.log");
  // The server's log to a file: the outage's details go there, not to the aircraft.
  const pid_t server = testing::SpawnProcess(
      {NAVMARK_SERVER_BINARY, "--db", db, "--tokens", tokens, "--listen", listen, "--pool", "2"},
      log);
  ASSERT_GT(server, 0);
  auto ch = grpc::CreateChannel(listen, grpc::InsecureChannelCredentials());
  ASSERT_TRUE(ch->WaitForConnected(std::chrono::system_clock::now() + std::chrono::seconds(20)));
  auto stub = v1::ObservationService::NewStub(ch);

  // Batches of 6 landmarks with counts that differ by batch: a lost or doubled one shows.
  const int kBatches = 40 * kKills + 60;
  auto batch = [&](int b) {
    v1::UploadBatchRequest r;
    r.set_flight_id("store-kills");
    r.set_seq(static_cast<uint32_t>(b));
    for (int j = 0; j < 6; ++j) {
      r.mutable_counts()->add_landmark_id(ids[size_t((b * 7 + j * 3) % 300)]);
      r.mutable_counts()->add_queried(3 + b % 5);
      r.mutable_counts()->add_inliers(1 + b % 2);
      r.mutable_counts()->add_outliers(b % 2);
    }
    return r;
  };
  int64_t want_q = 0, want_i = 0, want_o = 0;
  for (int b = 0; b < kBatches; ++b)
    want_q += 6 * (3 + b % 5), want_i += 6 * (1 + b % 2), want_o += 6 * (b % 2);

  std::atomic<int> next{0};  // the first batch not acknowledged
  std::atomic<bool> done{false};
  int64_t failed_calls = 0, already = 0;
  std::set<std::string> failure_codes;
  std::thread aircraft([&] {
    while (next < kBatches) {
      grpc::ClientContext ctx;
      ctx.AddMetadata("authorization", "Bearer aircraft-token-0042");
      ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
      v1::UploadBatchResponse resp;
      const auto st = stub->UploadBatch(&ctx, batch(next), &resp);
      if (!st.ok()) {
        ++failed_calls;
        failure_codes.insert(std::to_string(st.error_code()) + " " + st.error_message());
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        continue;
      }
      already += resp.already_applied();
      ++next;
    }
    done = true;
  });
  std::mt19937 rng(20261216);
  int kills = 0;
  double outage_s = 0;
  for (; kills < kKills && !done; ++kills) {
    // Once batches flow again, a random 0-60 ms into the stream: mid-statement, mid-commit.
    const int before = next;
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (next == before && !done && std::chrono::steady_clock::now() < give_up)
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    ASSERT_FALSE(next == before && !done) << "no batch went through after restart " << kills;
    std::this_thread::sleep_for(
        std::chrono::microseconds(std::uniform_int_distribution<int>(0, 60000)(rng)));
    const auto t0 = std::chrono::steady_clock::now();
    KillCluster(cluster->data_dir().string());
    const auto restarted = cluster->Start();  // crash recovery
    ASSERT_TRUE(restarted.ok()) << "kill " << kills << ": " << restarted.ToString();
    outage_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  aircraft.join();
  EXPECT_EQ(kills, kKills) << "the upload finished before the kills did: lengthen it";
  EXPECT_GT(failed_calls, 0) << "the outages should have failed some calls";
  for (const auto& f : failure_codes) {
    // A store outage reaches the aircraft as UNAVAILABLE (14) or a conflict (10), never as
    // PostgreSQL's own words.
    EXPECT_TRUE(f.rfind("14 ", 0) == 0 || f.rfind("10 ", 0) == 0) << f;
    EXPECT_EQ(f.find("postgres"), std::string::npos) << f;
    EXPECT_EQ(f.find("SQLSTATE"), std::string::npos) << f;
  }
  auto conn = server::store::Connection::Open(cluster->ConnInfo());
  ASSERT_TRUE(conn.ok());
  auto scalar = [&](const std::string& sql) {
    auto r = conn->Query(sql);
    if (!r.ok() || r->rows() != 1) return "error: " + std::string(r.status().message());
    return std::string(r->Text(0, 0));
  };
  EXPECT_EQ(scalar("SELECT count(*) FROM upload_batches WHERE flight_id = 'store-kills'"),
            std::to_string(kBatches));
  EXPECT_EQ(scalar("SELECT sum(queried) FROM landmark_stats"), std::to_string(want_q));
  EXPECT_EQ(scalar("SELECT sum(inliers) FROM landmark_stats"), std::to_string(want_i));
  EXPECT_EQ(scalar("SELECT sum(outliers) FROM landmark_stats"), std::to_string(want_o));
  std::printf(
      "%d kills of the store (mean outage %.2f s), %lld failed calls retried, %lld batches came "
      "again after a commit the kill took the answer of\n",
      kills, kills ? outage_s / kills : 0.0, static_cast<long long>(failed_calls),
      static_cast<long long>(already));
  std::ifstream log_in(log);
  const std::string server_log((std::istreambuf_iterator<char>(log_in)), {});
  EXPECT_NE(server_log.find("event=rpc_error_detail"), std::string::npos)
      << "the outage's detail should be in the server's log";
  kill(server, SIGTERM);
  int status = 0;
  waitpid(server, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the server survived: " << status;
  (void)cluster->Stop();
}

}  // namespace
}  // namespace navmark
