// Every check of an RPC's request that needs no database: what a request must be before the
// store is asked anything. The services call these first; the fuzzers (fuzz/) call them on
// arbitrary bytes.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "common/status.h"
#include "common/tiles.h"
#include "navmark/v1/maintenance.pb.h"
#include "navmark/v1/observations.pb.h"
#include "navmark/v1/tiles.pb.h"
#include "server/service/service_config.h"
#include "server/store/corrections.h"
#include "server/store/landmark_store.h"

namespace navmark::server::service {

// A GetTile request checked: the tile exists, the query is within the server's limits.
struct TileRequest {
  common::TileId tile;
  store::LandmarkFilter filter;
};
common::StatusOr<store::LandmarkFilter> CheckTileQuery(const v1::TileQuery& query,
                                                       const ServiceConfig& config);
common::StatusOr<TileRequest> CheckTileRequest(const v1::GetTileRequest& req,
                                               const ServiceConfig& config);

// A region's tiles in stream order. For a polygon, `tiles` are the candidates of its bounding
// box and `polygon_wkt` the ring (exact decimal text) that PostGIS narrows them with; empty for
// a box or corridor, whose tiles are final. Stops (CANCELLED) when `cancelled` turns true.
struct RegionPlan {
  std::vector<common::TileId> tiles;
  std::string polygon_wkt;
};
common::StatusOr<RegionPlan> PlanRegionShape(const v1::StreamRegionRequest& req,
                                             const ServiceConfig& config,
                                             const std::function<bool()>& cancelled);

// An upload batch checked (flight id, column lengths, the batch limit, plausible counts with
// I + O <= Q, eq. 75-79); returns its checksum, the batch's identity for "same batch again".
common::StatusOr<std::string> CheckUploadBatch(const v1::UploadBatchRequest& req,
                                               const ServiceConfig& config);

// A ListCorrections page: after which correction id, and how many.
struct CorrectionsPage {
  int64_t after = 0;
  int size = 100;
};
common::StatusOr<CorrectionsPage> CheckListCorrections(const v1::ListCorrectionsRequest& req);

// An ApplyCorrection request checked (store::CheckCorrection, and a source id that is an id):
// the correction as it will be applied.
common::StatusOr<store::CorrectionSpec> CheckApplyCorrection(const v1::ApplyCorrectionRequest& req);

// An UndoCorrection request's correction id (1 .. 2^31 - 1; others name no correction).
common::StatusOr<int> CheckUndoCorrection(const v1::UndoCorrectionRequest& req);

// A RecomputeNavRank request's scope: true for every landmark, false for those touched.
common::StatusOr<bool> CheckRecomputeNavRank(const v1::RecomputeNavRankRequest& req);

}  // namespace navmark::server::service
