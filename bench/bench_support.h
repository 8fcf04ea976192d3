// Shared by the benchmarks: a throw-away embedded PostGIS, statistics and a machine line.
#pragma once

#include <chrono>
#include <climits>
#include <memory>
#include <string>
#include <vector>

#include "common/tiles.h"
#include "server/embedded/cluster.h"
#include "server/store/landmark_writer.h"

namespace navmark::bench {

// An embedded cluster in a temporary folder, stopped and removed on destruction.
class ThrowawayPostgis {
 public:
  ThrowawayPostgis();
  ~ThrowawayPostgis();
  static constexpr int kAllMigrations = INT_MAX;
  // Creates (or recreates) a database migrated up to `up_to_version` (all by default) and
  // returns its connection string.
  std::string FreshDatabase(const std::string& name, int up_to_version = kAllMigrations);
  // Starts a streaming hot standby of this cluster (the embedded tooling's, in this folder) and
  // returns the connection string of `database` on it. Stopped with the cluster.
  std::string StartReplica(const std::string& database);

  // Stops the clusters and removes the folder; also run by Check() before a failing bench
  // exits, which skips destructors and would leave the clusters running.
  void TearDown();

 private:
  std::string dir_;
  std::unique_ptr<server::embedded::Cluster> cluster_;
  std::unique_ptr<server::embedded::Cluster> replica_;
};

// A temporary folder, removed on destruction.
class TempFolder {
 public:
  TempFolder();
  ~TempFolder();
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Inserts a placeholder reference source with id `id`, for landmarks written without ingest.
void InsertSyntheticSource(server::store::Connection& conn, int id);

// Writes nx x ny base tiles (zoom 15, from `origin` east- and southwards) of `per_tile` random
// BRISK landmarks each through LandmarkWriter, in one transaction, as source `source_id`
// (created here). Returns the write report.
server::store::WriteReport WriteSyntheticLandmarks(server::store::Connection& conn,
                                                   const common::TileId& origin, int nx, int ny,
                                                   int64_t per_tile,
                                                   const server::store::WriterOptions& options = {},
                                                   int source_id = 1);

double Percentile(std::vector<double> v, double p);  // p in [0, 100]
double Median(std::vector<double> v);
std::string MachineLine();  // "cpu: ..., 2 cores, 24 GB"
int64_t RssBytes();         // this process's resident set now (/proc/self/status VmRSS)

// Dies with a message when `s` is not OK (benchmarks have no one to return an error to).
void Check(const common::Status& s, const std::string& what);

}  // namespace navmark::bench
