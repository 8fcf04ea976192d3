// An embedded PostgreSQL + PostGIS cluster in a folder (initdb, pg_ctl, a private unix
// socket), so NavMark runs on a fresh machine with no database administrator. As root it runs
// the server as the `postgres` account, which PostgreSQL requires.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "server/embedded/process.h"
#include "server/store/migrations.h"

namespace navmark::server::embedded {

struct ClusterOptions {
  std::filesystem::path root;  // holds data/, run/ (socket) and postgres.log
  std::string database = "navmark";
  int port = 5432;         // names the unix socket; no TCP listener is opened
  std::string pg_bin_dir;  // empty: NAVMARK_PG_BINDIR, else the newest /usr/lib/postgresql/*/bin
  // Non-empty: this cluster is a hot standby (read replica) of the primary this libpq
  // connection string reaches, by PostgreSQL's streaming replication. It is created with
  // pg_basebackup and follows the primary's WAL; migrations are the primary's, never its own.
  std::string primary_conninfo;
};

class Cluster {
 public:
  // Resolves paths and checks that the PostgreSQL binaries exist. Creates nothing.
  static common::StatusOr<Cluster> Locate(const ClusterOptions& options);

  // initdb on first use, start the server if it is not running, create the database and apply
  // migrations. Safe to call when already running. A replica is instead copied from its
  // primary on first use (pg_basebackup), started, and checked to be in recovery.
  common::Status Start(store::MigrationReport* report = nullptr);
  // Fast shutdown; waits until the server has exited. A stopped cluster is not an error.
  common::Status Stop();
  common::StatusOr<bool> IsRunning() const;

  // libpq connection string for the database (psql accepts it).
  std::string ConnInfo() const { return ConnInfoFor(options_.database); }
  std::string ConnInfoFor(const std::string& database) const;
  const std::filesystem::path& root() const { return root_; }
  std::filesystem::path data_dir() const { return root_ / "data"; }
  std::filesystem::path log_file() const { return root_ / "postgres.log"; }
  bool is_replica() const { return !options_.primary_conninfo.empty(); }

 private:
  Cluster() = default;
  common::Status InitDb();
  common::Status CopyFromPrimary();
  common::Status PrepareRoot();
  common::Status WriteConfig(bool include_from_main);
  common::StatusOr<ProcessResult> Run(const std::vector<std::string>& args) const;
  std::string Bin(const std::string& program) const { return options_.pg_bin_dir + "/" + program; }

  ClusterOptions options_;
  std::filesystem::path root_;
  std::filesystem::path socket_dir_;
  std::optional<UserId> run_as_;  // set when running as root
};

}  // namespace navmark::server::embedded
