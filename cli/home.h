// Where the CLI keeps its embedded cluster and how it finds the database.
#pragma once

#include <filesystem>
#include <string>

#include "common/status.h"
#include "server/embedded/cluster.h"
#include "server/embedded/ha_cluster.h"

namespace navmark::cli {

// NAVMARK_HOME; else <checkout>/.navmark when the program runs from <checkout>/build*/bin;
// else ~/.local/share/navmark.
std::filesystem::path DefaultHome();

common::StatusOr<server::embedded::Cluster> LocateCluster(const std::string& home);

// The read replica `name` of the embedded cluster: a hot standby in <home>/replicas/<name>, with
// its own socket, following the embedded primary. Empty `name`: the primary itself.
common::StatusOr<server::embedded::Cluster> LocateCluster(const std::string& home,
                                                          const std::string& replica_name);

// The highly available cluster in <home>/ha (Patroni + etcd); `nodes` is used when it is made.
common::StatusOr<server::embedded::HaCluster> LocateHaCluster(const std::string& home,
                                                              int nodes = 3);

// The connection string to use: --db if given, else the running embedded cluster's, else the
// highly available cluster's (its writable node, whichever it is) when it runs.
common::StatusOr<std::string> ResolveDatabase(const std::string& db_flag, const std::string& home);

}  // namespace navmark::cli
