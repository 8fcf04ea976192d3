#include "server/store/reference_sources.h"

#include "common/number_text.h"

namespace navmark::server::store {

common::StatusOr<std::optional<FoundSource>> FindSource(Connection& conn,
                                                        const std::string& content_sha256,
                                                        const std::string& settings_sha256) {
  NAVMARK_ASSIGN_OR_RETURN(auto r, conn.Query("SELECT id, landmark_count FROM reference_sources "
                                              "WHERE content_sha256 = $1 AND settings_sha256 = $2",
                                              {content_sha256, settings_sha256}));
  if (r.rows() == 0) return std::optional<FoundSource>();
  return std::optional<FoundSource>(FoundSource{static_cast<int>(r.Int(0, 0)), r.Int(0, 1)});
}

common::StatusOr<std::optional<int>> InsertSource(Connection& conn, const NewSource& s) {
  NAVMARK_ASSIGN_OR_RETURN(
      auto ins,
      conn.Query("INSERT INTO reference_sources (path, content_sha256, settings_sha256, settings, "
                 "descriptor_kind, crs_name, crs_wkt, gsd_m, width_px, height_px, footprint, "
                 "acquisition_date) VALUES ($1, $2, $3, $4::jsonb, $5, $6, $7, $8, $9, $10, "
                 "ST_GeomFromText($11, 4326), $12::date) "
                 "ON CONFLICT (content_sha256, settings_sha256) DO NOTHING RETURNING id",
                 {s.path, s.content_sha256, s.settings_sha256, s.settings_json,
                  std::to_string(static_cast<int>(s.kind)), s.crs_name, s.crs_wkt,
                  common::ExactText(s.gsd_m), std::to_string(s.width_px),
                  std::to_string(s.height_px), s.footprint_wkt,
                  s.acquisition_date.empty() ? std::nullopt
                                             : std::optional<std::string>(s.acquisition_date)}));
  if (ins.rows() == 0) return std::optional<int>();
  return std::optional<int>(static_cast<int>(ins.Int(0, 0)));
}

common::Status SetSourceLandmarkCount(Connection& conn, int source_id, int64_t landmarks) {
  return conn
      .Query("UPDATE reference_sources SET landmark_count = $2 WHERE id = $1",
             {std::to_string(source_id), std::to_string(landmarks)})
      .status();
}

common::StatusOr<int> BaseZoom(Connection& conn) {
  NAVMARK_ASSIGN_OR_RETURN(auto r, conn.Query("SELECT base_zoom FROM store_settings"));
  return static_cast<int>(r.Int(0, 0));
}

}  // namespace navmark::server::store
