// Read queries over the landmark store (§3.3): the k best landmarks of a tile by NavRank, and
// the landmarks inside a bounding box or polygon, each filtered by descriptor kind, an
// absolute-scale window and a NavRank floor. Statements are prepared once per connection.
#pragma once

#include <array>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "common/descriptor_kind.h"
#include "common/tiles.h"
#include "server/store/connection.h"
#include "server/store/landmark_set.h"

namespace navmark::server::store {

struct LandmarkFilter {
  common::DescriptorKind kind = common::DescriptorKind::kBrisk;
  int64_t limit = 10000;  // k: at most this many, best NavRank first
  double min_scale_m = 0;
  double max_scale_m = std::numeric_limits<double>::infinity();
  int min_navrank = 0;
  Status Validate() const;
};

// What BestInTile would return, counted: how many, by NavRank bins of 32.
struct TileSurvey {
  static constexpr int kNavRankBins = 8;
  int64_t landmarks = 0;
  std::array<int64_t, kNavRankBins> navrank_histogram{};
};

struct SourceSummary {
  int id = 0;
  std::string path, kind, crs_name;
  double gsd_m = 0;
  int64_t landmarks = 0;  // as stored now
  std::string ingested_at;
  std::string acquisition_date;  // YYYY-MM-DD, empty when the ingest was given none
  double area_km2 = 0;           // the footprint's area on the ellipsoid
  // Landmarks by NavRank in equal bins of 0..255 (bin i: ranks 32 i .. 32 i + 31).
  static constexpr int kNavRankBins = TileSurvey::kNavRankBins;
  std::array<int64_t, kNavRankBins> navrank_histogram{};
};

struct StoreSummary {
  int schema_version = 0;
  int base_zoom = 15;
  int64_t landmarks = 0;
  int64_t tiles = 0;  // distinct base tiles holding landmarks
  std::vector<SourceSummary> sources;
  std::vector<std::pair<std::string, int64_t>> landmarks_by_kind;
  double min_lon = 0, min_lat = 0, max_lon = 0, max_lat = 0;
  double min_height = 0, max_height = 0;
  int min_navrank = 0, max_navrank = 0;
  double mean_navrank = 0;
  int64_t table_bytes = 0;
};

class LandmarkStore {
 public:
  // Reads store settings and prepares statements; the schema must be migrated. Sets the
  // connection's plan_cache_mode to force_custom_plan (see landmark_store.cc for why).
  static StatusOr<LandmarkStore> Open(Connection& conn);

  int base_zoom() const { return base_zoom_; }

  // The k best of a tile at any zoom. At the base zoom this is one range scan of
  // landmarks_tile_rank_idx in NavRank order; a coarser tile is one range over its
  // descendants' ids; a finer tile is its base tile cut to the tile's bounds.
  StatusOr<LandmarkSet> BestInTile(const common::TileId& tile, const LandmarkFilter& filter);
  // Landmarks inside a box (degrees). A box with min_lon > max_lon crosses the antimeridian.
  StatusOr<LandmarkSet> InBox(const common::LonLatBox& box, const LandmarkFilter& filter);
  // Landmarks inside a polygon given as a (lon, lat) ring in degrees; closing it is optional.
  StatusOr<LandmarkSet> InPolygon(const std::vector<std::pair<double, double>>& ring,
                                  const LandmarkFilter& filter);
  // BestInTile's answer counted, not read out (for coverage maps and preload plans): one
  // scan of the same rows, returning 8 numbers instead of k landmarks.
  StatusOr<TileSurvey> SurveyTile(const common::TileId& tile, const LandmarkFilter& filter);
  // EXPLAIN (ANALYZE) of the query BestInTile runs, for tests and tuning.
  StatusOr<std::string> ExplainBestInTile(const common::TileId& tile, const LandmarkFilter& filter);

  StatusOr<StoreSummary> Summary();

 private:
  LandmarkStore(Connection& conn, int base_zoom) : conn_(&conn), base_zoom_(base_zoom) {}
  struct Plan {
    std::string statement;
    Params params;
  };
  StatusOr<Plan> PlanBestInTile(const common::TileId& tile, const LandmarkFilter& filter) const;
  StatusOr<LandmarkSet> Run(const Plan& plan, const LandmarkFilter& filter);

  Connection* conn_;
  int base_zoom_;
};

}  // namespace navmark::server::store
