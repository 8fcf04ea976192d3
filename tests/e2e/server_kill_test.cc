// navmark-server as a real process: SIGKILLed in the middle of an upload, restarted, the
// upload retried in full: the store ends exactly as after one clean upload. Then SIGTERM
// stops it gracefully.
#include <arpa/inet.h>
#include <grpcpp/create_channel.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <fstream>
#include <thread>

#include "navmark/v1/observations.grpc.pb.h"
#include "server/ingest/ingest.h"
#include "support/postgis_env.h"
#include "support/raster_fixtures.h"

namespace navmark {
namespace {

int FreePort() {
  int s = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  close(s);
  return ntohs(a.sin_port);
}

// The same server, configured by a file instead of flags.
pid_t StartServerFromConfig(const std::string& config) {
  pid_t pid = fork();
  if (pid == 0) {
    execl(NAVMARK_SERVER_BINARY, NAVMARK_SERVER_BINARY, "--config", config.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

pid_t StartServer(const std::string& db, const std::string& tokens, int port) {
  pid_t pid = fork();
  if (pid == 0) {
    const std::string listen = "127.0.0.1:" + std::to_string(port);
    execl(NAVMARK_SERVER_BINARY, NAVMARK_SERVER_BINARY, "--db", db.c_str(), "--tokens",
          tokens.c_str(), "--listen", listen.c_str(), "--pool", "2", static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

bool WaitReady(const std::shared_ptr<grpc::Channel>& ch) {
  return ch->WaitForConnected(std::chrono::system_clock::now() + std::chrono::seconds(20));
}

TEST(ServerProcess, KilledMidUploadThenRetriedCountsOnce) {
  testing::TempDir dir;
  testing::ScratchDatabase db;
  testing::GeoTiffSpec s;
  s.geotransform = {600000, 2, 0, 5250000, 0, -2};
  ASSERT_TRUE(testing::WriteGeoTiff(dir.Path("o.tif"), testing::MakeTexture(1200, 900, 9), s));
  server::ingest::IngestOptions o;
  o.raster = dir.Path("o.tif");
  ASSERT_TRUE(server::ingest::Ingest(db.conn(), o).ok());
  auto ids = db.conn().Query("SELECT id FROM landmarks ORDER BY id LIMIT 3000");
  ASSERT_TRUE(ids.ok());
  ASSERT_GE(ids->rows(), 1200);
  const std::string tokens = dir.Path("tokens.txt");
  std::ofstream(tokens) << "aircraft-token-0042 aircraft test-aircraft\n";

  // 120 batches of 10 landmarks; landmark j of batch b gets (q, i, o) = (3, 2, 1) + b % 3.
  constexpr int kBatches = 120, kPer = 10;
  auto batch = [&](int b) {
    v1::UploadBatchRequest r;
    r.set_flight_id("kill-test");
    r.set_seq(static_cast<uint32_t>(b));
    for (int j = 0; j < kPer; ++j) {
      r.mutable_counts()->add_landmark_id(ids->Int(b * kPer + j, 0));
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

}  // namespace
}  // namespace navmark
