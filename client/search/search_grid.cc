#include "client/search/search_grid.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/geodesy.h"

namespace navmark::client::search {

namespace {
constexpr double kEquatorM = 2 * std::numbers::pi * 6378137.0;  // Spherical Mercator's sphere
}

double TileEdgeMeters(int z, double lat_deg) {
  return kEquatorM * std::cos(lat_deg * std::numbers::pi / 180) / std::ldexp(1.0, z);
}

common::StatusOr<int> SearchZoom(const common::PinholeIntrinsics& k, double h, double lat_deg) {
  NAVMARK_RETURN_IF_ERROR(k.Validate());
  if (!(h > 0) || !std::isfinite(h)) {
    return common::InvalidArgument("height above terrain must be a positive number of metres");
  }
  // Corners of the image cast onto the ground plane h below a nadir camera (eq. 49-54 with
  // R = I): x_ground = h * ray.xy / ray.z.
  const Eigen::Vector2d corners[4] = {
      {-0.5, -0.5}, {k.width - 0.5, -0.5}, {k.width - 0.5, k.height - 0.5}, {-0.5, k.height - 0.5}};
  Eigen::Vector2d g[4];
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d r = k.Ray(corners[i]);
    g[i] = h * r.head<2>() / r.z();
  }
  double longest = 0;
  for (int i = 0; i < 4; ++i) longest = std::max(longest, (g[(i + 1) % 4] - g[i]).norm());
  int z = 0;
  while (z < common::kMaxTileZoom && TileEdgeMeters(z + 1, lat_deg) >= longest) ++z;
  return z;
}

common::StatusOr<SearchGrid> SearchGrid::Around(double lat, double lon, double sn, double se,
                                                int zoom, double sigmas) {
  if (!(sn >= 0) || !(se >= 0) || !std::isfinite(sn) || !std::isfinite(se)) {
    return common::InvalidArgument("search extent sigmas must be finite and >= 0");
  }
  const double dlat = sigmas * sn / common::kMetresPerDegree;
  const double dlon =
      sigmas * se /
      (common::kMetresPerDegree * std::max(0.01, std::cos(lat * std::numbers::pi / 180)));
  NAVMARK_ASSIGN_OR_RETURN(
      auto nw, common::TileForLonLat(std::max(-180.0, lon - dlon),
                                     std::min(common::kMaxMercatorLatitudeDeg, lat + dlat), zoom));
  NAVMARK_ASSIGN_OR_RETURN(
      auto se_tile,
      common::TileForLonLat(std::min(180.0, lon + dlon),
                            std::max(-common::kMaxMercatorLatitudeDeg, lat - dlat), zoom));
  SearchGrid g;
  g.zoom_ = zoom;
  g.x0_ = nw.x;
  g.y0_ = nw.y;
  g.cols_ = int(se_tile.x - nw.x) + 1;
  g.rows_ = int(se_tile.y - nw.y) + 1;
  if (int64_t(g.cols_) * g.rows_ > 4'000'000) {
    return common::InvalidArgument("search grid of " + std::to_string(g.cols_) + " x " +
                                   std::to_string(g.rows_) +
                                   " cells is too large: the INS prior is too wide for this zoom");
  }
  g.cell_m_ = TileEdgeMeters(zoom, lat);
  return g;
}

common::TileId SearchGrid::Tile(int cell) const {
  return {zoom_, x0_ + uint32_t(cell % cols_), y0_ + uint32_t(cell / cols_)};
}

common::LonLatBox SearchGrid::Bounds(int cell) const { return common::TileBounds(Tile(cell)); }

int SearchGrid::CellOf(double lat, double lon) const {
  auto t = common::TileForLonLat(lon, lat, zoom_);
  if (!t.ok()) return -1;
  const int64_t c = int64_t(t->x) - x0_, r = int64_t(t->y) - y0_;
  if (c < 0 || r < 0 || c >= cols_ || r >= rows_) return -1;
  return int(r * cols_ + c);
}

}  // namespace navmark::client::search
