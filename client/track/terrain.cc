#include "client/track/terrain.h"

#include <cstdint>
#include <cstdlib>

namespace navmark::client::track {

std::optional<double> MeanLandmarkHeight(const std::vector<const v1::LandmarkColumns*>& tiles) {
  double sum = 0;
  int64_t n = 0;
  for (const v1::LandmarkColumns* t : tiles) {
    if (!t) continue;
    for (double h : t->height_m()) sum += h, ++n;
  }
  if (n == 0) return std::nullopt;
  return sum / double(n);
}

common::StatusOr<std::optional<double>> TerrainUnder(cache::CachedLandmarks& tiles,
                                                     const common::TileId& nadir, int max_ring) {
  const int64_t side = int64_t(1) << nadir.z;
  for (int ring = 0; ring <= max_ring; ++ring) {
    std::vector<const v1::LandmarkColumns*> around;
    for (int dx = -ring; dx <= ring; ++dx) {
      for (int dy = -ring; dy <= ring; ++dy) {
        if (std::max(std::abs(dx), std::abs(dy)) != ring) continue;
        const int64_t x = int64_t(nadir.x) + dx, y = int64_t(nadir.y) + dy;
        if (x < 0 || y < 0 || x >= side || y >= side) continue;
        NAVMARK_ASSIGN_OR_RETURN(const v1::LandmarkColumns* t,
                                 tiles.Tile({nadir.z, uint32_t(x), uint32_t(y)}));
        around.push_back(t);
      }
    }
    if (auto h = MeanLandmarkHeight(around)) return h;
  }
  return std::optional<double>();
}

}  // namespace navmark::client::track
