#include "common/tiles.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace navmark::common {
namespace {

// Spreads the low 32 bits of v to the even bit positions of a 64-bit word.
uint64_t SpreadBits(uint64_t v) {
  v &= 0xffffffffULL;
  v = (v | (v << 16)) & 0x0000ffff0000ffffULL;
  v = (v | (v << 8)) & 0x00ff00ff00ff00ffULL;
  v = (v | (v << 4)) & 0x0f0f0f0f0f0f0f0fULL;
  v = (v | (v << 2)) & 0x3333333333333333ULL;
  v = (v | (v << 1)) & 0x5555555555555555ULL;
  return v;
}

uint32_t CompactBits(uint64_t v) {
  v &= 0x5555555555555555ULL;
  v = (v | (v >> 1)) & 0x3333333333333333ULL;
  v = (v | (v >> 2)) & 0x0f0f0f0f0f0f0f0fULL;
  v = (v | (v >> 4)) & 0x00ff00ff00ff00ffULL;
  v = (v | (v >> 8)) & 0x0000ffff0000ffffULL;
  v = (v | (v >> 16)) & 0x00000000ffffffffULL;
  return static_cast<uint32_t>(v);
}

}  // namespace

Status ValidateTile(const TileId& t) {
  if (t.z < 0 || t.z > kMaxTileZoom) {
    return InvalidArgument("tile zoom " + std::to_string(t.z) + " is out of range [0, " +
                           std::to_string(kMaxTileZoom) + "]");
  }
  const uint64_t n = 1ULL << t.z;
  if (t.x >= n || t.y >= n) {
    return InvalidArgument("tile " + ToString(t) + " does not exist: at zoom " +
                           std::to_string(t.z) + " x and y must be below " + std::to_string(n));
  }
  return OkStatus();
}

Status ValidateLonLat(double lon, double lat, const std::string& what) {
  if (!std::isfinite(lon) || !std::isfinite(lat)) {
    return InvalidArgument(what + " is not a pair of finite numbers (lon " + std::to_string(lon) +
                           ", lat " + std::to_string(lat) + ")");
  }
  if (lon < -180.0 || lon > 180.0) {
    return InvalidArgument(what + ": longitude " + std::to_string(lon) +
                           " is outside [-180, 180] degrees");
  }
  if (std::abs(lat) > kMaxMercatorLatitudeDeg) {
    return InvalidArgument(what + ": latitude " + std::to_string(lat) +
                           " is beyond the Spherical Mercator limit of +/-85.0511 degrees");
  }
  return OkStatus();
}

std::pair<double, double> TileCoordinates(double lon_deg, double lat_deg, int z) {
  constexpr double kPi = std::numbers::pi;
  const double lambda = lon_deg * kPi / 180.0;
  const double phi = lat_deg * kPi / 180.0;
  const double n = std::ldexp(1.0, z);
  // eq. 2 and eq. 3
  return {(lambda + kPi) / (2.0 * kPi) * n,
          (1.0 - std::log(std::tan(phi) + 1.0 / std::cos(phi)) / kPi) * n / 2.0};
}

StatusOr<TileId> TileForLonLat(double lon_deg, double lat_deg, int z) {
  if (z < 0 || z > kMaxTileZoom) {
    return InvalidArgument("tile zoom " + std::to_string(z) + " is out of range [0, 30]");
  }
  NAVMARK_RETURN_IF_ERROR(ValidateLonLat(lon_deg, lat_deg, "the coordinate"));
  const auto [fx, fy] = TileCoordinates(lon_deg, lat_deg, z);
  double tx = std::floor(fx);
  double ty = std::floor(fy);
  const double last = std::ldexp(1.0, z) - 1.0;
  tx = std::clamp(tx, 0.0, last);
  ty = std::clamp(ty, 0.0, last);
  return TileId{z, static_cast<uint32_t>(tx), static_cast<uint32_t>(ty)};
}

LonLatBox TileBounds(const TileId& t) {
  const double n = std::ldexp(1.0, t.z);
  auto lat_of = [n](double y) {
    return std::atan(std::sinh(std::numbers::pi * (1.0 - 2.0 * y / n))) * 180.0 / std::numbers::pi;
  };
  LonLatBox b;
  b.min_lon = t.x / n * 360.0 - 180.0;
  b.max_lon = (t.x + 1.0) / n * 360.0 - 180.0;
  b.max_lat = lat_of(t.y);
  b.min_lat = lat_of(t.y + 1.0);
  return b;
}

uint64_t PackTileId(const TileId& t) {
  return (1ULL << (2 * t.z)) | SpreadBits(t.x) | (SpreadBits(t.y) << 1);
}

StatusOr<TileId> UnpackTileId(uint64_t id) {
  if (id == 0) return InvalidArgument("tile id 0 is not a valid packed tile id");
  const int top = 63 - __builtin_clzll(id);
  if (top % 2 != 0 || top / 2 > kMaxTileZoom) {
    return InvalidArgument("tile id " + std::to_string(id) +
                           " is not a packed tile id (its sentinel bit is misplaced)");
  }
  TileId t;
  t.z = top / 2;
  const uint64_t morton = id & ((1ULL << top) - 1);
  t.x = CompactBits(morton);
  t.y = CompactBits(morton >> 1);
  return t;
}

std::string QuadKey(const TileId& t) {
  std::string key;
  key.reserve(t.z);
  for (int i = t.z; i > 0; --i) {
    const uint32_t mask = 1u << (i - 1);
    char digit = '0';
    if (t.x & mask) digit += 1;
    if (t.y & mask) digit += 2;
    key.push_back(digit);
  }
  return key;
}

StatusOr<TileId> TileFromQuadKey(const std::string& key) {
  if (key.size() > static_cast<size_t>(kMaxTileZoom)) {
    return InvalidArgument("quadkey longer than 30 digits");
  }
  TileId t;
  t.z = static_cast<int>(key.size());
  for (char c : key) {
    if (c < '0' || c > '3') {
      return InvalidArgument("quadkey '" + key + "' has a digit other than 0-3");
    }
    t.x = (t.x << 1) | ((c - '0') & 1);
    t.y = (t.y << 1) | (((c - '0') >> 1) & 1);
  }
  return t;
}

TileId ParentTile(const TileId& t, int z) {
  const int d = t.z - z;
  return TileId{z, t.x >> d, t.y >> d};
}

TileIdRange DescendantRange(const TileId& t, int z) {
  const int shift = 2 * (z - t.z);
  const uint64_t id = PackTileId(t);
  return TileIdRange{id << shift, (id + 1) << shift};
}

std::string ToString(const TileId& t) {
  return std::to_string(t.z) + "/" + std::to_string(t.x) + "/" + std::to_string(t.y);
}

}  // namespace navmark::common
