// Test inputs that need no GDAL: a deterministic texture rich in corners and blobs, and a
// temporary directory. The aircraft-side tests use these alone (support/raster_fixtures.h adds
// GeoTIFFs for the ground side).
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace navmark::testing {

// Deterministic 8-bit texture: multi-scale smoothed noise plus random shapes.
cv::Mat MakeTexture(int width, int height, uint64_t seed);

// A fresh temporary directory, removed by the destructor.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  std::string Path(const std::string& name) const { return dir_ + "/" + name; }
  const std::string& path() const { return dir_; }

 private:
  std::string dir_;
};

// Lets every account enter (not list) `dir`: a cluster started by root runs as the 'postgres'
// account (server/embedded), which must reach its data folder inside a test's folder.
void LetTheClusterAccountEnter(const std::string& dir);

// A loopback TCP port free at the time of asking, for a server process a test starts.
int FreePort();

// Starts argv[0] (an absolute path) with posix_spawn, its stderr to `stderr_path` if given; the
// pid, or -1 with the reason on stderr. Not fork(): in a process with threads, the child of a
// fork runs libraries' fork handlers and can deadlock on a lock another thread held (seen under
// ASan, libproj's handler on the allocator's lock).
pid_t SpawnProcess(const std::vector<std::string>& argv, const std::string& stderr_path = "");

// A PostgreSQL cluster's postmaster (from `data_dir`/postmaster.pid) and every process whose
// parent it is; empty when it does not run.
std::vector<pid_t> ClusterProcesses(const std::string& data_dir);

// SIGKILLs a PostgreSQL cluster whole (its postmaster, from `data_dir`/postmaster.pid, and every
// process whose parent it is) at once, and waits until none of it is left.
void KillCluster(const std::string& data_dir);

}  // namespace navmark::testing
