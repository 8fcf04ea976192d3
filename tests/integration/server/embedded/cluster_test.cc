#include "server/embedded/cluster.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "server/store/connection.h"
#include "support/test_files.h"

namespace navmark::server::embedded {
namespace {
namespace fs = std::filesystem;

TEST(Cluster, StartsStopsAndKeepsItsData) {
  testing::TempDir dir;
  fs::permissions(dir.path(),
                  fs::perms::owner_all | fs::perms::others_exec | fs::perms::group_exec);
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

}  // namespace
}  // namespace navmark::server::embedded
