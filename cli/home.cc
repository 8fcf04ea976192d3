#include "cli/home.h"

#include <unistd.h>

namespace navmark::cli {
namespace fs = std::filesystem;

fs::path DefaultHome() {
  if (const char* env = std::getenv("NAVMARK_HOME"); env && *env) return fs::path(env);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path checkout = exe.parent_path().parent_path().parent_path();
    if (exe.parent_path().filename() == "bin" && fs::exists(checkout / "CMakeLists.txt") &&
        fs::exists(checkout / "migrations")) {
      return checkout / ".navmark";
    }
  }
  const char* home = std::getenv("HOME");
  return fs::path(home ? home : "/tmp") / ".local" / "share" / "navmark";
}

common::StatusOr<server::embedded::Cluster> LocateCluster(const std::string& home) {
  server::embedded::ClusterOptions o;
  o.root = (home.empty() ? DefaultHome() : fs::path(home)) / "db";
  return server::embedded::Cluster::Locate(o);
}

common::StatusOr<server::embedded::Cluster> LocateCluster(const std::string& home,
                                                          const std::string& replica_name) {
  if (replica_name.empty()) return LocateCluster(home);
  const bool valid =
      replica_name.size() <= 32 && replica_name.find_first_not_of(
                                       "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                       "0123456789_-") == std::string::npos;
  if (!valid) {
    return common::InvalidArgument("a replica's name is 1-32 letters, digits, '_' or '-' (got '" +
                                   replica_name.substr(0, 40) + "')");
  }
  NAVMARK_ASSIGN_OR_RETURN(auto primary, LocateCluster(home));
  server::embedded::ClusterOptions o;
  o.root = primary.root().parent_path() / "replicas" / replica_name;
  o.primary_conninfo = primary.ConnInfo();
  return server::embedded::Cluster::Locate(o);
}

common::StatusOr<server::embedded::HaCluster> LocateHaCluster(const std::string& home, int nodes) {
  server::embedded::HaClusterOptions o;
  o.root = (home.empty() ? DefaultHome() : fs::path(home)) / "ha";
  o.nodes = nodes;
  return server::embedded::HaCluster::Locate(o);
}

common::StatusOr<std::string> ResolveDatabase(const std::string& db_flag, const std::string& home) {
  if (!db_flag.empty()) return db_flag;
  NAVMARK_ASSIGN_OR_RETURN(auto cluster, LocateCluster(home));
  NAVMARK_ASSIGN_OR_RETURN(bool running, cluster.IsRunning());
  if (!running) {
    if (auto ha = LocateHaCluster(home); ha.ok() && ha->Exists() && ha->Primary()) {
      return ha->ConnInfo();
    }
    return common::FailedPrecondition(
        "the embedded database (" + cluster.root().string() +
        ") is not running: start it with `navmark db start` (or `navmark db start --ha 3`), or "
        "pass --db with the connection string of a PostGIS");
  }
  return cluster.ConnInfo();
}

}  // namespace navmark::cli
