// Which tiles a mission needs, and fetching them ahead of the flight: a bounding box, or a
// flight corridor (a polyline and a width), at one zoom.
#pragma once

#include <functional>
#include <utility>
#include <vector>

#include "client/tile_client.h"

namespace navmark::client {

using LonLat = std::pair<double, double>;  // degrees

// Tiles at zoom z intersecting a box (west, south, east, north in degrees).
common::StatusOr<std::vector<common::TileId>> TilesInBox(const common::LonLatBox& box, int z);

// Tiles at zoom z within `width_m / 2` of a polyline: every tile whose area comes that close
// to some segment (conservative by half a tile diagonal, never missing one).
common::StatusOr<std::vector<common::TileId>> TilesAlongCorridor(const std::vector<LonLat>& line,
                                                                 double width_m, int z);

struct PreloadReport {
  int64_t tiles = 0, fetched = 0, not_modified = 0, from_cache = 0, failed = 0;
  int64_t landmarks = 0, wire_bytes = 0, cache_bytes = 0;
  double seconds = 0;
  std::vector<std::string> errors;  // the first few failures
};

// Fetches every tile with FetchPolicy::kRevalidate: rerunning after a broken link skips what is
// current and resumes where it stopped. `progress(done, total)` after each tile.
PreloadReport Preload(TileClient& client, const std::vector<common::TileId>& tiles,
                      const v1::TileQuery& query,
                      const std::function<void(int64_t, int64_t)>& progress = {});

}  // namespace navmark::client
