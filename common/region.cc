#include "common/region.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/geodesy.h"

namespace navmark::common {

StatusOr<std::vector<TileId>> TilesInBox(const LonLatBox& b, int z, uint64_t max_tiles) {
  NAVMARK_RETURN_IF_ERROR(ValidateLonLat(b.min_lon, b.min_lat, "the box's south-west corner"));
  NAVMARK_RETURN_IF_ERROR(ValidateLonLat(b.max_lon, b.max_lat, "the box's north-east corner"));
  if (b.min_lon > b.max_lon || b.min_lat > b.max_lat) {
    return InvalidArgument(
        "the box must be west,south,east,north with west <= east and "
        "south <= north");
  }
  NAVMARK_ASSIGN_OR_RETURN(auto nw, TileForLonLat(b.min_lon, b.max_lat, z));
  NAVMARK_ASSIGN_OR_RETURN(auto se, TileForLonLat(b.max_lon, b.min_lat, z));
  const uint64_t count = static_cast<uint64_t>(se.x - nw.x + 1) * (se.y - nw.y + 1);
  if (count > max_tiles) {
    return Status(StatusCode::kResourceExhausted,
                  "the box covers " + std::to_string(count) + " tiles at zoom " +
                      std::to_string(z) + "; at most " + std::to_string(max_tiles) +
                      " are allowed: choose a smaller box or a coarser zoom");
  }
  std::vector<TileId> out;
  for (uint32_t y = nw.y; y <= se.y; ++y) {
    for (uint32_t x = nw.x; x <= se.x; ++x) out.push_back({z, x, y});
  }
  return out;
}

namespace {

// A corridor as the planner walks it: its line in a local NED frame at its centre (fine for
// corridors of hundreds of km; the half-diagonal margin covers the approximation), and the
// tiles of the whole line's box grown by the half width, which bound every piece's.
struct Corridor {
  Corridor(const std::vector<LonLat>& line, const LonLatBox& box, double width_m, int z,
           const PlanLimits& limits)
      : line(line),
        ned(Geodetic{DegToRad((box.min_lat + box.max_lat) / 2),
                     DegToRad((box.min_lon + box.max_lon) / 2), 0}),
        width_m(width_m),
        z(z),
        limits(limits) {
    for (const auto& [lon, lat] : line) {
      pts.push_back(ned.ToNed({DegToRad(lat), DegToRad(lon), 0}).head<2>());
    }
  }
  const std::vector<LonLat>& line;
  LocalNed ned;
  std::vector<Eigen::Vector2d> pts;
  double width_m;
  int z;
  const PlanLimits& limits;
  TileId outer_nw, outer_se;

  Status TooLarge() const {
    return Status(StatusCode::kResourceExhausted,
                  "the corridor covers more than " + std::to_string(limits.max_candidate_tiles) +
                      " tiles at zoom " + std::to_string(z) +
                      ": split it, narrow it or use a coarser zoom");
  }
};

// The corridor's line checked point by point, and the box around it.
StatusOr<LonLatBox> LineBox(const std::vector<LonLat>& line) {
  LonLatBox box{180, 90, -180, -90};
  for (size_t i = 0; i < line.size(); ++i) {
    const auto& [lon, lat] = line[i];
    NAVMARK_RETURN_IF_ERROR(ValidateLonLat(lon, lat, "corridor point " + std::to_string(i + 1)));
    box.min_lon = std::min(box.min_lon, lon), box.max_lon = std::max(box.max_lon, lon);
    box.min_lat = std::min(box.min_lat, lat), box.max_lat = std::max(box.max_lat, lat);
  }
  return box;
}

// The work, bounded before it starts: each segment is cut into pieces about as long as the
// corridor is wide (or a few tiles), and each piece's box, grown by the half width and two
// tiles, holds every tile that can pass the distance test for it. Calls visit(segment, nw, se)
// for every piece's tile range, stopping at the first error.
template <typename Visit>
Status ForEachPiece(const Corridor& c, Visit&& visit) {
  const double tile_deg = 360.0 / std::ldexp(1.0, c.z);
  const double tile_m = kMetresPerDegree * tile_deg;  // at the equator: the largest
  const double piece_m = std::max(c.width_m, 4 * tile_m);
  const double lat_m = kMetresPerDegree;
  const auto& line = c.line;
  for (size_t i = 0; i + 1 < line.size(); ++i) {
    const double len = (c.pts[i + 1] - c.pts[i]).norm();
    const double pieces = std::ceil(len / piece_m) + 1;
    if (pieces > double(c.limits.max_candidate_tiles)) return c.TooLarge();
    const int n = static_cast<int>(pieces);
    for (int k = 0; k < n; ++k) {
      const double a = double(k) / n, b = double(k + 1) / n;
      const double lon0 = line[i].first + a * (line[i + 1].first - line[i].first);
      const double lat0 = line[i].second + a * (line[i + 1].second - line[i].second);
      const double lon1 = line[i].first + b * (line[i + 1].first - line[i].first);
      const double lat1 = line[i].second + b * (line[i + 1].second - line[i].second);
      const double coslat =
          std::cos(DegToRad(std::max(std::abs(lat0), std::abs(lat1)) + c.width_m / 2 / lat_m));
      const double dlat = c.width_m / 2 / lat_m + 2 * tile_deg;
      const double dlon = c.width_m / 2 / (lat_m * std::max(coslat, 1e-6)) + 2 * tile_deg;
      const LonLatBox pb{std::max(-180.0, std::min(lon0, lon1) - dlon),
                         std::max(-kMaxMercatorLatitudeDeg, std::min(lat0, lat1) - dlat),
                         std::min(180.0, std::max(lon0, lon1) + dlon),
                         std::min(kMaxMercatorLatitudeDeg, std::max(lat0, lat1) + dlat)};
      NAVMARK_ASSIGN_OR_RETURN(auto nw, TileForLonLat(pb.min_lon, pb.max_lat, c.z));
      NAVMARK_ASSIGN_OR_RETURN(auto se, TileForLonLat(pb.max_lon, pb.min_lat, c.z));
      // Within the tiles of the whole line's box grown by the half width, as ever.
      nw.x = std::max(nw.x, c.outer_nw.x), nw.y = std::max(nw.y, c.outer_nw.y);
      se.x = std::min(se.x, c.outer_se.x), se.y = std::min(se.y, c.outer_se.y);
      if (nw.x > se.x || nw.y > se.y) continue;
      NAVMARK_RETURN_IF_ERROR(visit(i, nw, se));
    }
  }
  return OkStatus();
}

// The tiles from nw to se whose centre lies within the half width of segment i, plus their
// half diagonal.
void TilesNearSegment(const Corridor& c, size_t i, const TileId& nw, const TileId& se,
                      std::vector<TileId>* out) {
  const Eigen::Vector2d d = c.pts[i + 1] - c.pts[i];
  const double len2 = d.squaredNorm();
  for (uint32_t y = nw.y; y <= se.y; ++y) {
    for (uint32_t x = nw.x; x <= se.x; ++x) {
      const auto b = TileBounds({c.z, x, y});
      const Eigen::Vector2d m = c.ned
                                    .ToNed({DegToRad((b.min_lat + b.max_lat) / 2),
                                            DegToRad((b.min_lon + b.max_lon) / 2), 0})
                                    .head<2>();
      const Eigen::Vector2d corner =
          c.ned.ToNed({DegToRad(b.max_lat), DegToRad(b.max_lon), 0}).head<2>();
      const double half_diag = (corner - m).norm();
      const double s = len2 > 0 ? std::clamp((m - c.pts[i]).dot(d) / len2, 0.0, 1.0) : 0.0;
      if ((c.pts[i] + s * d - m).norm() <= c.width_m / 2 + half_diag) out->push_back({c.z, x, y});
    }
  }
}

}  // namespace

StatusOr<std::vector<TileId>> TilesAlongCorridor(const std::vector<LonLat>& line, double width_m,
                                                 int z, const PlanLimits& limits) {
  if (line.size() < 2) return InvalidArgument("a corridor needs at least two points");
  if (!(width_m > 0) || !std::isfinite(width_m) || width_m > 1e6) {
    return InvalidArgument(
        "the corridor width must be a positive number of metres, at most 1000 km");
  }
  if (z < 0 || z > kMaxTileZoom) {
    return InvalidArgument("tile zoom " + std::to_string(z) + " is out of range [0, 30]");
  }
  NAVMARK_ASSIGN_OR_RETURN(const LonLatBox box, LineBox(line));
  Corridor c(line, box, width_m, z, limits);
  const double lat_m = kMetresPerDegree;
  const double outer_coslat =
      std::cos(DegToRad(std::max(std::abs(box.min_lat), std::abs(box.max_lat))));
  const double odlat = width_m / 2 / lat_m,
               odlon = width_m / 2 / (lat_m * std::max(outer_coslat, 1e-6));
  NAVMARK_ASSIGN_OR_RETURN(
      c.outer_nw, TileForLonLat(std::max(-180.0, box.min_lon - odlon),
                                std::min(kMaxMercatorLatitudeDeg, box.max_lat + odlat), z));
  NAVMARK_ASSIGN_OR_RETURN(
      c.outer_se, TileForLonLat(std::min(180.0, box.max_lon + odlon),
                                std::max(-kMaxMercatorLatitudeDeg, box.min_lat - odlat), z));
  // First the count of tiles to examine, refused when too many; then the examination.
  uint64_t candidates = 0;
  NAVMARK_RETURN_IF_ERROR(ForEachPiece(c, [&](size_t, const TileId& nw, const TileId& se) {
    candidates += uint64_t(se.x - nw.x + 1) * (se.y - nw.y + 1);
    return candidates > limits.max_candidate_tiles ? c.TooLarge() : OkStatus();
  }));
  std::vector<TileId> out;
  NAVMARK_RETURN_IF_ERROR(ForEachPiece(c, [&](size_t i, const TileId& nw, const TileId& se) {
    if (limits.cancelled && limits.cancelled()) {
      return Cancelled("planning the corridor was cancelled");
    }
    TilesNearSegment(c, i, nw, se, &out);
    return OkStatus();
  }));
  std::sort(out.begin(), out.end(),
            [](const TileId& a, const TileId& b) { return a.y != b.y ? a.y < b.y : a.x < b.x; });
  out.erase(std::unique(out.begin(), out.end(),
                        [](const TileId& a, const TileId& b) { return a.x == b.x && a.y == b.y; }),
            out.end());
  return out;
}

}  // namespace navmark::common
