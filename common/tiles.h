// Spherical Mercator XYZ tiles (dissertation §2.2, eq. 2-3; y counted down from the north edge,
// as web maps do) and their packing into one 64-bit id.
//
// Packed id: a sentinel bit 1 << 2z followed by the Morton interleave of x (even bits) and
// y (odd bits), i.e. the quadkey with a leading 1. Every descendant of a tile at a finer zoom
// Z has an id in [id << 2(Z-z), (id + 1) << 2(Z-z)), so "all landmarks of a coarser tile" is
// one range on the base-zoom id column.
#pragma once

#include <cstdint>
#include <string>
#include <utility>

#include "common/status.h"

namespace navmark::common {

inline constexpr int kMaxTileZoom = 30;
// Latitude where the Mercator square ends: atan(sinh(pi)).
inline constexpr double kMaxMercatorLatitudeDeg = 85.05112877980659;

struct TileId {
  int z = 0;
  uint32_t x = 0;
  uint32_t y = 0;
  friend bool operator==(const TileId&, const TileId&) = default;
};

// Geographic bounds of a tile in degrees (west, south, east, north).
struct LonLatBox {
  double min_lon = 0, min_lat = 0, max_lon = 0, max_lat = 0;
};

// A half-open range of packed ids.
struct TileIdRange {
  uint64_t first = 0;
  uint64_t end = 0;  // exclusive
};

// Checks z in [0, 30] and x, y in [0, 2^z).
Status ValidateTile(const TileId& tile);

// Checks a point in degrees: finite, longitude in [-180, 180], latitude within the Spherical
// Mercator limit (tiles end there). `what` names the point in the message ("corridor point 3").
Status ValidateLonLat(double lon, double lat, const std::string& what);

// Tile containing (lon, lat) in degrees at zoom z: eq. 2 and 3. Fails for non-finite input,
// |lat| beyond the Mercator limit, or a zoom out of range. Longitude 180 maps to the last column.
StatusOr<TileId> TileForLonLat(double lon_deg, double lat_deg, int z);

LonLatBox TileBounds(const TileId& tile);
// Eq. 2 and 3 before the floor: (x, y) in tile units at zoom z, for drawing maps. The point
// must be valid (ValidateLonLat).
std::pair<double, double> TileCoordinates(double lon_deg, double lat_deg, int z);

uint64_t PackTileId(const TileId& tile);
StatusOr<TileId> UnpackTileId(uint64_t id);

// Bing-style quadkey: one digit 0-3 per zoom level ("" for z = 0).
std::string QuadKey(const TileId& tile);
StatusOr<TileId> TileFromQuadKey(const std::string& quadkey);

// The ancestor of `tile` at zoom `z` (z <= tile.z).
TileId ParentTile(const TileId& tile, int z);
// The packed ids at zoom `z` (z >= tile.z) of all descendants of `tile`.
TileIdRange DescendantRange(const TileId& tile, int z);

std::string ToString(const TileId& tile);  // "z/x/y"

}  // namespace navmark::common
