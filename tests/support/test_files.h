// Test inputs that need no GDAL: a deterministic texture rich in corners and blobs, and a
// temporary directory. The aircraft-side tests use these alone (support/raster_fixtures.h adds
// GeoTIFFs for the ground side).
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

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

// SIGKILLs a PostgreSQL cluster whole (its postmaster, from `data_dir`/postmaster.pid, and every
// process whose parent it is) at once, and waits until none of it is left.
void KillCluster(const std::string& data_dir);

}  // namespace navmark::testing
