#include "server/service/tile_service.h"

#include <google/protobuf/io/coded_stream.h>

#include <algorithm>
#include <map>
#include <thread>

#include "common/log.h"
#include "common/tiles.h"
#include "digest/sha256.h"
#include "server/service/call_log.h"
#include "server/service/grpc_status.h"
#include "server/service/request_checks.h"
#include "server/store/tile_queries.h"

namespace navmark::server::service {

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
  auto reply = Reply(req, ctx->deadline());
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
  return "\"" + digest::Sha256Hex(key).substr(0, 24) + "\"";
}

namespace {

grpc::Slice Serialised(const v1::GetTileResponse& r) {
  grpc::Slice out(r.ByteSizeLong());
  r.SerializeWithCachedSizesToArray(const_cast<uint8_t*>(out.begin()));
  return out;
}

}  // namespace

common::StatusOr<grpc::Slice> TileServiceImpl::Reply(
    const v1::GetTileRequest& req, std::chrono::system_clock::time_point deadline) {
  NAVMARK_ASSIGN_OR_RETURN(const TileRequest one, CheckTileRequest(req, config_));
  // A replica first; another one if it failed (it is skipped for a while); then the primary.
  // If the primary cannot be reached either (it died or hangs, and a failover is under way),
  // the replicas once more: by then the position sampler has noticed, and they serve through
  // the failover against the last position it took.
  //
  // With replicas (a highly available store), a read that nothing can answer yet waits and asks
  // again, until a second before the caller's deadline and for at most 10 s: in the seconds of
  // a failover there can be no node at all to answer (the primary dead, the standby being
  // promoted not yet writable, the other one restarting to follow it), and a slower read is
  // better than a failed one.
  const auto until = std::min(std::chrono::system_clock::now() + std::chrono::seconds(10),
                              deadline - std::chrono::seconds(1));
  while (true) {
    if (auto reply = ReplyOnReplica(one, req, /*tries=*/2)) return std::move(*reply);
    auto on_primary = ReplyOnPrimary(one, req, deadline);
    if (on_primary.ok() || on_primary.status().code() != common::StatusCode::kUnavailable)
      return on_primary;
    if (auto reply = ReplyOnReplica(one, req, /*tries=*/2)) return std::move(*reply);
    constexpr auto kPause = std::chrono::milliseconds(100);
    if (!replicas_ || std::chrono::system_clock::now() + kPause >= until) return on_primary;
    std::this_thread::sleep_for(kPause);
  }
}

common::StatusOr<ConnectionPool::Lease> TileServiceImpl::AcquireForRead(
    std::chrono::system_clock::time_point deadline) {
  // No longer than the caller's deadline less a second, and at most 10 s; and, with replicas,
  // only while the primary answers: when every connection hangs on a stopped primary, the
  // replicas answer instead, and they need that second.
  const auto until = std::min(std::chrono::system_clock::now() + std::chrono::seconds(10),
                              deadline - std::chrono::seconds(1));
  const auto unanswered = common::Unavailable("the primary landmark store does not answer")
                              .WithPublicMessage("the landmark store is failing over; retry");
  while (true) {
    if (replicas_ && !replicas_->PrimaryAnswers()) return unanswered;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        until - std::chrono::system_clock::now());
    const auto slice = std::clamp(left, std::chrono::milliseconds(0),
                                  std::chrono::milliseconds(replicas_ ? 200 : 10000));
    auto lease = pool_.Acquire(slice);
    if (lease.ok() || left <= slice) return lease;
  }
}

std::optional<grpc::Slice> TileServiceImpl::ReplyOnReplica(const TileRequest& one,
                                                           const v1::GetTileRequest& req,
                                                           int tries) {
  if (!replicas_) return std::nullopt;
  for (int t = 0; t < tries; ++t) {
    auto read = replicas_->AcquireFresh();
    if (!read) return std::nullopt;
    auto r = ReplyOn(read->lease, one, req, /*on_replica=*/true);
    if (r.ok()) {
      if (r->has_value()) return std::move(**r);
      return std::nullopt;  // only the primary may answer this one (ReplyOn says why)
    }
    // Whatever the replica's trouble (gone, hung, a query cancelled by recovery), another
    // database answers; the caller's own mistakes were refused before any was asked.
    common::log::Warn("replica_read_failed", {{"error", r.status().message()}});
    replicas_->Failed(read->replica);
  }
  return std::nullopt;
}

common::StatusOr<grpc::Slice> TileServiceImpl::ReplyOnPrimary(
    const TileRequest& one, const v1::GetTileRequest& req,
    std::chrono::system_clock::time_point deadline) {
  NAVMARK_ASSIGN_OR_RETURN(auto lease, AcquireForRead(deadline));
  NAVMARK_ASSIGN_OR_RETURN(auto reply, ReplyOn(lease, one, req, /*on_replica=*/false));
  return std::move(*reply);
}

common::StatusOr<std::optional<grpc::Slice>> TileServiceImpl::ReplyOn(ConnectionPool::Lease& lease,
                                                                      const TileRequest& one,
                                                                      const v1::GetTileRequest& req,
                                                                      bool on_replica) {
  const common::TileId& tile = one.tile;
  const store::LandmarkFilter& filter = one.filter;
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
    if (held(etag)) return std::optional<grpc::Slice>(Serialised(resp));
    // A replica whose state differs from the one the client holds may be older than it (an
    // etag does not say which is newer): only the primary may answer with another state.
    if (on_replica && !req.if_none_match().empty()) return std::optional<grpc::Slice>();
    if (auto kept = replies_.Find(etag)) return std::optional<grpc::Slice>(std::move(*kept));
  }
  store::Transaction tx(lease.conn());
  // One snapshot for the version and the landmarks, so the etag describes what is sent (the
  // tile may have changed since the fast path read its etag).
  NAVMARK_RETURN_IF_ERROR(tx.Begin("ISOLATION LEVEL REPEATABLE READ READ ONLY"));
  NAVMARK_ASSIGN_OR_RETURN(const std::string etag, Etag(lease, tile, req.query()));
  if (held(etag)) {
    NAVMARK_RETURN_IF_ERROR(tx.Commit());
    return std::optional<grpc::Slice>(Serialised(resp));
  }
  if (on_replica && !req.if_none_match().empty()) return std::optional<grpc::Slice>();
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
  return std::optional<grpc::Slice>(std::move(bytes));
}

common::Status TileServiceImpl::Survey(const v1::GetTileRequest& req, v1::TileSurvey* out) {
  NAVMARK_ASSIGN_OR_RETURN(const TileRequest one, CheckTileRequest(req, config_));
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
  NAVMARK_ASSIGN_OR_RETURN(RegionPlan plan, PlanRegionShape(req, config_, cancelled));
  if (plan.polygon_wkt.empty()) return std::move(plan.tiles);
  // PostGIS decides which candidate tiles the polygon touches.
  std::vector<common::LonLatBox> boxes;
  boxes.reserve(plan.tiles.size());
  for (const auto& c : plan.tiles) boxes.push_back(common::TileBounds(c));
  NAVMARK_ASSIGN_OR_RETURN(auto lease, pool_.Acquire());
  NAVMARK_ASSIGN_OR_RETURN(const std::vector<int> hit,
                           store::BoxesTouchingPolygon(lease.conn(), plan.polygon_wkt, boxes));
  std::vector<common::TileId> out;
  for (int i : hit) out.push_back(plan.tiles[size_t(i)]);
  return out;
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
        NAVMARK_ASSIGN_OR_RETURN(const grpc::Slice tile, Reply(one, ctx->deadline()));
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
