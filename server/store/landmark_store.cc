#include "server/store/landmark_store.h"

#include <endian.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

#include "common/number_text.h"

namespace navmark::server::store {
namespace {

using common::ExactText;

using common::TileId;

// `position` comes back as binary EWKB and is decoded here: three ST_X/Y/Z calls per row cost
// more than the whole index scan for a 10,000-landmark tile.
constexpr const char* kColumns =
    "id, source_id, position, sigma_h_m, sigma_v_m, base_tile, abs_scale_m, orientation_deg, "
    "response, navrank, descriptor";
// $1 kind, $2 min navrank, $3 min scale, $4 max scale, $5 limit.
constexpr const char* kFilters =
    "descriptor_kind = $1 AND navrank >= $2 AND abs_scale_m >= $3 AND abs_scale_m <= $4";
constexpr const char* kOrder = " ORDER BY navrank DESC, id LIMIT $5";

struct Statement {
  const char* name;
  std::string sql;
};

// Where a tile at, above or below the base zoom finds its landmarks (BestInTile's three plans).
constexpr const char* kTileAtBase = " AND base_tile = $6";
constexpr const char* kTileAbove = " AND base_tile >= $6 AND base_tile < $7";
// Finer than the base zoom: the base tile cut to the tile's bounds, half-open as eq. 2-3
// assign points (west and north edges belong to the tile). Exact double comparisons:
// PostGIS's && alone compares float4 boxes and would misplace points near an edge.
constexpr const char* kTileBelow =
    " AND base_tile = $6 AND ST_X(position) >= $7 AND ST_Y(position) > $8 "
    "AND ST_X(position) < $9 AND ST_Y(position) <= $10";

// A survey counts what BestInTile would send, by NavRank bins of 32, without reading it out.
std::string SurveySql(const char* where) {
  return std::string("SELECT navrank / 32, count(*) FROM (SELECT navrank FROM landmarks WHERE ") +
         kFilters + where + kOrder + ") q GROUP BY 1";
}

std::vector<Statement> Statements() {
  const std::string head = std::string("SELECT ") + kColumns + " FROM landmarks WHERE " + kFilters;
  return {
      {"lm_tile", head + kTileAtBase + kOrder},
      {"lm_tile_range", head + kTileAbove + kOrder},
      {"lm_tile_sub", head + kTileBelow + kOrder},
      {"lm_tile_survey", SurveySql(kTileAtBase)},
      {"lm_tile_range_survey", SurveySql(kTileAbove)},
      {"lm_tile_sub_survey", SurveySql(kTileBelow)},
      {"lm_box",
       head + " AND ST_Intersects(position, ST_MakeEnvelope($6, $7, $8, $9, 4326))" + kOrder},
      {"lm_box2", head +
                      " AND (ST_Intersects(position, ST_MakeEnvelope($6, $7, 180, $9, 4326)) OR "
                      "ST_Intersects(position, ST_MakeEnvelope(-180, $7, $8, $9, 4326)))" +
                      kOrder},
      {"lm_polygon", head + " AND ST_Intersects(position, ST_GeomFromText($6, 4326))" + kOrder},
  };
}

// Decodes an EWKB PointZ (either byte order, with or without SRID) into lon, lat, height.
bool DecodePointZ(const uint8_t* p, int len, double* lon, double* lat, double* h) {
  if (len < 5) return false;
  const bool little = p[0] == 1;
  auto u32 = [&](const uint8_t* q) {
    uint32_t v;
    std::memcpy(&v, q, 4);
    return little ? le32toh(v) : be32toh(v);
  };
  auto f64 = [&](const uint8_t* q) {
    uint64_t v;
    std::memcpy(&v, q, 8);
    v = little ? le64toh(v) : be64toh(v);
    double d;
    std::memcpy(&d, &v, 8);
    return d;
  };
  const uint32_t type = u32(p + 1);
  constexpr uint32_t kZ = 0x80000000u, kSrid = 0x20000000u;
  if ((type & 0xff) != 1 || !(type & kZ)) return false;
  const int off = 5 + ((type & kSrid) ? 4 : 0);
  if (len < off + 24) return false;
  *lon = f64(p + off);
  *lat = f64(p + off + 8);
  *h = f64(p + off + 16);
  return true;
}

std::string ScaleBound(double v) {
  return std::isinf(v) ? (v > 0 ? "Infinity" : "-Infinity") : ExactText(v);
}

Params FilterParams(const LandmarkFilter& f) {
  return {std::to_string(static_cast<int>(f.kind)), std::to_string(f.min_navrank),
          ScaleBound(f.min_scale_m), ScaleBound(f.max_scale_m), std::to_string(f.limit)};
}

}  // namespace

Status LandmarkFilter::Validate() const {
  if (limit <= 0) {
    return common::InvalidArgument("k (the number of landmarks asked for) must be positive, got " +
                                   std::to_string(limit));
  }
  if (std::isnan(min_scale_m) || std::isnan(max_scale_m) || min_scale_m < 0 ||
      min_scale_m > max_scale_m) {
    return common::InvalidArgument("absolute-scale window [" + ExactText(min_scale_m) + ", " +
                                   ExactText(max_scale_m) +
                                   "] m is not a valid range: need 0 <= min <= max");
  }
  if (min_navrank < 0 || min_navrank > 255) {
    return common::InvalidArgument("NavRank floor " + std::to_string(min_navrank) +
                                   " is outside 0-255");
  }
  return common::DescriptorKindFromId(static_cast<int>(kind)).status();
}

StatusOr<LandmarkStore> LandmarkStore::Open(Connection& conn) {
  auto r = conn.Query("SELECT base_zoom FROM store_settings");
  if (!r.ok()) {
    return r.status().WithContext(
        "the landmark store is not set up in this database (run `navmark db migrate`)");
  }
  if (r->rows() != 1) return common::FailedPrecondition("store_settings must hold one row");
  LandmarkStore store(conn, static_cast<int>(r->Int(0, 0)));
  // Plan each execution with its real parameters. A cached generic plan could not see that the
  // scale window is usually open, and ANDed a scan of the whole abs_scale_m index (dropped by
  // migration 0009) into every tile query: 65 ms instead of 13 ms for k = 10,000 of 1M
  // (bench_store_queries). Custom plans also prune to the tile's partition at planning time.
  // Planning these statements costs ~0.2 ms.
  NAVMARK_RETURN_IF_ERROR(conn.Execute("SET plan_cache_mode = force_custom_plan"));
  for (const auto& s : Statements()) {
    NAVMARK_RETURN_IF_ERROR(conn.Prepare(s.name, s.sql));
  }
  return store;
}

StatusOr<LandmarkStore::Plan> LandmarkStore::PlanBestInTile(const TileId& tile,
                                                            const LandmarkFilter& filter) const {
  NAVMARK_RETURN_IF_ERROR(common::ValidateTile(tile));
  NAVMARK_RETURN_IF_ERROR(filter.Validate());
  Plan plan;
  plan.params = FilterParams(filter);
  if (tile.z == base_zoom_) {
    plan.statement = "lm_tile";
    plan.params.push_back(std::to_string(common::PackTileId(tile)));
  } else if (tile.z < base_zoom_) {
    const auto range = common::DescendantRange(tile, base_zoom_);
    plan.statement = "lm_tile_range";
    plan.params.push_back(std::to_string(range.first));
    plan.params.push_back(std::to_string(range.end));
  } else {
    const auto b = common::TileBounds(tile);
    plan.statement = "lm_tile_sub";
    plan.params.push_back(std::to_string(common::PackTileId(common::ParentTile(tile, base_zoom_))));
    for (double v : {b.min_lon, b.min_lat, b.max_lon, b.max_lat})
      plan.params.push_back(ExactText(v));
  }
  return plan;
}

StatusOr<LandmarkSet> LandmarkStore::Run(const Plan& plan, const LandmarkFilter& filter) {
  NAVMARK_ASSIGN_OR_RETURN(auto r, conn_->QueryPrepared(plan.statement, plan.params, true));
  LandmarkSet s;
  s.kind = filter.kind;
  s.descriptor_bytes = common::Info(filter.kind).bytes;
  const int n = r.rows();
  s.id.resize(n);
  s.source_id.resize(n);
  s.lat_deg.resize(n);
  s.lon_deg.resize(n);
  s.height_m.resize(n);
  s.sigma_h_m.resize(n);
  s.sigma_v_m.resize(n);
  s.base_tile.resize(n);
  s.abs_scale_m.resize(n);
  s.orientation_deg.resize(n);
  s.response.resize(n);
  s.navrank.resize(n);
  s.descriptors.resize(static_cast<size_t>(n) * s.descriptor_bytes);
  for (int i = 0; i < n; ++i) {
    s.id[i] = r.BinInt8(i, 0);
    s.source_id[i] = r.BinInt4(i, 1);
    if (!DecodePointZ(r.Bytes(i, 2), r.Length(i, 2), &s.lon_deg[i], &s.lat_deg[i],
                      &s.height_m[i])) {
      return common::DataLoss("landmark " + std::to_string(s.id[i]) +
                              " has a position that is not a 3-D point");
    }
    s.sigma_h_m[i] = r.BinFloat4(i, 3);
    s.sigma_v_m[i] = r.BinFloat4(i, 4);
    s.base_tile[i] = r.BinInt8(i, 5);
    s.abs_scale_m[i] = r.BinFloat4(i, 6);
    s.orientation_deg[i] = r.BinFloat4(i, 7);
    s.response[i] = r.BinFloat4(i, 8);
    s.navrank[i] = static_cast<uint8_t>(r.BinInt2(i, 9));
    if (r.Length(i, 10) != s.descriptor_bytes) {
      return common::DataLoss("landmark " + std::to_string(s.id[i]) + " has a " +
                              std::to_string(r.Length(i, 10)) + "-byte descriptor; kind " +
                              std::string(common::Name(filter.kind)) + " needs " +
                              std::to_string(s.descriptor_bytes));
    }
    std::memcpy(s.descriptors.data() + static_cast<size_t>(i) * s.descriptor_bytes, r.Bytes(i, 10),
                s.descriptor_bytes);
  }
  return s;
}

StatusOr<LandmarkSet> LandmarkStore::BestInTile(const TileId& tile, const LandmarkFilter& filter) {
  NAVMARK_ASSIGN_OR_RETURN(auto plan, PlanBestInTile(tile, filter));
  return Run(plan, filter);
}

StatusOr<TileSurvey> LandmarkStore::SurveyTile(const TileId& tile, const LandmarkFilter& filter) {
  NAVMARK_ASSIGN_OR_RETURN(auto plan, PlanBestInTile(tile, filter));
  NAVMARK_ASSIGN_OR_RETURN(auto r, conn_->QueryPrepared(plan.statement + "_survey", plan.params));
  TileSurvey s;
  for (int i = 0; i < r.rows(); ++i) {
    const int64_t bin = r.Int(i, 0);
    if (bin < 0 || bin >= TileSurvey::kNavRankBins) {
      return common::DataLoss("a landmark's NavRank is outside 0-255 (bin " + std::to_string(bin) +
                              ")");
    }
    s.navrank_histogram[static_cast<size_t>(bin)] = r.Int(i, 1);
    s.landmarks += r.Int(i, 1);
  }
  return s;
}

StatusOr<std::string> LandmarkStore::ExplainBestInTile(const TileId& tile,
                                                       const LandmarkFilter& filter) {
  NAVMARK_ASSIGN_OR_RETURN(auto plan, PlanBestInTile(tile, filter));
  std::string sql;
  for (const auto& s : Statements()) {
    if (plan.statement == s.name) sql = s.sql;
  }
  NAVMARK_ASSIGN_OR_RETURN(auto r, conn_->Query("EXPLAIN (ANALYZE, BUFFERS) " + sql, plan.params));
  std::string out;
  for (int i = 0; i < r.rows(); ++i) out += std::string(r.Text(i, 0)) + "\n";
  return out;
}

namespace {
Status ValidateLonLat(double lon, double lat) {
  if (!std::isfinite(lon) || !std::isfinite(lat)) {
    return common::InvalidArgument("coordinate (" + ExactText(lon) + ", " + ExactText(lat) +
                                   ") is not a finite number");
  }
  if (lon < -180 || lon > 180 || lat < -90 || lat > 90) {
    return common::InvalidArgument("coordinate (lon " + ExactText(lon) + ", lat " + ExactText(lat) +
                                   ") is outside [-180, 180] x [-90, 90]");
  }
  return common::OkStatus();
}
}  // namespace

StatusOr<LandmarkSet> LandmarkStore::InBox(const common::LonLatBox& box,
                                           const LandmarkFilter& filter) {
  NAVMARK_RETURN_IF_ERROR(filter.Validate());
  NAVMARK_RETURN_IF_ERROR(ValidateLonLat(box.min_lon, box.min_lat));
  NAVMARK_RETURN_IF_ERROR(ValidateLonLat(box.max_lon, box.max_lat));
  if (box.min_lat > box.max_lat) {
    return common::InvalidArgument("bounding box has its south edge (" + ExactText(box.min_lat) +
                                   ") north of its north edge (" + ExactText(box.max_lat) + ")");
  }
  Plan plan{box.min_lon <= box.max_lon ? "lm_box" : "lm_box2", FilterParams(filter)};
  for (double v : {box.min_lon, box.min_lat, box.max_lon, box.max_lat})
    plan.params.push_back(ExactText(v));
  return Run(plan, filter);
}

StatusOr<LandmarkSet> LandmarkStore::InPolygon(const std::vector<std::pair<double, double>>& ring,
                                               const LandmarkFilter& filter) {
  NAVMARK_RETURN_IF_ERROR(filter.Validate());
  if (ring.size() < 3) {
    return common::InvalidArgument("a polygon needs at least 3 vertices, got " +
                                   std::to_string(ring.size()));
  }
  std::ostringstream wkt;
  wkt << "POLYGON((";
  for (size_t i = 0; i < ring.size(); ++i) {
    NAVMARK_RETURN_IF_ERROR(ValidateLonLat(ring[i].first, ring[i].second));
    wkt << (i ? "," : "") << ExactText(ring[i].first) << " " << ExactText(ring[i].second);
  }
  if (ring.front() != ring.back())
    wkt << "," << ExactText(ring[0].first) << " " << ExactText(ring[0].second);
  wkt << "))";
  NAVMARK_ASSIGN_OR_RETURN(auto valid,
                           conn_->Query("SELECT ST_IsValid(g), ST_IsValidReason(g) FROM "
                                        "ST_GeomFromText($1, 4326) AS g",
                                        {wkt.str()}));
  if (valid.Text(0, 0) != "t") {
    return common::InvalidArgument("polygon is not valid (" + std::string(valid.Text(0, 1)) +
                                   "): give a simple ring without self-intersections");
  }
  Plan plan{"lm_polygon", FilterParams(filter)};
  plan.params.push_back(wkt.str());
  return Run(plan, filter);
}

StatusOr<StoreSummary> LandmarkStore::Summary() {
  StoreSummary s;
  s.base_zoom = base_zoom_;
  NAVMARK_ASSIGN_OR_RETURN(auto v,
                           conn_->Query("SELECT coalesce(max(version), 0) FROM schema_migrations"));
  s.schema_version = static_cast<int>(v.Int(0, 0));
  NAVMARK_ASSIGN_OR_RETURN(
      auto a, conn_->Query("SELECT count(*), count(DISTINCT base_tile), "
                           "coalesce(ST_XMin(ST_Extent(position)), 0), "
                           "coalesce(ST_YMin(ST_Extent(position)), 0), "
                           "coalesce(ST_XMax(ST_Extent(position)), 0), "
                           "coalesce(ST_YMax(ST_Extent(position)), 0), "
                           "coalesce(min(ST_Z(position)), 0), coalesce(max(ST_Z(position)), 0), "
                           "coalesce(min(navrank), 0), coalesce(max(navrank), 0), "
                           "coalesce(avg(navrank), 0), (SELECT sum(pg_total_relation_size(relid)) "
                           "FROM pg_partition_tree('landmarks')) FROM landmarks"));
  s.landmarks = a.Int(0, 0);
  s.tiles = a.Int(0, 1);
  s.min_lon = a.Double(0, 2);
  s.min_lat = a.Double(0, 3);
  s.max_lon = a.Double(0, 4);
  s.max_lat = a.Double(0, 5);
  s.min_height = a.Double(0, 6);
  s.max_height = a.Double(0, 7);
  s.min_navrank = static_cast<int>(a.Int(0, 8));
  s.max_navrank = static_cast<int>(a.Int(0, 9));
  s.mean_navrank = a.Double(0, 10);
  s.table_bytes = a.Int(0, 11);
  NAVMARK_ASSIGN_OR_RETURN(
      auto k,
      conn_->Query("SELECT k.name, count(l.id) FROM descriptor_kinds k "
                   "JOIN landmarks l ON l.descriptor_kind = k.id GROUP BY k.name ORDER BY 1"));
  for (int i = 0; i < k.rows(); ++i)
    s.landmarks_by_kind.emplace_back(std::string(k.Text(i, 0)), k.Int(i, 1));
  NAVMARK_ASSIGN_OR_RETURN(
      auto src, conn_->Query("SELECT s.id, s.path, k.name, s.crs_name, s.gsd_m, "
                             "to_char(s.ingested_at AT TIME ZONE 'UTC', 'YYYY-MM-DD HH24:MI:SS'), "
                             "coalesce(to_char(s.acquisition_date, 'YYYY-MM-DD'), ''), "
                             "ST_Area(s.footprint::geography) / 1e6 "
                             "FROM reference_sources s JOIN descriptor_kinds k "
                             "ON k.id = s.descriptor_kind ORDER BY s.id"));
  for (int i = 0; i < src.rows(); ++i) {
    SourceSummary r;
    r.id = static_cast<int>(src.Int(i, 0));
    r.path = std::string(src.Text(i, 1));
    r.kind = std::string(src.Text(i, 2));
    r.crs_name = std::string(src.Text(i, 3));
    r.gsd_m = src.Double(i, 4);
    r.ingested_at = std::string(src.Text(i, 5));
    r.acquisition_date = std::string(src.Text(i, 6));
    r.area_km2 = src.Double(i, 7);
    s.sources.push_back(std::move(r));
  }
  // One pass over the landmarks for every source's histogram (source_id, bin, count); the
  // counts are the landmarks as stored, not reference_sources.landmark_count as ingested.
  NAVMARK_ASSIGN_OR_RETURN(auto h,
                           conn_->Query("SELECT source_id, navrank / 32, count(*) FROM landmarks "
                                        "GROUP BY 1, 2 ORDER BY 1, 2"));
  for (int i = 0; i < h.rows(); ++i) {
    const int id = static_cast<int>(h.Int(i, 0));
    const int64_t bin = h.Int(i, 1);
    for (auto& r : s.sources) {
      if (r.id == id && bin >= 0 && bin < SourceSummary::kNavRankBins) {
        r.navrank_histogram[static_cast<size_t>(bin)] = h.Int(i, 2);
        r.landmarks += h.Int(i, 2);
      }
    }
  }
  return s;
}

}  // namespace navmark::server::store
