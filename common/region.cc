#include "common/region.h"

#include <algorithm>
#include <cmath>

#include "common/geodesy.h"

namespace navmark::common {

StatusOr<std::vector<TileId>> TilesInBox(const LonLatBox& b, int z) {
  if (b.min_lon > b.max_lon || b.min_lat > b.max_lat) {
    return InvalidArgument(
        "the box must be west,south,east,north with west <= east and "
        "south <= north");
  }
  NAVMARK_ASSIGN_OR_RETURN(auto nw, TileForLonLat(b.min_lon, b.max_lat, z));
  NAVMARK_ASSIGN_OR_RETURN(auto se, TileForLonLat(b.max_lon, b.min_lat, z));
  const uint64_t count = static_cast<uint64_t>(se.x - nw.x + 1) * (se.y - nw.y + 1);
  if (count > 1000000) {
    return Status(StatusCode::kResourceExhausted, "the box covers " + std::to_string(count) +
                                                      " tiles at zoom " + std::to_string(z) +
                                                      ": choose a smaller box or a coarser zoom");
  }
  std::vector<TileId> out;
  for (uint32_t y = nw.y; y <= se.y; ++y) {
    for (uint32_t x = nw.x; x <= se.x; ++x) out.push_back({z, x, y});
  }
  return out;
}

StatusOr<std::vector<TileId>> TilesAlongCorridor(const std::vector<LonLat>& line, double width_m,
                                                 int z) {
  if (line.size() < 2) return InvalidArgument("a corridor needs at least two points");
  if (!(width_m > 0) || !std::isfinite(width_m)) {
    return InvalidArgument("the corridor width must be a positive number of metres");
  }
  LonLatBox box{180, 90, -180, -90};
  for (const auto& [lon, lat] : line) {
    if (!std::isfinite(lon) || !std::isfinite(lat)) {
      return InvalidArgument("corridor points must be finite numbers");
    }
    box.min_lon = std::min(box.min_lon, lon), box.max_lon = std::max(box.max_lon, lon);
    box.min_lat = std::min(box.min_lat, lat), box.max_lat = std::max(box.max_lat, lat);
  }
  // Grow the box by the half width (in degrees at the corridor's widest latitude).
  const double lat_m = kMetresPerDegree;
  const double coslat = std::cos(DegToRad(std::max(std::abs(box.min_lat), std::abs(box.max_lat))));
  const double dlat = width_m / 2 / lat_m, dlon = width_m / 2 / (lat_m * std::max(coslat, 1e-6));
  LonLatBox grown{std::max(-180.0, box.min_lon - dlon), std::max(-85.0, box.min_lat - dlat),
                  std::min(180.0, box.max_lon + dlon), std::min(85.0, box.max_lat + dlat)};
  NAVMARK_ASSIGN_OR_RETURN(auto candidates, TilesInBox(grown, z));
  // Distances in a local NED frame at the corridor's centre (fine for corridors of hundreds
  // of km; the half-diagonal margin covers the approximation).
  const Geodetic origin{DegToRad((box.min_lat + box.max_lat) / 2),
                        DegToRad((box.min_lon + box.max_lon) / 2), 0};
  LocalNed ned(origin);
  std::vector<Eigen::Vector2d> pts;
  for (const auto& [lon, lat] : line) {
    pts.push_back(ned.ToNed({DegToRad(lat), DegToRad(lon), 0}).head<2>());
  }
  std::vector<TileId> out;
  for (const auto& t : candidates) {
    const auto b = TileBounds(t);
    const Eigen::Vector2d c =
        ned.ToNed({DegToRad((b.min_lat + b.max_lat) / 2), DegToRad((b.min_lon + b.max_lon) / 2), 0})
            .head<2>();
    const Eigen::Vector2d corner =
        ned.ToNed({DegToRad(b.max_lat), DegToRad(b.max_lon), 0}).head<2>();
    const double half_diag = (corner - c).norm();
    double best = 1e300;
    for (size_t i = 0; i + 1 < pts.size(); ++i) {
      const Eigen::Vector2d d = pts[i + 1] - pts[i];
      const double len2 = d.squaredNorm();
      const double s = len2 > 0 ? std::clamp((c - pts[i]).dot(d) / len2, 0.0, 1.0) : 0.0;
      best = std::min(best, (pts[i] + s * d - c).norm());
    }
    if (best <= width_m / 2 + half_diag) out.push_back(t);
  }
  return out;
}

}  // namespace navmark::common
