// Reference sources in the store (§3.3): one row per ingested orthoimage and settings, so that
// ingesting the same image with the same settings again is recognised and changes nothing.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "common/descriptor_kind.h"
#include "server/store/connection.h"

namespace navmark::server::store {

struct FoundSource {
  int id = 0;
  int64_t landmarks = 0;
};
// The source ingested from this content with these settings, if any.
common::StatusOr<std::optional<FoundSource>> FindSource(Connection& conn,
                                                        const std::string& content_sha256,
                                                        const std::string& settings_sha256);

struct NewSource {
  std::string path, content_sha256, settings_sha256, settings_json;
  common::DescriptorKind kind = common::DescriptorKind::kBrisk;
  std::string crs_name, crs_wkt;
  double gsd_m = 0;
  int64_t width_px = 0, height_px = 0;
  std::string footprint_wkt;     // WGS-84 polygon
  std::string acquisition_date;  // YYYY-MM-DD, or "" when unknown
};
// Records a new source (inside the caller's transaction); nullopt when an identical one was
// committed meanwhile by another ingest.
common::StatusOr<std::optional<int>> InsertSource(Connection& conn, const NewSource& source);
common::Status SetSourceLandmarkCount(Connection& conn, int source_id, int64_t landmarks);

// The zoom of the base tiles landmarks are keyed by (store_settings).
common::StatusOr<int> BaseZoom(Connection& conn);

}  // namespace navmark::server::store
