// Queries about tiles that are not landmark reads: a tile's version (what its etag is made
// of) and which tile boxes a polygon touches (PostGIS decides).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/tiles.h"
#include "server/store/connection.h"

namespace navmark::server::store {

// The version of the base tiles in `range` (packed ids): the sum of their versions and how
// many have one. Any change to a landmark of the range changes it.
struct TileVersion {
  int64_t sum = 0, tiles = 0;
};
common::StatusOr<TileVersion> VersionOfTiles(Connection& conn, const common::TileIdRange& range);

// Indices (ascending) of the `boxes` (degrees) that the polygon `wkt` (WGS-84) intersects.
// INVALID_ARGUMENT when the polygon is not valid (a self-intersecting ring).
common::StatusOr<std::vector<int>> BoxesTouchingPolygon(
    Connection& conn, const std::string& wkt, const std::vector<common::LonLatBox>& boxes);

}  // namespace navmark::server::store
