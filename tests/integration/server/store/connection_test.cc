// The libpq connection's bounded waits: a hung server (its backend stopped, the kernel still
// acknowledging) ends in UNAVAILABLE after the reply timeout instead of holding the caller, and
// a connection attempt to one ends after the connect timeout.
#include "server/store/connection.h"

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>

#include "support/postgis_env.h"

namespace navmark::server::store {
namespace {
using testing::ScratchDatabase;

// Resumes a stopped backend when the test ends, whatever it asserted.
struct Resume {
  pid_t pid;
  ~Resume() { kill(pid, SIGCONT); }
};

TEST(Connection, ReplyTimeoutDropsTheConnectionOfAHungServer) {
  ScratchDatabase db;
  auto c = Connection::Open(db.conninfo());
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  c->set_reply_timeout(std::chrono::milliseconds(500));
  auto pid = c->Query("SELECT pg_backend_pid()");
  ASSERT_TRUE(pid.ok()) << pid.status().ToString();
  const pid_t backend = static_cast<pid_t>(pid->Int(0, 0));
  ASSERT_EQ(kill(backend, SIGSTOP), 0);
  Resume resume{backend};
  const auto t0 = std::chrono::steady_clock::now();
  auto r = c->Query("SELECT 1");
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), common::StatusCode::kUnavailable);
  EXPECT_NE(r.status().message().find("did not answer within 500 ms"), std::string::npos)
      << r.status().ToString();
  EXPECT_GE(waited, 0.45);
  EXPECT_LT(waited, 3.0);
  // The pool reopens a connection whose status is bad.
  EXPECT_EQ(PQstatus(c->raw()), CONNECTION_BAD);
}

TEST(Connection, BoundedWaitKeepsSlowAnswersAndErrors) {
  ScratchDatabase db;
  auto c = Connection::Open(db.conninfo());
  ASSERT_TRUE(c.ok());
  c->set_reply_timeout(std::chrono::milliseconds(3000));
  // An answer that takes a while, but less than the timeout, arrives.
  auto slow = c->Query("SELECT 7 FROM pg_sleep(0.3)");
  ASSERT_TRUE(slow.ok()) << slow.status().ToString();
  EXPECT_EQ(slow->Int(0, 0), 7);
  // Several statements: the error of the failing one is what Execute returns, as PQexec did.
  auto st = c->Execute("SELECT 1; SELECT 1/0; SELECT 2");
  EXPECT_EQ(st.code(), common::StatusCode::kInvalidArgument) << st.ToString();
  EXPECT_NE(st.message().find("22012"), std::string::npos) << st.ToString();
  EXPECT_EQ(PQstatus(c->raw()), CONNECTION_OK);
  // COPY still starts and ends through the bounded wait.
  ASSERT_TRUE(c->Execute("CREATE TEMP TABLE t (x int)").ok());
  ASSERT_TRUE(c->BeginCopyIn("COPY t FROM STDIN").ok());
  ASSERT_TRUE(c->PutCopyData("1\n2\n", 4).ok());
  ASSERT_TRUE(c->EndCopyIn().ok());
  auto n = c->Query("SELECT count(*) FROM t");
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(n->Int(0, 0), 2);
}

TEST(Connection, AStatementAfterAnAbandonedCopyRuns) {
  // An ingest cancelled halfway leaves its COPY open; its transaction's ROLLBACK must still go
  // through (as it did under PQexec), and the rows sent are not kept.
  ScratchDatabase db;
  auto c = Connection::Open(db.conninfo());
  ASSERT_TRUE(c.ok());
  c->set_reply_timeout(std::chrono::milliseconds(3000));
  ASSERT_TRUE(c->Execute("CREATE TABLE kept (x int)").ok());
  ASSERT_TRUE(c->Execute("BEGIN").ok());
  ASSERT_TRUE(c->BeginCopyIn("COPY kept FROM STDIN").ok());
  ASSERT_TRUE(c->PutCopyData("1\n2\n", 4).ok());
  const auto rolled_back = c->Execute("ROLLBACK");
  EXPECT_TRUE(rolled_back.ok()) << rolled_back.ToString();
  auto n = c->Query("SELECT count(*) FROM kept");
  ASSERT_TRUE(n.ok()) << n.status().ToString();
  EXPECT_EQ(n->Int(0, 0), 0);
}

TEST(Connection, AWriteOnANodeThatBecameReadOnlyIsUnavailableNotInternal) {
  // After a failover, a connection still open to the old primary (now a standby) is refused
  // writes with read_only_sql_transaction: nothing was written, so the caller retries.
  ScratchDatabase db;
  auto c = Connection::Open(db.conninfo());
  ASSERT_TRUE(c.ok());
  ASSERT_TRUE(c->Execute("BEGIN READ ONLY").ok());
  auto st = c->Execute("CREATE TABLE must_not_exist (x int)");
  EXPECT_EQ(st.code(), common::StatusCode::kUnavailable) << st.ToString();
  EXPECT_NE(st.message().find("25006"), std::string::npos) << st.ToString();
  ASSERT_TRUE(c->Execute("ROLLBACK").ok());
}

// A loopback port whose connections the kernel accepts and nobody answers: a server whose
// processes are stopped, as libpq sees it.
struct SilentServer {
  int fd = -1, port = 0;
  SilentServer() {
    fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    if (bind(fd, reinterpret_cast<sockaddr*>(&a), len) != 0 || listen(fd, 16) != 0 ||
        getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0)
      return;
    port = ntohs(a.sin_port);
  }
  ~SilentServer() { close(fd); }
  std::string ConnInfo() const {
    return "host=127.0.0.1 port=" + std::to_string(port) + " dbname=x user=x";
  }
};

double SecondsToOpen(const std::string& conninfo, int default_timeout_s, common::Status* st) {
  const auto t0 = std::chrono::steady_clock::now();
  auto c = Connection::Open(conninfo, default_timeout_s);
  *st = c.status();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

TEST(Connection, AConnectionAttemptToAHungServerEndsAfterTheDefaultTimeout) {
  SilentServer silent;
  ASSERT_GT(silent.port, 0);
  common::Status st;
  const double waited = SecondsToOpen(silent.ConnInfo(), 2, &st);
  EXPECT_EQ(st.code(), common::StatusCode::kUnavailable) << st.ToString();
  EXPECT_GE(waited, 1.8);
  EXPECT_LT(waited, 3.9);
}

TEST(Connection, AConnectTimeoutInTheConnectionStringWinsOverTheDefault) {
  SilentServer silent;
  ASSERT_GT(silent.port, 0);
  common::Status st;
  const double waited = SecondsToOpen(silent.ConnInfo() + " connect_timeout=4", 2, &st);
  EXPECT_EQ(st.code(), common::StatusCode::kUnavailable) << st.ToString();
  EXPECT_GE(waited, 3.8);
  EXPECT_LT(waited, 6.0);
  // A real database opens as before, its connection string expanded around the default.
  ScratchDatabase db;
  auto c = Connection::Open(db.conninfo(), 2);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_TRUE(c->Query("SELECT 1").ok());
}

}  // namespace
}  // namespace navmark::server::store
