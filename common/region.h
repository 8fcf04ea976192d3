// Which tiles a region needs at one zoom: a bounding box, or a flight corridor (a polyline
// and a width). Shared by the server's region stream and the onboard preload.
#pragma once

#include <utility>
#include <vector>

#include "common/status.h"
#include "common/tiles.h"

namespace navmark::common {

using LonLat = std::pair<double, double>;  // degrees

// Tiles at zoom z intersecting a box (west, south, east, north in degrees). At most 1,000,000.
StatusOr<std::vector<TileId>> TilesInBox(const LonLatBox& box, int z);

// Tiles at zoom z within `width_m / 2` of a polyline: every tile whose area comes that close
// to some segment (conservative by half a tile diagonal, never missing one).
StatusOr<std::vector<TileId>> TilesAlongCorridor(const std::vector<LonLat>& line, double width_m,
                                                 int z);

}  // namespace navmark::common
