// Which tiles a region needs at one zoom: a bounding box, or a flight corridor (a polyline
// and a width). Shared by the server's region stream and the onboard preload.
#pragma once

#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include "common/status.h"
#include "common/tiles.h"

namespace navmark::common {

using LonLat = std::pair<double, double>;  // degrees

// Tiles at zoom z intersecting a box (west, south, east, north in degrees), in row order. A box
// of more than max_tiles is refused (RESOURCE_EXHAUSTED) before any tile is listed.
StatusOr<std::vector<TileId>> TilesInBox(const LonLatBox& box, int z,
                                         uint64_t max_tiles = 1'000'000);

// Bounds on the work of planning a region, checked before and during it, so that a request
// cannot keep a core busy after its caller has gone.
struct PlanLimits {
  uint64_t max_candidate_tiles = 4'000'000;  // tiles examined, over all the corridor's pieces
  std::function<bool()> cancelled;           // polled; true stops planning with CANCELLED
};

// Tiles at zoom z within `width_m / 2` of a polyline: every tile whose area comes that close
// to some segment (conservative by half a tile diagonal, never missing one), in row order
// (y, then x). Each segment is examined in pieces, so the work follows the corridor's area and
// not its bounding box's.
StatusOr<std::vector<TileId>> TilesAlongCorridor(const std::vector<LonLat>& line, double width_m,
                                                 int z, const PlanLimits& limits = {});

}  // namespace navmark::common
