// The store's side of comparing reference sources (`navmark db compare-sources`): which
// template sources overlap, their templates there, and the offsets measured between them
// (migration 0010), so that one source's registration against another is known before any
// aircraft flies over it.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "common/tiles.h"
#include "server/store/connection.h"

namespace navmark::server::store {

// Two template sources whose footprints overlap (a < b), and the overlap's bounding box.
struct OverlappingSources {
  int a = 0, b = 0;
  std::string a_path, b_path;
  double overlap_km2 = 0;
  common::LonLatBox overlap;
};
// Every such pair of the store, smallest ids first; `only` > 0: the pairs with that source.
StatusOr<std::vector<OverlappingSources>> OverlappingTemplateSources(Connection& conn,
                                                                     int only = 0);

// A template landmark as the comparison reads it: where, its pixel size, its 32 x 32 bytes.
struct StoredTemplate {
  int64_t id = 0;
  double lon_deg = 0, lat_deg = 0;
  double gsd_m = 0;
  std::array<uint8_t, 1024> patch{};
};
// At most `limit` of source `source_id`'s templates inside `box`, spread over it (a fixed
// pseudo-random order of their ids, so that the same store gives the same sample).
StatusOr<std::vector<StoredTemplate>> SampleTemplates(Connection& conn, int source_id,
                                                      const common::LonLatBox& box, int limit);
// For each point (lon, lat, degrees), source `source_id`'s templates whose centres lie within
// half_lon_deg / half_lat_deg of it.
StatusOr<std::vector<std::vector<StoredTemplate>>> TemplatesAround(
    Connection& conn, int source_id, const std::vector<std::array<double, 2>>& points,
    double half_lon_deg, double half_lat_deg);

// One pair's measurement: source b's position of the same ground minus source a's (m).
struct SourceOffset {
  int source_a = 0, source_b = 0;
  int samples = 0, matched = 0;
  double offset_north_m = 0, offset_east_m = 0;
  double sigma_north_m = 0, sigma_east_m = 0;    // of the offset
  double spread_north_m = 0, spread_east_m = 0;  // template to template
  std::string measured_at;                       // as the store wrote it (ListSourceOffsets)
};
// Replaces the pair's earlier measurement, if any.
Status SaveSourceOffset(Connection& conn, const SourceOffset& offset);
StatusOr<std::vector<SourceOffset>> ListSourceOffsets(Connection& conn);

}  // namespace navmark::server::store
