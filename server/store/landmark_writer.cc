#include "server/store/landmark_writer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

#include "common/stopwatch.h"

namespace navmark::server::store {
namespace {

// Eq. 80 for never-classified landmarks, by the SQL function of migration 0002 (the one
// definition, shared with the recompute, that rounds as common::NavRank does).
std::string NavRankSql(const common::NavRankThresholds& t, const std::string& r_max_sql) {
  return "navmark_navrank(response, " + r_max_sql + ", NULL, NULL, NULL, " +
         std::to_string(t.tau_r0) + ", " + std::to_string(t.tau_r1) + ", " +
         std::to_string(t.tau_r2) + ", " + std::to_string(t.tau_max) + ")";
}
}  // namespace

LandmarkWriter::LandmarkWriter(Connection& conn, int source_id, common::DescriptorKind kind,
                               const WriterOptions& options)
    : conn_(&conn),
      source_id_(source_id),
      kind_(kind),
      options_(options),
      copy_(std::make_unique<CopyBinaryWriter>(conn)) {}

StatusOr<LandmarkWriter> LandmarkWriter::Begin(Connection& conn, int source_id,
                                               common::DescriptorKind kind,
                                               const WriterOptions& options) {
  NAVMARK_RETURN_IF_ERROR(options.thresholds.Validate());
  // Temporary tables are not WAL-logged: staging costs little more than the COPY itself.
  NAVMARK_RETURN_IF_ERROR(conn.Execute(
      "CREATE TEMP TABLE landmark_staging (lon float8, lat float8, h float8, sigma_h real, "
      "sigma_v real, tile int8, scale real, orient real, response real, descriptor bytea) "
      "ON COMMIT DROP"));
  LandmarkWriter w(conn, source_id, kind, options);
  NAVMARK_RETURN_IF_ERROR(w.copy_->Begin("COPY landmark_staging FROM STDIN (FORMAT binary)"));
  return w;
}

void LandmarkWriter::Add(const StagedLandmark& l) {
  CopyBinaryWriter& c = *copy_;
  c.StartRow(10);
  c.Float8(l.lon_deg);
  c.Float8(l.lat_deg);
  c.Float8(l.height_m);
  c.Float4(l.sigma_h_m);
  c.Float4(l.sigma_v_m);
  c.Int8(l.base_tile);
  c.Float4(l.abs_scale_m);
  // Float rounding must not turn 359.99999 into 360, which the schema refuses.
  c.Float4(std::min(l.orientation_deg, std::nextafter(360.0f, 0.0f)));
  c.Float4(l.response);
  c.Bytes(l.descriptor, common::Info(kind_).bytes);
  max_response_ = std::max(max_response_, static_cast<double>(l.response));
}

StatusOr<WriteReport> LandmarkWriter::Finish() {
  WriteReport rep;
  NAVMARK_RETURN_IF_ERROR(copy_->Finish());
  const int64_t staged = copy_->rows();
  rep.copy_seconds = copy_->io_seconds();
  const common::Stopwatch t;
  // r_max of eq. 80 is per descriptor kind over the whole store. If this source raises it,
  // re-rank the never-classified landmarks of earlier sources so that all share one scale.
  const std::string kind_id = std::to_string(static_cast<int>(kind_));
  NAVMARK_ASSIGN_OR_RETURN(auto old_max, conn_->Query("SELECT max_response FROM descriptor_kinds "
                                                      "WHERE id = $1 FOR UPDATE",
                                                      {kind_id}));
  const float old_r_max = static_cast<float>(old_max.Double(0, 0));
  const float new_r_max = std::max(old_r_max, static_cast<float>(max_response_));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", new_r_max);
  NAVMARK_RETURN_IF_ERROR(
      conn_->Query("UPDATE descriptor_kinds SET max_response = $2 WHERE id = $1", {kind_id, buf})
          .status());
  // A constant (the same float as the column holds), so the planner inlines navmark_navrank:
  // a subquery argument would run it per row, 27 % slower on 1M landmarks.
  const std::string r_max_sql = "'" + std::string(buf) + "'::real::float8";
  if (new_r_max > old_r_max && old_r_max > 0) {
    NAVMARK_ASSIGN_OR_RETURN(
        auto up, conn_->Query("UPDATE landmarks l SET navrank = " +
                                  NavRankSql(options_.thresholds, r_max_sql) +
                                  " WHERE descriptor_kind = $1 AND source_id <> $2 AND NOT EXISTS ("
                                  "SELECT 1 FROM landmark_stats s WHERE s.landmark_id = l.id AND "
                                  "(s.inliers > 0 OR s.outliers > 0))",
                              {kind_id, std::to_string(source_id_)}));
    rep.rescaled = up.affected_rows();
  }
  // First load of a large source into an empty table: build the indexes after the insert.
  // Their definitions are read back from the catalogue, so migrations stay the only owner.
  std::vector<std::pair<std::string, std::string>> indexes;
  if (staged >= options_.rebuild_indexes_from) {
    NAVMARK_ASSIGN_OR_RETURN(auto empty,
                             conn_->Query("SELECT NOT EXISTS (SELECT 1 FROM landmarks)"));
    if (empty.Text(0, 0) == "t") {
      NAVMARK_ASSIGN_OR_RETURN(
          auto defs, conn_->Query("SELECT i.relname, pg_get_indexdef(x.indexrelid) FROM pg_index x "
                                  "JOIN pg_class i ON i.oid = x.indexrelid "
                                  "WHERE x.indrelid = 'landmarks'::regclass AND NOT x.indisprimary "
                                  "AND NOT x.indisunique ORDER BY i.relname"));
      for (int i = 0; i < defs.rows(); ++i) {
        // A partitioned index reads back as "ON ONLY landmarks", which would build the parent
        // alone, left invalid; without ONLY it is built on every partition (migration 0008).
        std::string def(defs.Text(i, 1));
        if (auto at = def.find(" ON ONLY "); at != std::string::npos) def.erase(at + 3, 5);
        indexes.emplace_back(std::string(defs.Text(i, 0)), std::move(def));
        NAVMARK_RETURN_IF_ERROR(conn_->Execute("DROP INDEX \"" + indexes.back().first + "\""));
      }
      rep.rebuilt_indexes = true;
    }
  }
  // The density cap keeps each base tile's strongest; ties in response go to the lower
  // position, so the same source and settings always store the same landmarks.
  const std::string from =
      options_.max_per_tile > 0
          ? "(SELECT *, row_number() OVER (PARTITION BY tile ORDER BY response DESC, lon, lat) "
            "AS tile_rank FROM landmark_staging) s WHERE tile_rank <= " +
                std::to_string(options_.max_per_tile)
          : std::string("landmark_staging");
  // Sorted by tile and rank, so each tile's best landmarks sit together on few heap pages.
  const common::Stopwatch t_insert;
  NAVMARK_ASSIGN_OR_RETURN(
      auto moved,
      conn_->Query("INSERT INTO landmarks (source_id, descriptor_kind, position, sigma_h_m, "
                   "sigma_v_m, base_tile, abs_scale_m, orientation_deg, response, navrank, "
                   "descriptor) SELECT $2, $1, ST_SetSRID(ST_MakePoint(lon, lat, h), 4326), "
                   "sigma_h, sigma_v, tile, scale, orient, response, " +
                       NavRankSql(options_.thresholds, r_max_sql) + ", descriptor FROM " + from +
                       " ORDER BY tile, response DESC",
                   {kind_id, std::to_string(source_id_)}));
  rep.insert_seconds = t_insert.Seconds();
  rep.landmarks = moved.affected_rows();
  rep.dropped_by_cap = staged - rep.landmarks;
  if (rep.landmarks > staged || (options_.max_per_tile == 0 && rep.dropped_by_cap != 0)) {
    return common::Internal("staged " + std::to_string(staged) + " landmarks but stored " +
                            std::to_string(rep.landmarks));
  }
  NAVMARK_RETURN_IF_ERROR(conn_->Execute("DROP TABLE landmark_staging"));
  const common::Stopwatch t_index;
  for (const auto& [name, def] : indexes) {
    NAVMARK_RETURN_IF_ERROR(conn_->Execute(def).WithContext("rebuilding index " + name));
  }
  rep.index_seconds = t_index.Seconds();
  rep.max_response = new_r_max;
  rep.finish_seconds = t.Seconds();
  return rep;
}

}  // namespace navmark::server::store
