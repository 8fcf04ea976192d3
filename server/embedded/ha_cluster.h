// A highly available PostGIS in a folder: a primary and hot standbys managed by Patroni, with
// etcd holding the leader key, so that a dead or hung primary is replaced by a standby without
// a person (Patroni promotes the synchronous standby; the old primary rejoins with pg_rewind).
// Every node listens on a private unix socket (for NavMark) and on a loopback TCP port (for
// replication between the nodes, with passwords); nothing listens beyond the machine.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "server/embedded/process.h"
#include "server/store/migrations.h"

namespace navmark::server::embedded {

struct HaClusterOptions {
  std::filesystem::path root;  // etcd/, node1..N/, state, secrets
  int nodes = 3;               // used when the cluster is made; later its state file says
  std::string database = "navmark";
  std::string pg_bin_dir;  // empty: as the embedded cluster (NAVMARK_PG_BINDIR, newest installed)
  // Patroni's timing (seconds): the leader key lives `ttl` unless renewed every `loop_wait`;
  // `retry_timeout` bounds a DCS or PostgreSQL call before the leader demotes itself. A dead
  // primary is replaced in about loop_wait + promotion; a hung one in about ttl. Why not a
  // shorter ttl: a new leader's first loops wait on the frozen node's REST API (each call to a
  // hung machine times out), and with ttl 10 its key lapsed in one such stall, the old primary
  // could take the key (free again) when it woke, without the leader race's check of who has
  // the most WAL, and the new leader's writes would be rewound away. 15 s leaves room.
  int ttl_s = 15;
  int loop_wait_s = 1;
  int retry_timeout_s = 5;
  // etcd and Patroni end when the process that started them does (a test's cluster); otherwise
  // they run on after `navmark db start --ha` returns.
  bool end_with_caller = false;
};

// What one node is doing now.
struct HaMember {
  std::string name;           // node1, node2, ...
  std::string role;           // "primary", "standby", or "down"
  pid_t patroni_pid = -1;     // -1 when Patroni does not run
  pid_t postmaster_pid = -1;  // -1 when PostgreSQL does not run
  int timeline = 0;           // PostgreSQL's timeline (grows by one per promotion); 0 when down
};

class HaCluster {
 public:
  // Resolves paths and checks that etcd, Patroni and PostgreSQL are installed. Creates nothing.
  static common::StatusOr<HaCluster> Locate(const HaClusterOptions& options);

  // Makes the cluster on first use (ports picked, passwords made, Patroni bootstraps the first
  // primary and copies the standbys), starts whatever of etcd and the nodes is not running,
  // waits for a primary and for every standby to stream from it, creates the database and
  // applies migrations. Safe to call when running.
  common::Status Start(store::MigrationReport* report = nullptr);
  // Stops the nodes (standbys first) and etcd; the data is kept.
  common::Status Stop();
  // Whether the cluster has been made in this folder.
  bool Exists() const;

  // The libpq connection string of the writable node: every node's socket, and libpq picks the
  // one that takes writes (target_session_attrs=read-write), whichever it is after a failover.
  std::string ConnInfo() const;
  // One node's socket, for reading tiles from a standby (target_session_attrs=standby: a node
  // that was promoted is not taken for a replica).
  std::string StandbyConnInfo(int node) const;
  // One node's socket, whatever its role (tests, psql).
  std::string NodeConnInfo(int node, const std::string& database) const;

  int nodes() const { return nodes_; }
  const std::filesystem::path& root() const { return root_; }
  std::filesystem::path node_dir(int node) const;
  std::filesystem::path patroni_log(int node) const { return node_dir(node) / "patroni.log"; }
  int etcd_port() const { return etcd_client_port_; }
  // Tests: node k (0-based) reaches etcd on ports[k] instead of etcd's own port (a proxy that
  // can cut that node off). Takes effect when the node's Patroni is next started.
  void RouteNodesToEtcd(std::vector<int> ports) { etcd_port_for_node_ = std::move(ports); }

  // Every node's role, from PostgreSQL itself (pg_is_in_recovery) and the processes' pids.
  std::vector<HaMember> Members() const;
  // The node that takes writes now, if exactly one does.
  std::optional<int> Primary() const;
  // Waits until one node is primary, `standbys` others stream from it and (standbys > 0)
  // Patroni has named one of them synchronous, the only kind it promotes.
  common::Status WaitForPrimary(int standbys, double timeout_s) const;

 private:
  HaCluster() = default;
  common::Status LoadOrMakeState();
  common::Status StartEtcd();
  common::Status StartNode(int node);
  common::Status WriteNodeConfig(int node) const;
  common::Status Migrate(int primary, store::MigrationReport* report) const;
  std::filesystem::path SocketDir(int node) const;
  std::string LastLogLines() const;

  HaClusterOptions options_;
  std::filesystem::path root_;
  std::optional<UserId> run_as_;
  int nodes_ = 0;
  int etcd_client_port_ = 0, etcd_peer_port_ = 0;
  std::vector<int> pg_ports_, rest_ports_;
  std::string superuser_password_, replication_password_;
  std::string etcd_bin_, patroni_bin_;
  std::vector<int> etcd_port_for_node_;
};

}  // namespace navmark::server::embedded
