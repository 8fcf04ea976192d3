#include "client/preload.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

#include "common/geodesy.h"

namespace navmark::client {

common::StatusOr<std::vector<common::TileId>> TilesInBox(const common::LonLatBox& b, int z) {
  if (b.min_lon > b.max_lon || b.min_lat > b.max_lat) {
    return common::InvalidArgument(
        "the box must be west,south,east,north with west <= east and "
        "south <= north");
  }
  NAVMARK_ASSIGN_OR_RETURN(auto nw, common::TileForLonLat(b.min_lon, b.max_lat, z));
  NAVMARK_ASSIGN_OR_RETURN(auto se, common::TileForLonLat(b.max_lon, b.min_lat, z));
  const uint64_t count = static_cast<uint64_t>(se.x - nw.x + 1) * (se.y - nw.y + 1);
  if (count > 1000000) {
    return common::Status(common::StatusCode::kResourceExhausted,
                          "the box covers " + std::to_string(count) + " tiles at zoom " +
                              std::to_string(z) + ": choose a smaller box or a coarser zoom");
  }
  std::vector<common::TileId> out;
  for (uint32_t y = nw.y; y <= se.y; ++y) {
    for (uint32_t x = nw.x; x <= se.x; ++x) out.push_back({z, x, y});
  }
  return out;
}

common::StatusOr<std::vector<common::TileId>> TilesAlongCorridor(const std::vector<LonLat>& line,
                                                                 double width_m, int z) {
  if (line.size() < 2) return common::InvalidArgument("a corridor needs at least two points");
  if (!(width_m > 0) || !std::isfinite(width_m)) {
    return common::InvalidArgument("the corridor width must be a positive number of metres");
  }
  common::LonLatBox box{180, 90, -180, -90};
  for (const auto& [lon, lat] : line) {
    if (!std::isfinite(lon) || !std::isfinite(lat)) {
      return common::InvalidArgument("corridor points must be finite numbers");
    }
    box.min_lon = std::min(box.min_lon, lon), box.max_lon = std::max(box.max_lon, lon);
    box.min_lat = std::min(box.min_lat, lat), box.max_lat = std::max(box.max_lat, lat);
  }
  // Grow the box by the half width (in degrees at the corridor's widest latitude).
  const double lat_m = 111320.0;
  const double coslat =
      std::cos(common::DegToRad(std::max(std::abs(box.min_lat), std::abs(box.max_lat))));
  const double dlat = width_m / 2 / lat_m, dlon = width_m / 2 / (lat_m * std::max(coslat, 1e-6));
  common::LonLatBox grown{std::max(-180.0, box.min_lon - dlon), std::max(-85.0, box.min_lat - dlat),
                          std::min(180.0, box.max_lon + dlon), std::min(85.0, box.max_lat + dlat)};
  NAVMARK_ASSIGN_OR_RETURN(auto candidates, TilesInBox(grown, z));
  // Distances in a local NED frame at the corridor's centre (fine for corridors of hundreds
  // of km; the half-diagonal margin covers the approximation).
  const common::Geodetic origin{common::DegToRad((box.min_lat + box.max_lat) / 2),
                                common::DegToRad((box.min_lon + box.max_lon) / 2), 0};
  common::LocalNed ned(origin);
  std::vector<Eigen::Vector2d> pts;
  for (const auto& [lon, lat] : line) {
    pts.push_back(ned.ToNed({common::DegToRad(lat), common::DegToRad(lon), 0}).head<2>());
  }
  std::vector<common::TileId> out;
  for (const auto& t : candidates) {
    const auto b = common::TileBounds(t);
    const Eigen::Vector2d c = ned.ToNed({common::DegToRad((b.min_lat + b.max_lat) / 2),
                                         common::DegToRad((b.min_lon + b.max_lon) / 2), 0})
                                  .head<2>();
    const Eigen::Vector2d corner =
        ned.ToNed({common::DegToRad(b.max_lat), common::DegToRad(b.max_lon), 0}).head<2>();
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

PreloadReport Preload(TileClient& client, const std::vector<common::TileId>& tiles,
                      const v1::TileQuery& query,
                      const std::function<void(int64_t, int64_t)>& progress) {
  PreloadReport rep;
  const auto t0 = std::chrono::steady_clock::now();
  rep.tiles = static_cast<int64_t>(tiles.size());
  for (size_t i = 0; i < tiles.size(); ++i) {
    auto r = client.Get(tiles[i], query, FetchPolicy::kRevalidate);
    if (!r.ok()) {
      ++rep.failed;
      if (rep.errors.size() < 5) rep.errors.push_back(r.status().message());
    } else {
      if (r->not_modified) {
        ++rep.not_modified;
      } else if (r->from_cache) {
        ++rep.from_cache;
      } else {
        ++rep.fetched;
      }
      rep.landmarks += r->tile.landmarks().id_size();
      rep.wire_bytes += r->wire_bytes;
    }
    if (progress) progress(static_cast<int64_t>(i + 1), rep.tiles);
  }
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace navmark::client
