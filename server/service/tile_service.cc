#include "server/service/tile_service.h"

#include <google/protobuf/io/coded_stream.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "common/number_text.h"
#include "common/region.h"
#include "common/tiles.h"
#include "geodata/checksum.h"
#include "server/service/call_log.h"
#include "server/service/grpc_status.h"
#include "server/store/tile_queries.h"

namespace navmark::server::service {
namespace {

common::StatusOr<store::LandmarkFilter> FilterFrom(const v1::TileQuery& q, const ServiceConfig& c) {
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

}  // namespace

grpc::Status TileServiceImpl::GetTileBytes(grpc::ServerContext* ctx, TileReplyStream* stream) {
  CallLog log("GetTile");
  auto who = tokens_.Authorize(*ctx, {Role::kPlanner, Role::kAircraft}, "GetTile");
  if (!who.ok()) return log.Done(ToGrpc(who.status()));
  log.set_caller(who->name);
  v1::GetTileRequest req;
  if (!stream->Read(&req)) {
    return log.Done(grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                                 "the request is not a navmark.v1.GetTileRequest"));
  }
  auto reply = Reply(req);
  if (!reply.ok()) return log.Done(ToGrpc(reply.status()));
  if (auto fits = FitsReplyLimit(reply->size()); !fits.ok()) return log.Done(ToGrpc(fits));
  if (!stream->Write(grpc::ByteBuffer(&*reply, 1))) {
    return log.Done(grpc::Status(grpc::StatusCode::CANCELLED, "the client went away"));
  }
  return log.Done(grpc::Status::OK);
}

common::Status TileServiceImpl::FitsReplyLimit(size_t bytes) const {
  if (static_cast<int64_t>(bytes) <= config_.max_reply_bytes) return common::OkStatus();
  return common::Status(common::StatusCode::kResourceExhausted,
                        "the tile's reply is " + std::to_string(bytes) +
                            " bytes, over this server's " +
                            std::to_string(config_.max_reply_bytes) +
                            "-byte message limit; ask for fewer landmarks (query.k) or a smaller "
                            "tile");
}

common::StatusOr<TileServiceImpl::TileRequest> TileServiceImpl::Parse(
    const v1::GetTileRequest& req) const {
  if (!req.has_tile()) return common::InvalidArgument("tile is required");
  const common::TileId tile{static_cast<int>(req.tile().z()), req.tile().x(), req.tile().y()};
  if (req.tile().z() > static_cast<uint32_t>(common::kMaxTileZoom)) {
    return common::InvalidArgument("tile zoom " + std::to_string(req.tile().z()) +
                                   " is out of range [0, 30]");
  }
  NAVMARK_RETURN_IF_ERROR(common::ValidateTile(tile));
  NAVMARK_ASSIGN_OR_RETURN(const auto filter, FilterFrom(req.query(), config_));
  return TileRequest{tile, filter};
}

// The etag names the tile, the query and the versions of the base tiles it draws on, read in
// the caller's snapshot, so that it describes what that snapshot sends.
common::StatusOr<std::string> TileServiceImpl::Etag(ConnectionPool::Lease& lease,
                                                    const common::TileId& tile,
                                                    const v1::TileQuery& query) {
  const int base = lease.store().base_zoom();
  const common::TileId at_base = tile.z >= base ? common::ParentTile(tile, base) : tile;
  const auto range = common::DescendantRange(at_base, std::max(base, at_base.z));
  NAVMARK_ASSIGN_OR_RETURN(const store::TileVersion v, store::VersionOfTiles(lease.conn(), range));
  const std::string key = common::ToString(tile) + "|" + query.SerializeAsString() + "|" +
                          std::to_string(v.sum) + "|" + std::to_string(v.tiles);
  return "\"" + geodata::Sha256Hex(key).substr(0, 24) + "\"";
}

namespace {

grpc::Slice Serialised(const v1::GetTileResponse& r) {
  grpc::Slice out(r.ByteSizeLong());
  r.SerializeWithCachedSizesToArray(const_cast<uint8_t*>(out.begin()));
  return out;
}

}  // namespace

common::StatusOr<grpc::Slice> TileServiceImpl::Reply(const v1::GetTileRequest& req) {
  NAVMARK_ASSIGN_OR_RETURN(const TileRequest one, Parse(req));
  const common::TileId& tile = one.tile;
  const store::LandmarkFilter& filter = one.filter;
  NAVMARK_ASSIGN_OR_RETURN(auto lease, pool_.Acquire());
  v1::GetTileResponse resp;
  *resp.mutable_tile() = req.tile();
  // The client already holds this state of the tile: a "not modified" reply.
  auto held = [&](const std::string& etag) {
    if (req.if_none_match().empty() || req.if_none_match() != etag) return false;
    resp.set_etag(etag);
    resp.set_not_modified(true);
    return true;
  };
  // The fast path, one statement: the current etag, then a 304 or the reply kept under it.
  // A single statement sees one committed state, and an etag names exactly one state of the
  // tile (and the tile and query themselves), so what is kept under it is that state's reply.
  {
    NAVMARK_ASSIGN_OR_RETURN(const std::string etag, Etag(lease, tile, req.query()));
    if (held(etag)) return Serialised(resp);
    if (auto kept = replies_.Find(etag)) return std::move(*kept);
  }
  store::Transaction tx(lease.conn());
  // One snapshot for the version and the landmarks, so the etag describes what is sent (the
  // tile may have changed since the fast path read its etag).
  NAVMARK_RETURN_IF_ERROR(tx.Begin("ISOLATION LEVEL REPEATABLE READ READ ONLY"));
  NAVMARK_ASSIGN_OR_RETURN(const std::string etag, Etag(lease, tile, req.query()));
  if (held(etag)) {
    NAVMARK_RETURN_IF_ERROR(tx.Commit());
    return Serialised(resp);
  }
  resp.set_etag(etag);
  NAVMARK_ASSIGN_OR_RETURN(auto set, lease.store().BestInTile(tile, filter));
  NAVMARK_RETURN_IF_ERROR(tx.Commit());
  auto* c = resp.mutable_landmarks();
  c->mutable_id()->Assign(set.id.begin(), set.id.end());
  c->mutable_lat_deg()->Assign(set.lat_deg.begin(), set.lat_deg.end());
  c->mutable_lon_deg()->Assign(set.lon_deg.begin(), set.lon_deg.end());
  c->mutable_height_m()->Assign(set.height_m.begin(), set.height_m.end());
  c->mutable_abs_scale_m()->Assign(set.abs_scale_m.begin(), set.abs_scale_m.end());
  c->mutable_orientation_deg()->Assign(set.orientation_deg.begin(), set.orientation_deg.end());
  c->mutable_response()->Assign(set.response.begin(), set.response.end());
  c->set_navrank(std::string(set.navrank.begin(), set.navrank.end()));
  c->mutable_sigma_h_m()->Assign(set.sigma_h_m.begin(), set.sigma_h_m.end());
  c->mutable_sigma_v_m()->Assign(set.sigma_v_m.begin(), set.sigma_v_m.end());
  c->mutable_source_id()->Assign(set.source_id.begin(), set.source_id.end());
  c->set_descriptor_bytes(static_cast<uint32_t>(set.descriptor_bytes));
  c->set_descriptors(std::string(set.descriptors.begin(), set.descriptors.end()));
  grpc::Slice bytes = Serialised(resp);
  replies_.Insert(etag, bytes);
  return bytes;
}

common::Status TileServiceImpl::Survey(const v1::GetTileRequest& req, v1::TileSurvey* out) {
  NAVMARK_ASSIGN_OR_RETURN(const TileRequest one, Parse(req));
  NAVMARK_ASSIGN_OR_RETURN(auto lease, pool_.Acquire());
  store::Transaction tx(lease.conn());
  NAVMARK_RETURN_IF_ERROR(tx.Begin("ISOLATION LEVEL REPEATABLE READ READ ONLY"));
  NAVMARK_ASSIGN_OR_RETURN(const std::string etag, Etag(lease, one.tile, req.query()));
  NAVMARK_ASSIGN_OR_RETURN(const store::TileSurvey counted,
                           lease.store().SurveyTile(one.tile, one.filter));
  NAVMARK_RETURN_IF_ERROR(tx.Commit());
  *out->mutable_tile() = req.tile();
  out->set_etag(etag);
  out->set_held_current(!req.if_none_match().empty() && req.if_none_match() == etag);
  out->set_landmarks(static_cast<uint32_t>(counted.landmarks));
  for (int64_t n : counted.navrank_histogram) out->add_navrank_histogram(static_cast<uint32_t>(n));
  // Per landmark: lat, lon, height (8 bytes each); scale, orientation, response, two sigmas (4
  // each); NavRank (1); source id (1 for ids under 128); id (5 for ids under 2^35); the
  // descriptor. Plus the tile and etag.
  const uint64_t per =
      3 * 8 + 5 * 4 + 1 + 1 + 5 + static_cast<uint64_t>(common::Info(one.filter.kind).bytes);
  out->set_reply_bytes(counted.landmarks ? 64 + per * static_cast<uint64_t>(counted.landmarks)
                                         : 48);
  return common::OkStatus();
}

common::StatusOr<std::vector<common::TileId>> TileServiceImpl::PlanRegion(
    const v1::StreamRegionRequest& req, const std::function<bool()>& cancelled) {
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
      return common::TilesInBox({b.west(), b.south(), b.east(), b.north()}, z);
    }
    case v1::StreamRegionRequest::kCorridor: {
      std::vector<common::LonLat> line;
      for (const auto& p : req.corridor().line()) line.emplace_back(p.lon(), p.lat());
      common::PlanLimits limits;
      // Never more work than a region this server would stream, with room for the margin.
      limits.max_candidate_tiles = std::max<uint64_t>(100000, config_.max_region_tiles * 20ull);
      limits.cancelled = cancelled;
      return common::TilesAlongCorridor(line, req.corridor().width_m(), z, limits);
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
      NAVMARK_ASSIGN_OR_RETURN(auto candidates, common::TilesInBox(box, z));
      if (candidates.size() > config_.max_region_tiles * 4ull) {
        return common::Status(common::StatusCode::kResourceExhausted, "the polygon is too large");
      }
      // PostGIS decides which candidate tiles the polygon touches.
      std::vector<common::LonLatBox> boxes;
      boxes.reserve(candidates.size());
      for (const auto& c : candidates) boxes.push_back(common::TileBounds(c));
      NAVMARK_ASSIGN_OR_RETURN(auto lease, pool_.Acquire());
      NAVMARK_ASSIGN_OR_RETURN(const std::vector<int> hit,
                               store::BoxesTouchingPolygon(lease.conn(), wkt, boxes));
      std::vector<common::TileId> out;
      for (int i : hit) out.push_back(candidates[size_t(i)]);
      return out;
    }
    default:
      return common::InvalidArgument("give a region: bbox, corridor or polygon");
  }
}

grpc::Status TileServiceImpl::WalkRegion(
    grpc::ServerContext* ctx, const v1::StreamRegionRequest& req, const std::string& rpc,
    const std::function<common::Status(const v1::GetTileRequest&, uint32_t index, uint32_t total,
                                       const std::string& resume_token)>& emit) {
  CallLog log(rpc.c_str());
  auto who = tokens_.Authorize(*ctx, {Role::kPlanner, Role::kAircraft}, rpc.c_str());
  if (!who.ok()) return log.Done(ToGrpc(who.status()));
  log.set_caller(who->name);
  auto tiles = PlanRegion(req, [ctx] { return ctx->IsCancelled(); });
  if (!tiles.ok()) return log.Done(ToGrpc(tiles.status()));
  if (tiles->size() > config_.max_region_tiles) {
    return log.Done(ToGrpc(common::Status(common::StatusCode::kResourceExhausted,
                                          "the region has " + std::to_string(tiles->size()) +
                                              " tiles at zoom " + std::to_string(req.zoom()) +
                                              "; this server streams at most " +
                                              std::to_string(config_.max_region_tiles) +
                                              ": split the region or use a coarser zoom")));
  }
  // The token names the RPC, the region and query (not the held tiles) and the next index.
  v1::StreamRegionRequest identity = req;
  identity.clear_held();
  identity.clear_resume_token();
  const std::string request = rpc + "|" + identity.SerializeAsString();
  size_t start = 0;
  if (!req.resume_token().empty()) {
    auto index = resume_.Parse(req.resume_token(), request);
    if (!index.ok()) return log.Done(ToGrpc(index.status()));
    start = *index;
    if (start > tiles->size())
      return log.Done(ToGrpc(common::InvalidArgument("the resume token is past the end")));
  }
  std::map<std::string, std::string> held;
  for (const auto& h : req.held()) {
    held[std::to_string(h.tile().z()) + "/" + std::to_string(h.tile().x()) + "/" +
         std::to_string(h.tile().y())] = h.etag();
  }
  for (size_t i = start; i < tiles->size(); ++i) {
    if (ctx->IsCancelled())
      return log.Done(grpc::Status(grpc::StatusCode::CANCELLED, "the client went away"));
    const auto& t = (*tiles)[i];
    v1::GetTileRequest one;
    one.mutable_tile()->set_z(t.z), one.mutable_tile()->set_x(t.x), one.mutable_tile()->set_y(t.y);
    *one.mutable_query() = req.query();
    if (auto it = held.find(common::ToString(t)); it != held.end())
      one.set_if_none_match(it->second);
    const auto s = emit(one, static_cast<uint32_t>(i), static_cast<uint32_t>(tiles->size()),
                        resume_.Make(request, static_cast<uint32_t>(i + 1)));
    if (!s.ok()) {
      if (s.code() == common::StatusCode::kCancelled)
        return log.Done(grpc::Status(grpc::StatusCode::CANCELLED, "the stream was cut"));
      return log.Done(ToGrpc(s));
    }
  }
  return log.Done(grpc::Status::OK);
}

grpc::Status TileServiceImpl::StreamRegionBytes(grpc::ServerContext* ctx,
                                                RegionTileStream* stream) {
  v1::StreamRegionRequest req;
  if (!stream->Read(&req)) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                        "the request is not a navmark.v1.StreamRegionRequest");
  }
  return WalkRegion(
      ctx, req, "StreamRegion",
      [&](const v1::GetTileRequest& one, uint32_t index, uint32_t total,
          const std::string& token) -> common::Status {
        NAVMARK_ASSIGN_OR_RETURN(const grpc::Slice tile, Reply(one));
        // RegionTile field 1 (tile) as length-delimited bytes, then its other fields.
        uint8_t head[1 + 5];
        head[0] = (1 << 3) | 2;
        const uint8_t* head_end = google::protobuf::io::CodedOutputStream::WriteVarint32ToArray(
            static_cast<uint32_t>(tile.size()), head + 1);
        v1::RegionTile rest;
        rest.set_index(index);
        rest.set_total(total);
        rest.set_resume_token(token);
        const std::string tail = rest.SerializeAsString();
        const grpc::Slice parts[3] = {grpc::Slice(head, static_cast<size_t>(head_end - head)), tile,
                                      grpc::Slice(tail)};
        NAVMARK_RETURN_IF_ERROR(
            FitsReplyLimit(parts[0].size() + parts[1].size() + parts[2].size()));
        if (!stream->Write(grpc::ByteBuffer(parts, 3)))
          return common::Cancelled("the stream was cut");
        return common::OkStatus();
      });
}

grpc::Status TileServiceImpl::SurveyRegion(grpc::ServerContext* ctx,
                                           const v1::StreamRegionRequest* req,
                                           grpc::ServerWriter<v1::TileSurvey>* writer) {
  return WalkRegion(ctx, *req, "SurveyRegion",
                    [&](const v1::GetTileRequest& one, uint32_t index, uint32_t total,
                        const std::string& token) -> common::Status {
                      v1::TileSurvey out;
                      NAVMARK_RETURN_IF_ERROR(Survey(one, &out));
                      out.set_index(index);
                      out.set_total(total);
                      out.set_resume_token(token);
                      if (!writer->Write(out)) return common::Cancelled("the stream was cut");
                      return common::OkStatus();
                    });
}

}  // namespace navmark::server::service
