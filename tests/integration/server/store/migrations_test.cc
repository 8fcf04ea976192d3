#include "server/store/migrations.h"

#include <gtest/gtest.h>

#include "support/postgis_env.h"

namespace navmark::server::store {
namespace {
using testing::ScratchDatabase;

TEST(Migrations, AppliesEachOnceInOrder) {
  ScratchDatabase db(/*migrated=*/false);
  const auto& all = BuiltinMigrations();
  ASSERT_FALSE(all.empty());
  auto first = ApplyMigrations(db.conn(), all);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  EXPECT_EQ(first->applied, static_cast<int>(all.size()));
  EXPECT_EQ(first->schema_version, all.back().version);
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM schema_migrations"), std::to_string(all.size()));
  EXPECT_EQ(db.Scalar("SELECT extname FROM pg_extension WHERE extname = 'postgis'"), "postgis");
  auto second = ApplyMigrations(db.conn(), all);
  ASSERT_TRUE(second.ok());
  EXPECT_EQ(second->applied, 0);
  EXPECT_EQ(second->already_applied, static_cast<int>(all.size()));
}

TEST(Migrations, RefusesAChangedAppliedMigration) {
  ScratchDatabase db(false);
  std::vector<Migration> all = BuiltinMigrations();
  ASSERT_TRUE(ApplyMigrations(db.conn(), all).ok());
  all[0].sql += "\n-- edited after the fact\n";
  all.push_back({9000, "9000_later.sql", "CREATE TABLE must_not_exist (x int);"});
  auto r = ApplyMigrations(db.conn(), all);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), common::StatusCode::kFailedPrecondition);
  EXPECT_NE(r.status().message().find("was changed after it was applied"), std::string::npos);
  EXPECT_NE(r.status().message().find(all[0].name), std::string::npos);
  // Nothing later ran.
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM pg_tables WHERE tablename = 'must_not_exist'"), "0");
}

TEST(Migrations, AFailingMigrationRollsBackEntirely) {
  ScratchDatabase db(false);
  std::vector<Migration> all = BuiltinMigrations();
  all.push_back({9001, "9001_broken.sql",
                 "CREATE TABLE half_done (x int); INSERT INTO no_such_table VALUES (1);"});
  auto r = ApplyMigrations(db.conn(), all);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("9001_broken.sql"), std::string::npos);
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM pg_tables WHERE tablename = 'half_done'"), "0");
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM schema_migrations WHERE version = 9001"), "0");
  // The good ones before it stay applied.
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM schema_migrations"),
            std::to_string(BuiltinMigrations().size()));
}

TEST(Migrations, RefusesADatabaseFromANewerBinary) {
  ScratchDatabase db(false);
  std::vector<Migration> newer = BuiltinMigrations();
  newer.push_back({9002, "9002_future.sql", "SELECT 1;"});
  ASSERT_TRUE(ApplyMigrations(db.conn(), newer).ok());
  auto r = ApplyMigrations(db.conn(), BuiltinMigrations());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("newer NavMark"), std::string::npos);
}

TEST(Migrations, RefusesDuplicateVersions) {
  ScratchDatabase db(false);
  std::vector<Migration> all = BuiltinMigrations();
  all.push_back({all[0].version, "0001_again.sql", "SELECT 1;"});
  auto r = ApplyMigrations(db.conn(), all);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("share version"), std::string::npos);
  EXPECT_EQ(db.Scalar("SELECT count(*) FROM pg_tables WHERE tablename = 'landmarks'"), "0");
}

}  // namespace
}  // namespace navmark::server::store
