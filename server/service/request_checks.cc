#include "server/service/request_checks.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>

#include "common/number_text.h"
#include "common/region.h"
#include "digest/sha256.h"

namespace navmark::server::service {
namespace {

constexpr uint32_t kMaxQueriesPerLandmark = 864000;  // a day of frames at 10 Hz

bool ValidFlightId(const std::string& id) {
  if (id.empty() || id.size() > 128) return false;
  for (unsigned char c : id) {
    if (!std::isalnum(c) && c != '.' && c != '_' && c != ':' && c != '-') return false;
  }
  return true;
}

}  // namespace

common::StatusOr<store::LandmarkFilter> CheckTileQuery(const v1::TileQuery& q,
                                                       const ServiceConfig& c) {
  store::LandmarkFilter f;
  if (q.kind() == v1::DESCRIPTOR_KIND_UNSPECIFIED) {
    return common::InvalidArgument(
        "query.kind is required: one of DESCRIPTOR_KIND_BRISK, _ORB, "
        "_AKAZE, _SIFT, _TEMPLATE");
  }
  auto kind = common::DescriptorKindFromId(q.kind());
  if (!kind.ok()) return kind.status();
  f.kind = *kind;
  if (q.k() == 0) return common::InvalidArgument("query.k must be at least 1");
  if (q.k() > c.max_k) {
    return common::Status(common::StatusCode::kResourceExhausted,
                          "query.k = " + std::to_string(q.k()) +
                              " is over this server's limit of " + std::to_string(c.max_k) +
                              " landmarks per tile: ask for fewer, or for finer tiles");
  }
  f.limit = q.k();
  if (!std::isfinite(q.max_scale_m()) || !std::isfinite(q.min_scale_m())) {
    return common::InvalidArgument(
        "query scale window must be finite numbers (got NaN or infinity)");
  }
  f.min_scale_m = q.min_scale_m();
  f.max_scale_m = q.max_scale_m() > 0 ? q.max_scale_m() : std::numeric_limits<double>::infinity();
  if (q.min_navrank() > 255) return common::InvalidArgument("query.min_navrank must be 0-255");
  f.min_navrank = static_cast<int>(q.min_navrank());
  NAVMARK_RETURN_IF_ERROR(f.Validate());
  return f;
}

common::StatusOr<TileRequest> CheckTileRequest(const v1::GetTileRequest& req,
                                               const ServiceConfig& config) {
  if (!req.has_tile()) return common::InvalidArgument("tile is required");
  const common::TileId tile{static_cast<int>(req.tile().z()), req.tile().x(), req.tile().y()};
  if (req.tile().z() > static_cast<uint32_t>(common::kMaxTileZoom)) {
    return common::InvalidArgument("tile zoom " + std::to_string(req.tile().z()) +
                                   " is out of range [0, 30]");
  }
  NAVMARK_RETURN_IF_ERROR(common::ValidateTile(tile));
  NAVMARK_ASSIGN_OR_RETURN(const auto filter, CheckTileQuery(req.query(), config));
  return TileRequest{tile, filter};
}

common::StatusOr<RegionPlan> PlanRegionShape(const v1::StreamRegionRequest& req,
                                             const ServiceConfig& config,
                                             const std::function<bool()>& cancelled) {
  const int z = static_cast<int>(req.zoom());
  if (z < 1 || z > common::kMaxTileZoom) {
    return common::InvalidArgument("zoom must be 1-30 (the store's base zoom is the usual choice)");
  }
  switch (req.region_case()) {
    case v1::StreamRegionRequest::kBbox: {
      const auto& b = req.bbox();
      for (double v : {b.west(), b.south(), b.east(), b.north()}) {
        if (!std::isfinite(v))
          return common::InvalidArgument("bbox coordinates must be finite numbers");
      }
      // Refused before it is listed when larger than this server streams.
      NAVMARK_ASSIGN_OR_RETURN(auto tiles,
                               common::TilesInBox({b.west(), b.south(), b.east(), b.north()}, z,
                                                  config.max_region_tiles));
      return RegionPlan{std::move(tiles), ""};
    }
    case v1::StreamRegionRequest::kCorridor: {
      std::vector<common::LonLat> line;
      for (const auto& p : req.corridor().line()) line.emplace_back(p.lon(), p.lat());
      common::PlanLimits limits;
      // Never more work than a region this server would stream, with room for the margin.
      limits.max_candidate_tiles = config.max_region_tiles * 20ull;
      limits.cancelled = cancelled;
      NAVMARK_ASSIGN_OR_RETURN(
          auto tiles, common::TilesAlongCorridor(line, req.corridor().width_m(), z, limits));
      return RegionPlan{std::move(tiles), ""};
    }
    case v1::StreamRegionRequest::kPolygon: {
      const auto& ring = req.polygon().ring();
      if (ring.size() > 100000) {
        return common::InvalidArgument("a polygon may have at most 100,000 points");
      }
      // The ring without a closing repeat of its first point, checked before PostGIS sees it.
      std::vector<common::LonLat> pts;
      for (int i = 0; i < ring.size(); ++i) {
        NAVMARK_RETURN_IF_ERROR(common::ValidateLonLat(ring[i].lon(), ring[i].lat(),
                                                       "polygon point " + std::to_string(i + 1)));
        pts.emplace_back(ring[i].lon(), ring[i].lat());
      }
      if (pts.size() > 1 && pts.front() == pts.back()) pts.pop_back();
      auto sorted = pts;
      std::sort(sorted.begin(), sorted.end());
      const auto distinct = std::unique(sorted.begin(), sorted.end()) - sorted.begin();
      if (distinct < 3) {
        return common::InvalidArgument("a polygon needs at least 3 distinct points; this one has " +
                                       std::to_string(distinct));
      }
      double twice_area = 0;  // shoelace, in square degrees
      for (size_t i = 0; i < pts.size(); ++i) {
        const auto& a = pts[i];
        const auto& b = pts[(i + 1) % pts.size()];
        twice_area += (a.first - pts[0].first) * (b.second - pts[0].second) -
                      (b.first - pts[0].first) * (a.second - pts[0].second);
      }
      if (twice_area == 0) {
        return common::InvalidArgument("the polygon has no area (its points are on one line)");
      }
      common::LonLatBox box{180, 90, -180, -90};
      std::string wkt = "POLYGON((";
      for (size_t i = 0; i <= pts.size(); ++i) {
        const auto& p = pts[i % pts.size()];
        box.min_lon = std::min(box.min_lon, p.first), box.max_lon = std::max(box.max_lon, p.first);
        box.min_lat = std::min(box.min_lat, p.second),
        box.max_lat = std::max(box.max_lat, p.second);
        wkt += (i ? "," : "") + common::ExactText(p.first) + " " + common::ExactText(p.second);
      }
      wkt += "))";
      const uint64_t max_candidates = config.max_region_tiles * 4ull;
      auto candidates = common::TilesInBox(box, z, max_candidates);
      if (candidates.status().code() == common::StatusCode::kResourceExhausted) {
        return common::Status(common::StatusCode::kResourceExhausted,
                              "the polygon's bounding box covers more than " +
                                  std::to_string(max_candidates) + " tiles at zoom " +
                                  std::to_string(z) + ": split it or use a coarser zoom");
      }
      if (!candidates.ok()) return candidates.status();
      return RegionPlan{std::move(candidates).value(), std::move(wkt)};
    }
    default:
      return common::InvalidArgument("give a region: bbox, corridor or polygon");
  }
}

common::StatusOr<std::string> CheckUploadBatch(const v1::UploadBatchRequest& req,
                                               const ServiceConfig& config) {
  if (!ValidFlightId(req.flight_id())) {
    return common::InvalidArgument(
        "flight_id must be 1-128 characters of letters, digits and ._:-");
  }
  const auto& c = req.counts();
  const int n = c.landmark_id_size();
  if (n == 0) return common::InvalidArgument("the batch counts no landmarks");
  if (c.queried_size() != n || c.inliers_size() != n || c.outliers_size() != n) {
    return common::InvalidArgument(
        "counts columns differ in length: landmark_id " + std::to_string(n) + ", queried " +
        std::to_string(c.queried_size()) + ", inliers " + std::to_string(c.inliers_size()) +
        ", outliers " + std::to_string(c.outliers_size()));
  }
  if (n > config.max_batch_landmarks) {
    return common::Status(common::StatusCode::kResourceExhausted,
                          "the batch counts " + std::to_string(n) +
                              " landmarks; this server takes " + "at most " +
                              std::to_string(config.max_batch_landmarks) + " per batch: split it");
  }
  // Canonical text of the batch: its identity for "same batch again" versus "other content".
  digest::Sha256 h;
  for (int i = 0; i < n; ++i) {
    // A landmark is queried at most once per frame: more than a day of frames at 10 Hz in
    // one batch is a client's bug, and would swamp the landmark's NavRank for good.
    if (c.queried(i) > kMaxQueriesPerLandmark) {
      return common::InvalidArgument(
          "landmark " + std::to_string(c.landmark_id(i)) + " is counted as queried " +
          std::to_string(c.queried(i)) + " times in one batch; at most " +
          std::to_string(kMaxQueriesPerLandmark) +
          " (one per frame of a day at 10 Hz) are plausible. Nothing was applied.");
    }
    // I and O are disjoint subsets of Q in each frame (eq. 75-79), so m(I) + m(O) <= m(Q).
    if (static_cast<uint64_t>(c.inliers(i)) + c.outliers(i) > c.queried(i)) {
      return common::InvalidArgument(
          "landmark " + std::to_string(c.landmark_id(i)) + " has " + std::to_string(c.inliers(i)) +
          " inliers + " + std::to_string(c.outliers(i)) + " outliers but was queried only " +
          std::to_string(c.queried(i)) + " times");
    }
    h.Update(std::to_string(c.landmark_id(i)) + ":" + std::to_string(c.queried(i)) + ":" +
             std::to_string(c.inliers(i)) + ":" + std::to_string(c.outliers(i)) + ";");
  }
  return h.HexDigest();
}

common::StatusOr<CorrectionsPage> CheckListCorrections(const v1::ListCorrectionsRequest& req) {
  CorrectionsPage out;
  // The page token is the last id listed, in decimal.
  const std::string& token = req.page_token();
  if (!token.empty()) {
    if (token.size() > 10 || token.find_first_not_of("0123456789") != std::string::npos) {
      return common::InvalidArgument(
          "the page token is not one this server made: pass next_page_token unchanged");
    }
    out.after = std::stoll(token);
  }
  if (req.page_size() > 1000) {
    return common::InvalidArgument("page_size may be at most 1000");
  }
  out.size = req.page_size() == 0 ? 100 : static_cast<int>(req.page_size());
  return out;
}

common::StatusOr<store::CorrectionSpec> CheckApplyCorrection(
    const v1::ApplyCorrectionRequest& req) {
  // Ids are int4 in the store; a larger one names no source.
  if (req.source_id() > uint32_t(std::numeric_limits<int32_t>::max())) {
    return common::NotFound("there is no reference source " + std::to_string(req.source_id()) +
                            " (`navmark db summary` lists them)");
  }
  store::CorrectionSpec spec;
  if (req.has_region()) {
    const auto& r = req.region();
    spec.region = common::LonLatBox{r.west(), r.south(), r.east(), r.north()};
  }
  spec.source_id = static_cast<int>(req.source_id());
  spec.bias_ned = {req.bias_north_m(), req.bias_east_m(), req.bias_down_m()};
  spec.origin = req.origin();
  return store::CheckCorrection(std::move(spec));
}

common::StatusOr<int> CheckUndoCorrection(const v1::UndoCorrectionRequest& req) {
  if (req.id() == 0 || req.id() > uint32_t(std::numeric_limits<int32_t>::max())) {
    return common::NotFound("there is no correction " + std::to_string(req.id()) +
                            " (`navmark corrections list` lists them)");
  }
  return static_cast<int>(req.id());
}

common::StatusOr<bool> CheckRecomputeNavRank(const v1::RecomputeNavRankRequest& req) {
  switch (req.scope()) {
    case v1::RecomputeNavRankRequest::SCOPE_UNSPECIFIED:
    case v1::RecomputeNavRankRequest::SCOPE_TOUCHED:
      return false;
    case v1::RecomputeNavRankRequest::SCOPE_ALL:
      return true;
    default:
      return common::InvalidArgument("scope " + std::to_string(req.scope()) +
                                     " is not one of SCOPE_TOUCHED, SCOPE_ALL");
  }
}

}  // namespace navmark::server::service
