#include "server/embedded/cluster.h"

#include <sys/stat.h>
#include <unistd.h>

#include <fstream>

#include "common/log.h"
#include "server/embedded/account.h"
#include "server/store/connection.h"

namespace navmark::server::embedded {
namespace fs = std::filesystem;
using common::Status;
using common::StatusOr;

StatusOr<Cluster> Cluster::Locate(const ClusterOptions& options) {
  Cluster c;
  c.options_ = options;
  if (c.options_.pg_bin_dir.empty()) c.options_.pg_bin_dir = FindPgBinDir();
  if (c.options_.pg_bin_dir.empty() || !fs::exists(c.Bin("initdb")) ||
      !fs::exists(c.Bin("pg_ctl"))) {
    return common::FailedPrecondition(
        "PostgreSQL server programs (initdb, pg_ctl) were not found under /usr/lib/postgresql: "
        "run scripts/setup.sh to install postgresql-15 and postgresql-15-postgis-3, or set "
        "NAVMARK_PG_BINDIR");
  }
  NAVMARK_ASSIGN_OR_RETURN(auto place, PlaceForServerAccount(options.root));
  c.root_ = place.root;
  c.run_as_ = place.run_as;
  c.socket_dir_ = SocketFolderFor(c.root_ / "run");
  return c;
}

std::string Cluster::ConnInfoFor(const std::string& database) const {
  return "host=" + QuoteConnValue(socket_dir_.string()) + " port=" + std::to_string(options_.port) +
         " dbname=" + QuoteConnValue(database) + " user=navmark";
}

StatusOr<ProcessResult> Cluster::Run(const std::vector<std::string>& args) const {
  return RunProcess(args, run_as_, root_.string());
}

StatusOr<bool> Cluster::IsRunning() const {
  if (!fs::exists(data_dir() / "PG_VERSION")) return false;
  NAVMARK_ASSIGN_OR_RETURN(auto r, Run({Bin("pg_ctl"), "status", "-D", data_dir().string()}));
  return r.exit_code == 0;
}

Status Cluster::PrepareRoot() {
  std::error_code ec;
  fs::create_directories(root_, ec);
  if (ec) return common::Internal("cannot create " + root_.string() + ": " + ec.message());
  fs::create_directories(socket_dir_, ec);
  if (ec) return common::Internal("cannot create " + socket_dir_.string() + ": " + ec.message());
  fs::permissions(root_, fs::perms::owner_all, ec);
  if (run_as_) {
    NAVMARK_RETURN_IF_ERROR(ChownTree(root_, *run_as_));
    NAVMARK_RETURN_IF_ERROR(ChownTree(socket_dir_, *run_as_));
  }
  return common::OkStatus();
}

// Private unix socket only: no TCP listener, nobody else on the machine can connect. A replica
// rewrites the copy of its primary's file: its socket and port are its own.
Status Cluster::WriteConfig(bool include_from_main) {
  std::ofstream conf(data_dir() / "navmark.conf", std::ios::trunc);
  conf << "listen_addresses = ''\n"
       << "unix_socket_directories = '" << socket_dir_.string() << "'\n"
       << "unix_socket_permissions = 0700\n"
       << "port = " << options_.port << "\n"
       << "shared_buffers = 256MB\n"
       << "work_mem = 64MB\n"
       << "maintenance_work_mem = 256MB\n"
       << "max_wal_size = 4GB\n"
       << "checkpoint_timeout = 15min\n"
       << "log_min_messages = warning\n";
  conf.close();
  bool main_ok = true;
  if (include_from_main) {
    std::ofstream main_conf(data_dir() / "postgresql.conf", std::ios::app);
    main_conf << "\ninclude_if_exists = 'navmark.conf'\n";
    main_conf.close();
    main_ok = bool(main_conf);
  }
  if (!conf || !main_ok) return common::Internal("cannot write the cluster configuration");
  if (run_as_) NAVMARK_RETURN_IF_ERROR(ChownTree(root_, *run_as_));
  return common::OkStatus();
}

Status Cluster::InitDb() {
  NAVMARK_RETURN_IF_ERROR(PrepareRoot());
  NAVMARK_ASSIGN_OR_RETURN(
      auto r, Run({Bin("initdb"), "-D", data_dir().string(), "-U", "navmark", "--auth=trust",
                   "--encoding=UTF8", "--locale=C", "--no-instructions"}));
  if (r.exit_code != 0) {
    return common::Internal("initdb failed (exit " + std::to_string(r.exit_code) + "):\n" +
                            r.output);
  }
  NAVMARK_RETURN_IF_ERROR(WriteConfig(/*include_from_main=*/true));
  common::log::Info("db.initialised", {{"data", data_dir().string()}});
  return common::OkStatus();
}

// A base backup of the primary, streaming the WAL it needs (-X stream), with standby.signal and
// primary_conninfo written (-R) so that it starts as a hot standby. Into a temporary folder
// renamed at the end: a copy cut short is never taken for a replica.
Status Cluster::CopyFromPrimary() {
  NAVMARK_RETURN_IF_ERROR(PrepareRoot());
  const fs::path partial = root_ / "data.partial";
  std::error_code ec;
  fs::remove_all(partial, ec);
  NAVMARK_ASSIGN_OR_RETURN(
      auto r, Run({Bin("pg_basebackup"), "-d", options_.primary_conninfo, "-D", partial.string(),
                   "-R", "-X", "stream", "-c", "fast", "--no-password"}));
  if (r.exit_code != 0) {
    fs::remove_all(partial, ec);
    return common::Unavailable(
        "cannot copy the primary for a replica (pg_basebackup exit " + std::to_string(r.exit_code) +
        "): " + r.output +
        "start the primary first (`navmark db start`); the replica copies it from " +
        options_.primary_conninfo);
  }
  fs::rename(partial, data_dir(), ec);
  if (ec) return common::Internal("cannot rename " + partial.string() + ": " + ec.message());
  NAVMARK_RETURN_IF_ERROR(WriteConfig(/*include_from_main=*/false));
  common::log::Info("db.replica_copied",
                    {{"data", data_dir().string()}, {"primary", options_.primary_conninfo}});
  return common::OkStatus();
}

Status Cluster::Start(store::MigrationReport* report) {
  if (!fs::exists(data_dir() / "PG_VERSION"))
    NAVMARK_RETURN_IF_ERROR(is_replica() ? CopyFromPrimary() : InitDb());
  NAVMARK_ASSIGN_OR_RETURN(bool running, IsRunning());
  if (!running) {
    std::error_code ec;
    fs::create_directories(socket_dir_, ec);
    if (run_as_) (void)ChownTree(socket_dir_, *run_as_);
    NAVMARK_ASSIGN_OR_RETURN(auto r, Run({Bin("pg_ctl"), "start", "-w", "-t", "60", "-D",
                                          data_dir().string(), "-l", log_file().string()}));
    if (r.exit_code != 0) {
      std::string tail;
      std::ifstream log(log_file());
      std::string line;
      std::vector<std::string> lines;
      while (std::getline(log, line)) lines.push_back(line);
      for (size_t i = lines.size() > 15 ? lines.size() - 15 : 0; i < lines.size(); ++i) {
        tail += lines[i] + "\n";
      }
      return common::Unavailable("PostgreSQL did not start (pg_ctl exit " +
                                 std::to_string(r.exit_code) + "): " + r.output +
                                 "\nlast lines of " + log_file().string() + ":\n" + tail);
    }
  }
  if (is_replica()) {
    // The primary's databases and schema arrive by replication; a standby cannot write. Asked
    // on `postgres`, which every cluster has: the primary need not hold options_.database.
    NAVMARK_ASSIGN_OR_RETURN(auto conn, store::Connection::Open(ConnInfoFor("postgres")));
    NAVMARK_ASSIGN_OR_RETURN(auto rec, conn.Query("SELECT pg_is_in_recovery()"));
    if (rec.Text(0, 0) != "t") {
      return common::FailedPrecondition(
          data_dir().string() +
          " was a replica but runs as a primary now (promoted?): start it without a primary");
    }
    if (report) *report = store::MigrationReport{};
    return common::OkStatus();
  }
  NAVMARK_ASSIGN_OR_RETURN(auto admin, store::Connection::Open(ConnInfoFor("postgres")));
  NAVMARK_ASSIGN_OR_RETURN(auto exists, admin.Query("SELECT 1 FROM pg_database WHERE datname = $1",
                                                    {options_.database}));
  if (exists.rows() == 0) {
    std::string ident = "\"" + options_.database + "\"";
    NAVMARK_RETURN_IF_ERROR(admin.Execute("CREATE DATABASE " + ident));
  }
  NAVMARK_ASSIGN_OR_RETURN(auto conn, store::Connection::Open(ConnInfo()));
  NAVMARK_ASSIGN_OR_RETURN(auto rep, store::ApplyMigrations(conn, store::BuiltinMigrations()));
  if (report) *report = rep;
  return common::OkStatus();
}

Status Cluster::Stop() {
  NAVMARK_ASSIGN_OR_RETURN(bool running, IsRunning());
  if (!running) return common::OkStatus();
  NAVMARK_ASSIGN_OR_RETURN(auto r, Run({Bin("pg_ctl"), "stop", "-w", "-t", "60", "-m", "fast", "-D",
                                        data_dir().string()}));
  if (r.exit_code != 0) return common::Internal("pg_ctl stop failed: " + r.output);
  return common::OkStatus();
}

}  // namespace navmark::server::embedded
