#include "server/store/source_offsets.h"

#include <cstring>

#include "common/descriptor_kind.h"
#include "common/number_text.h"

namespace navmark::server::store {

namespace {

constexpr int kPatchBytes = 1024;

std::string KindText() {
  return std::to_string(static_cast<int>(common::DescriptorKind::kTemplate));
}

std::string ArrayText(const std::vector<double>& v) {
  std::string s = "{";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + common::ExactText(v[i]);
  return s + "}";
}

// Columns 0-4 of a binary row: id, lon, lat, abs_scale_m, descriptor.
StatusOr<StoredTemplate> ReadTemplate(const PgResult& r, int row, int col) {
  StoredTemplate t;
  t.id = r.BinInt8(row, col);
  t.lon_deg = r.BinFloat8(row, col + 1);
  t.lat_deg = r.BinFloat8(row, col + 2);
  t.gsd_m = r.BinFloat4(row, col + 3) / 32.0;
  if (r.Length(row, col + 4) != kPatchBytes) {
    return common::Internal("landmark " + std::to_string(t.id) + " is stored as a template with " +
                            std::to_string(r.Length(row, col + 4)) + " bytes, not 1024");
  }
  std::memcpy(t.patch.data(), r.Bytes(row, col + 4), kPatchBytes);
  return t;
}

constexpr const char* kTemplateColumns =
    "l.id, ST_X(l.position)::float8, ST_Y(l.position)::float8, l.abs_scale_m, l.descriptor";

}  // namespace

StatusOr<std::vector<OverlappingSources>> OverlappingTemplateSources(Connection& conn, int only) {
  NAVMARK_ASSIGN_OR_RETURN(
      auto r, conn.Query("SELECT a.id, b.id, a.path, b.path, "
                         "ST_Area(ST_Intersection(a.footprint, b.footprint)::geography) / 1e6, "
                         "ST_XMin(i.g), ST_YMin(i.g), ST_XMax(i.g), ST_YMax(i.g) "
                         "FROM reference_sources a JOIN reference_sources b ON a.id < b.id "
                         "AND ST_Intersects(a.footprint, b.footprint) "
                         "CROSS JOIN LATERAL (SELECT ST_Envelope(ST_Intersection(a.footprint, "
                         "b.footprint)) AS g) i "
                         "WHERE a.descriptor_kind = $1 AND b.descriptor_kind = $1 "
                         "AND ($2 = 0 OR a.id = $2 OR b.id = $2) ORDER BY a.id, b.id",
                         {KindText(), std::to_string(only)}));
  std::vector<OverlappingSources> out;
  for (int i = 0; i < r.rows(); ++i) {
    OverlappingSources p;
    p.a = int(r.Int(i, 0));
    p.b = int(r.Int(i, 1));
    p.a_path = std::string(r.Text(i, 2));
    p.b_path = std::string(r.Text(i, 3));
    p.overlap_km2 = r.Double(i, 4);
    p.overlap = {r.Double(i, 5), r.Double(i, 6), r.Double(i, 7), r.Double(i, 8)};
    if (p.overlap_km2 > 0) out.push_back(p);
  }
  return out;
}

StatusOr<std::vector<StoredTemplate>> SampleTemplates(Connection& conn, int source_id,
                                                      const common::LonLatBox& box, int limit) {
  NAVMARK_ASSIGN_OR_RETURN(
      auto r, conn.Query(std::string("SELECT ") + kTemplateColumns +
                             " FROM landmarks l WHERE l.source_id = $1 AND l.position && "
                             "ST_MakeEnvelope($2, $3, $4, $5, 4326) "
                             "ORDER BY md5(l.id::text) LIMIT $6",
                         {std::to_string(source_id), common::ExactText(box.min_lon),
                          common::ExactText(box.min_lat), common::ExactText(box.max_lon),
                          common::ExactText(box.max_lat), std::to_string(limit)},
                         /*binary_result=*/true));
  std::vector<StoredTemplate> out;
  out.reserve(size_t(r.rows()));
  for (int i = 0; i < r.rows(); ++i) {
    NAVMARK_ASSIGN_OR_RETURN(auto t, ReadTemplate(r, i, 0));
    out.push_back(t);
  }
  return out;
}

StatusOr<std::vector<std::vector<StoredTemplate>>> TemplatesAround(
    Connection& conn, int source_id, const std::vector<std::array<double, 2>>& points,
    double half_lon_deg, double half_lat_deg) {
  std::vector<std::vector<StoredTemplate>> out(points.size());
  if (points.empty()) return out;
  std::vector<double> lon, lat;
  for (const auto& p : points) lon.push_back(p[0]), lat.push_back(p[1]);
  NAVMARK_ASSIGN_OR_RETURN(
      auto r,
      conn.Query(std::string("SELECT (p.i - 1)::int4, ") + kTemplateColumns +
                     " FROM unnest($2::float8[], $3::float8[]) WITH ORDINALITY AS p(lon, lat, i) "
                     "JOIN LATERAL (SELECT * FROM landmarks WHERE source_id = $1 AND position && "
                     "ST_MakeEnvelope(p.lon - $4, p.lat - $5, p.lon + $4, p.lat + $5, 4326)) l "
                     "ON true ORDER BY 1, l.id",
                 {std::to_string(source_id), ArrayText(lon), ArrayText(lat),
                  common::ExactText(half_lon_deg), common::ExactText(half_lat_deg)},
                 /*binary_result=*/true));
  for (int i = 0; i < r.rows(); ++i) {
    const int k = r.BinInt4(i, 0);
    if (k < 0 || size_t(k) >= out.size()) return common::Internal("a point index out of range");
    NAVMARK_ASSIGN_OR_RETURN(auto t, ReadTemplate(r, i, 1));
    out[size_t(k)].push_back(t);
  }
  return out;
}

Status SaveSourceOffset(Connection& conn, const SourceOffset& o) {
  using common::ExactText;
  return conn
      .Query(
          "INSERT INTO source_offsets (source_a, source_b, samples, matched, offset_north_m, "
          "offset_east_m, sigma_north_m, sigma_east_m, spread_north_m, spread_east_m) "
          "VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10) "
          "ON CONFLICT (source_a, source_b) DO UPDATE SET samples = EXCLUDED.samples, "
          "matched = EXCLUDED.matched, offset_north_m = EXCLUDED.offset_north_m, "
          "offset_east_m = EXCLUDED.offset_east_m, sigma_north_m = EXCLUDED.sigma_north_m, "
          "sigma_east_m = EXCLUDED.sigma_east_m, spread_north_m = EXCLUDED.spread_north_m, "
          "spread_east_m = EXCLUDED.spread_east_m, measured_at = now()",
          {std::to_string(o.source_a), std::to_string(o.source_b), std::to_string(o.samples),
           std::to_string(o.matched), ExactText(o.offset_north_m), ExactText(o.offset_east_m),
           ExactText(o.sigma_north_m), ExactText(o.sigma_east_m), ExactText(o.spread_north_m),
           ExactText(o.spread_east_m)})
      .status();
}

StatusOr<std::vector<SourceOffset>> ListSourceOffsets(Connection& conn) {
  NAVMARK_ASSIGN_OR_RETURN(
      auto r, conn.Query("SELECT source_a, source_b, samples, matched, offset_north_m, "
                         "offset_east_m, sigma_north_m, sigma_east_m, spread_north_m, "
                         "spread_east_m, to_char(measured_at AT TIME ZONE 'UTC', "
                         "'YYYY-MM-DD\"T\"HH24:MI:SS\"Z\"') FROM source_offsets ORDER BY 1, 2"));
  std::vector<SourceOffset> out;
  for (int i = 0; i < r.rows(); ++i) {
    SourceOffset o;
    o.source_a = int(r.Int(i, 0));
    o.source_b = int(r.Int(i, 1));
    o.samples = int(r.Int(i, 2));
    o.matched = int(r.Int(i, 3));
    o.offset_north_m = r.Double(i, 4);
    o.offset_east_m = r.Double(i, 5);
    o.sigma_north_m = r.Double(i, 6);
    o.sigma_east_m = r.Double(i, 7);
    o.spread_north_m = r.Double(i, 8);
    o.spread_east_m = r.Double(i, 9);
    o.measured_at = std::string(r.Text(i, 10));
    out.push_back(o);
  }
  return out;
}

}  // namespace navmark::server::store
