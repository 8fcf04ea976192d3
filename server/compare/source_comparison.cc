#include "server/compare/source_comparison.h"

#include <algorithm>
#include <cmath>

#include "common/geodesy.h"

namespace navmark::server::compare {

namespace {

constexpr int kChunk = 250;  // A's templates whose neighbours are fetched in one query

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

common::StatusOr<PairComparison> ComparePair(store::Connection& conn,
                                             const store::OverlappingSources& pair,
                                             const CompareOptions& o) {
  PairComparison out;
  out.pair = pair;
  out.offset.source_a = pair.a;
  out.offset.source_b = pair.b;
  NAVMARK_ASSIGN_OR_RETURN(auto a, store::SampleTemplates(conn, pair.a, pair.overlap, o.samples));
  out.offset.samples = int(a.size());
  if (a.empty()) {
    out.note = "source " + std::to_string(pair.a) + " has no templates in the overlap";
    return out;
  }
  std::vector<double> gsds;
  for (const auto& t : a) gsds.push_back(t.gsd_m);
  const double g = Median(gsds);
  // Horizontal positions on the plane tangent at the overlap's centre (heights left out: both
  // sources' templates of the same ground are compared where they lie, not where their
  // terrain heights put them).
  const common::Geodetic origin{
      common::DegToRad(0.5 * (pair.overlap.min_lat + pair.overlap.max_lat)),
      common::DegToRad(0.5 * (pair.overlap.min_lon + pair.overlap.max_lon)), 0};
  const common::LocalNed ned(origin);
  const auto plane = [&](const store::StoredTemplate& t) {
    const Eigen::Vector3d p =
        ned.ToNed({common::DegToRad(t.lat_deg), common::DegToRad(t.lon_deg), 0});
    return Eigen::Vector2d(p.y(), p.x());
  };
  // B's templates whose footprint (up to twice A's pixel size) reaches A's search window.
  const double half_m = o.offset.radius_m + 16 * g + 32 * g;
  const double half_lat = half_m / common::kMetresPerDegree;
  const double half_lon = half_lat / std::max(0.05, std::cos(origin.lat));
  std::vector<TemplateOffset> offsets;
  for (size_t first = 0; first < a.size(); first += kChunk) {
    const size_t end = std::min(a.size(), first + kChunk);
    std::vector<std::array<double, 2>> points;
    for (size_t i = first; i < end; ++i) points.push_back({a[i].lon_deg, a[i].lat_deg});
    NAVMARK_ASSIGN_OR_RETURN(auto around,
                             store::TemplatesAround(conn, pair.b, points, half_lon, half_lat));
    for (size_t i = first; i < end; ++i) {
      PlacedTemplate pa{plane(a[i]), a[i].gsd_m, a[i].patch.data()};
      std::vector<PlacedTemplate> pb;
      for (const auto& t : around[i - first]) pb.push_back({plane(t), t.gsd_m, t.patch.data()});
      if (auto m = MeasureTemplateOffset(pa, pb, o.offset)) offsets.push_back(*m);
    }
  }
  const OffsetSummary s = Summarise(offsets);
  out.offset.matched = s.matched;
  out.offset.offset_north_m = s.north_east.x();
  out.offset.offset_east_m = s.north_east.y();
  out.offset.sigma_north_m = s.sigma.x();
  out.offset.sigma_east_m = s.sigma.y();
  out.offset.spread_north_m = s.spread.x();
  out.offset.spread_east_m = s.spread.y();
  if (s.matched < o.min_matched) {
    out.note = std::to_string(s.matched) + " of " + std::to_string(out.offset.samples) +
               " templates matched, fewer than " + std::to_string(o.min_matched) +
               ": not stored (different ground, or imagery too unlike to correlate)";
    return out;
  }
  NAVMARK_RETURN_IF_ERROR(store::SaveSourceOffset(conn, out.offset));
  out.stored = true;
  return out;
}

}  // namespace

common::StatusOr<std::vector<PairComparison>> CompareSources(
    store::Connection& conn, const CompareOptions& o,
    const std::function<void(int, int, const store::OverlappingSources&)>& progress) {
  if (o.samples < 1 || o.min_matched < 1 || !(o.offset.radius_m > 0) ||
      !(o.offset.radius_m <= 1000)) {
    return common::InvalidArgument(
        "compare-sources needs at least one sample and one match, and a search radius of "
        "0-1000 m");
  }
  NAVMARK_ASSIGN_OR_RETURN(auto pairs, store::OverlappingTemplateSources(conn, o.only_source));
  std::vector<PairComparison> out;
  for (size_t i = 0; i < pairs.size(); ++i) {
    if (progress) progress(int(i), int(pairs.size()), pairs[i]);
    NAVMARK_ASSIGN_OR_RETURN(auto c, ComparePair(conn, pairs[i], o));
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace navmark::server::compare
