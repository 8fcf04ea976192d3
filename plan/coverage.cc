#include "plan/coverage.h"

#include <ogr_geometry.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "common/geodesy.h"
#include "plan/ogr_ring.h"

namespace navmark::plan {
namespace {

// The area of what an intersection returns: a polygon, or a collection of them.
double Area(const OGRGeometry& g) {
  if (const auto* s = dynamic_cast<const OGRSurface*>(&g)) return s->get_Area();
  if (const auto* c = dynamic_cast<const OGRGeometryCollection*>(&g)) return c->get_Area();
  return 0;  // a point or a line: no area
}

}  // namespace

common::StatusOr<std::vector<FootprintCoverage>> FootprintsAlong(const std::vector<LonLat>& line,
                                                                 double width_m, double length_m,
                                                                 double spacing_m) {
  if (line.size() < 2) return common::InvalidArgument("a corridor needs at least 2 points");
  for (size_t i = 0; i < line.size(); ++i) {
    NAVMARK_RETURN_IF_ERROR(common::ValidateLonLat(line[i].first, line[i].second,
                                                   "corridor point " + std::to_string(i + 1)));
  }
  if (!(width_m > 0) || !(length_m > 0) || !std::isfinite(width_m) || !std::isfinite(length_m))
    return common::InvalidArgument("the footprint must have a positive, finite size");
  if (!(spacing_m > 0) || !std::isfinite(spacing_m))
    return common::InvalidArgument("the footprint spacing must be a positive number of metres");
  // Each segment on the tangent plane at its start: its length and direction (north, east).
  struct Segment {
    common::LocalNed ned;
    double start_m, length_m;
    Eigen::Vector2d fwd;
  };
  std::vector<Segment> segs;
  double total = 0;
  for (size_t s = 0; s + 1 < line.size(); ++s) {
    const common::Geodetic a{common::DegToRad(line[s].second), common::DegToRad(line[s].first), 0};
    const common::Geodetic b{common::DegToRad(line[s + 1].second),
                             common::DegToRad(line[s + 1].first), 0};
    common::LocalNed ned(a);
    const Eigen::Vector3d d = ned.ToNed(b);
    const double len = std::hypot(d.x(), d.y());
    if (len == 0) continue;
    segs.push_back({ned, total, len, Eigen::Vector2d(d.x(), d.y()) / len});
    total += len;
  }
  if (segs.empty()) return common::InvalidArgument("the corridor has no length");
  if (total / spacing_m > 1e6) {
    return common::Status(common::StatusCode::kResourceExhausted,
                          "more than 1,000,000 footprints: give a larger spacing");
  }
  std::vector<double> stations;
  for (double p = 0; p < total - 1e-6; p += spacing_m) stations.push_back(p);
  stations.push_back(total);  // the corridor's end is always imaged
  std::vector<FootprintCoverage> out;
  size_t k = 0;
  for (const double p : stations) {
    while (k + 1 < segs.size() && p > segs[k].start_m + segs[k].length_m) ++k;
    const Segment& g = segs[k];
    const double t = std::clamp(p - g.start_m, 0.0, g.length_m);
    const Eigen::Vector2d right(-g.fwd.y(), g.fwd.x());  // to the right of the track
    const Eigen::Vector2d c = g.fwd * t, h = g.fwd * (length_m / 2), w = right * (width_m / 2);
    auto at = [&](const Eigen::Vector2d& ne) {
      const common::Geodetic q = g.ned.FromNed(Eigen::Vector3d(ne.x(), ne.y(), 0));
      return LonLat{common::RadToDeg(q.lon), common::RadToDeg(q.lat)};
    };
    FootprintCoverage f;
    f.index = static_cast<int>(out.size());
    f.along_m = p;
    f.centre = at(c);
    // Rear-left, rear-right, front-right, front-left: counter-clockwise in (lon, lat).
    f.corners = {at(c - h - w), at(c - h + w), at(c + h + w), at(c + h - w)};
    out.push_back(f);
  }
  return out;
}

common::Status EstimateFootprintLandmarks(const std::vector<TileCoverage>& tiles,
                                          int64_t usable_count,
                                          std::vector<FootprintCoverage>* footprints) {
  for (auto& f : *footprints) {
    const OGRPolygon fp = OgrPolygon({f.corners.begin(), f.corners.end()});
    OGREnvelope env;
    fp.getEnvelope(&env);
    double sum = 0;
    for (const auto& t : tiles) {
      if (t.landmarks == 0) continue;
      const auto b = common::TileBounds(t.tile);
      if (b.max_lon < env.MinX || b.min_lon > env.MaxX || b.max_lat < env.MinY ||
          b.min_lat > env.MaxY) {
        continue;
      }
      const OGRPolygon box = OgrPolygon({{b.min_lon, b.min_lat},
                                         {b.max_lon, b.min_lat},
                                         {b.max_lon, b.max_lat},
                                         {b.min_lon, b.max_lat}});
      std::unique_ptr<OGRGeometry> cut(fp.Intersection(&box));
      if (!cut) {
        return common::Internal("GDAL/OGR could not intersect a footprint with tile " +
                                common::ToString(t.tile) + " (is GDAL built with GEOS?)");
      }
      const double share = Area(*cut) / box.get_Area();
      sum += share * static_cast<double>(t.landmarks);
    }
    f.landmarks = sum;
    f.blind = sum < static_cast<double>(usable_count);
  }
  return common::OkStatus();
}

}  // namespace navmark::plan
