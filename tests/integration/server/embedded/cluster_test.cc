#include "server/embedded/cluster.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "server/store/connection.h"
#include "support/test_files.h"

namespace navmark::server::embedded {
namespace {
namespace fs = std::filesystem;

TEST(Cluster, StartsStopsAndKeepsItsData) {
  testing::TempDir dir;
  testing::LetTheClusterAccountEnter(dir.path());
  ClusterOptions o;
  o.root = fs::path(dir.path()) / "db";
  auto c = Cluster::Locate(o);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_FALSE(*c->IsRunning());
  store::MigrationReport rep;
  ASSERT_TRUE(c->Start(&rep).ok());
  EXPECT_GT(rep.applied, 0);
  EXPECT_TRUE(*c->IsRunning());
  {
    auto conn = store::Connection::Open(c->ConnInfo());
    ASSERT_TRUE(conn.ok()) << conn.status().ToString();
    auto v = conn->Query("SELECT postgis_lib_version()");
    ASSERT_TRUE(v.ok()) << v.status().ToString();
    EXPECT_EQ(v->Text(0, 0).substr(0, 1), "3");
    ASSERT_TRUE(conn->Execute("CREATE TABLE kept (x int); INSERT INTO kept VALUES (42)").ok());
    // No TCP listener: the cluster is reachable through its private socket only.
    auto listen = conn->Query("SHOW listen_addresses");
    ASSERT_TRUE(listen.ok());
    EXPECT_EQ(listen->Text(0, 0), "");
  }
  // Starting again is harmless and applies nothing.
  ASSERT_TRUE(c->Start(&rep).ok());
  EXPECT_EQ(rep.applied, 0);
  ASSERT_TRUE(c->Stop().ok());
  EXPECT_FALSE(*c->IsRunning());
  EXPECT_FALSE(store::Connection::Open(c->ConnInfo()).ok());
  ASSERT_TRUE(c->Stop().ok());  // stopping a stopped cluster is fine
  ASSERT_TRUE(c->Start().ok());
  auto conn = store::Connection::Open(c->ConnInfo());
  ASSERT_TRUE(conn.ok());
  auto kept = conn->Query("SELECT x FROM kept");
  ASSERT_TRUE(kept.ok());
  EXPECT_EQ(kept->Text(0, 0), "42");
  ASSERT_TRUE(c->Stop().ok());
}

// Polls `sql` on `conninfo` until it returns `want` (replication is asynchronous).
bool Eventually(const std::string& conninfo, const std::string& sql, const std::string& want) {
  for (int i = 0; i < 200; ++i) {
    auto conn = store::Connection::Open(conninfo);
    if (conn.ok()) {
      auto r = conn->Query(sql);
      if (r.ok() && r->rows() == 1 && r->Text(0, 0) == want) return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

TEST(Cluster, AReplicaFollowsItsPrimaryRefusesWritesAndCatchesUpAfterARestart) {
  testing::TempDir dir;
  testing::LetTheClusterAccountEnter(dir.path());
  ClusterOptions po;
  po.root = fs::path(dir.path()) / "primary";
  auto primary = Cluster::Locate(po);
  ASSERT_TRUE(primary.ok()) << primary.status().ToString();
  ASSERT_TRUE(primary->Start().ok());
  auto pconn = store::Connection::Open(primary->ConnInfo());
  ASSERT_TRUE(pconn.ok());
  ASSERT_TRUE(pconn->Execute("CREATE TABLE t (x int); INSERT INTO t VALUES (1)").ok());

  ClusterOptions ro;
  ro.root = fs::path(dir.path()) / "replica";
  ro.primary_conninfo = primary->ConnInfo();
  auto replica = Cluster::Locate(ro);
  ASSERT_TRUE(replica.ok());
  EXPECT_TRUE(replica->is_replica());
  const auto st = replica->Start();
  ASSERT_TRUE(st.ok()) << st.ToString();
  EXPECT_NE(replica->ConnInfo(), primary->ConnInfo()) << "its own socket";
  EXPECT_FALSE(fs::exists(replica->root() / "data.partial"));
  {
    auto rconn = store::Connection::Open(replica->ConnInfo());
    ASSERT_TRUE(rconn.ok()) << rconn.status().ToString();
    EXPECT_EQ(rconn->Query("SELECT pg_is_in_recovery()")->Text(0, 0), "t");
    EXPECT_EQ(rconn->Query("SELECT count(*) FROM t")->Text(0, 0), "1") << "the base backup";
    EXPECT_EQ(rconn->Query("SELECT max(version) FROM schema_migrations")->Text(0, 0),
              pconn->Query("SELECT max(version) FROM schema_migrations")->Text(0, 0))
        << "the primary's schema, by replication";
    const auto write = rconn->Execute("INSERT INTO t VALUES (99)");
    ASSERT_FALSE(write.ok()) << "a standby must refuse writes";
    EXPECT_NE(write.message().find("read-only"), std::string::npos) << write.message();
  }
  // A write on the primary streams to the replica.
  ASSERT_TRUE(pconn->Execute("INSERT INTO t VALUES (2)").ok());
  EXPECT_TRUE(Eventually(replica->ConnInfo(), "SELECT count(*) FROM t", "2"));
  ASSERT_TRUE(replica->Start().ok()) << "starting a running replica is harmless";

  // Stopped, it misses writes; started again, it catches up from where it was.
  ASSERT_TRUE(replica->Stop().ok());
  ASSERT_TRUE(pconn->Execute("INSERT INTO t SELECT generate_series(3, 1000)").ok());
  ASSERT_TRUE(replica->Start().ok());
  EXPECT_TRUE(Eventually(replica->ConnInfo(), "SELECT count(*) FROM t", "1000"));
  ASSERT_TRUE(replica->Stop().ok());

  // A replica of nothing: refused with what to check, and no half-copied folder left.
  ClusterOptions orphan;
  orphan.root = fs::path(dir.path()) / "orphan";
  orphan.primary_conninfo = "host=" + (fs::path(dir.path()) / "nowhere").string() + " port=5432";
  auto o = Cluster::Locate(orphan);
  ASSERT_TRUE(o.ok());
  const auto refused = o->Start();
  EXPECT_EQ(refused.code(), common::StatusCode::kUnavailable) << refused.ToString();
  EXPECT_NE(refused.message().find("start the primary first"), std::string::npos);
  EXPECT_FALSE(fs::exists(o->data_dir()));
  EXPECT_FALSE(fs::exists(o->root() / "data.partial"));
  ASSERT_TRUE(primary->Stop().ok());
}

}  // namespace
}  // namespace navmark::server::embedded
