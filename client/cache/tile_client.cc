#include "client/cache/tile_client.h"

#include <grpcpp/client_context.h>

#include <chrono>

namespace navmark::client::cache {
namespace {
int64_t NowUnix() {
  return std::chrono::duration_cast<std::chrono::seconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}
bool LinkProblem(grpc::StatusCode c) {
  return c == grpc::StatusCode::UNAVAILABLE || c == grpc::StatusCode::DEADLINE_EXCEEDED;
}
}  // namespace

TileClient::TileClient(std::shared_ptr<grpc::Channel> channel, std::string token, TileCache* cache,
                       std::chrono::milliseconds deadline)
    : stub_(channel ? v1::TileService::NewStub(channel) : nullptr),
      token_(std::move(token)),
      cache_(cache),
      deadline_(deadline) {}

common::StatusOr<FetchedTile> TileClient::Get(const common::TileId& tile, const v1::TileQuery& q,
                                              FetchPolicy policy) {
  NAVMARK_RETURN_IF_ERROR(common::ValidateTile(tile));
  FetchedTile out;
  auto cached = cache_->Get(tile, q);
  const bool have = cached.ok();
  if (!have && cached.status().code() != common::StatusCode::kNotFound &&
      cached.status().code() != common::StatusCode::kDataLoss) {
    return cached.status();
  }
  auto from_cache = [&](bool stale) {
    out.tile = std::move(cached->response);
    out.from_cache = true;
    out.stale = stale;
    out.age_s = NowUnix() - cached->fetched_unix;
    return out;
  };
  if (have && policy == FetchPolicy::kCacheFirst) return from_cache(false);
  if (policy == FetchPolicy::kOffline || !stub_) {
    if (have) return from_cache(policy != FetchPolicy::kOffline);
    return common::NotFound("tile " + common::ToString(tile) +
                            " is not in the cache and there is no link to the server" +
                            (cached.status().code() == common::StatusCode::kDataLoss
                                 ? " (the cached copy was corrupt and has been dropped)"
                                 : ""));
  }
  v1::GetTileRequest req;
  req.mutable_tile()->set_z(tile.z);
  req.mutable_tile()->set_x(tile.x);
  req.mutable_tile()->set_y(tile.y);
  *req.mutable_query() = q;
  if (have) req.set_if_none_match(cached->response.etag());
  grpc::ClientContext ctx;
  ctx.AddMetadata("authorization", "Bearer " + token_);
  ctx.set_deadline(std::chrono::system_clock::now() + deadline_);
  v1::GetTileResponse resp;
  const grpc::Status s = stub_->GetTile(&ctx, req, &resp);
  if (!s.ok()) {
    if (have && LinkProblem(s.error_code())) return from_cache(true);
    if (LinkProblem(s.error_code())) {
      return common::Unavailable("tile " + common::ToString(tile) +
                                 " is not in the cache and the server cannot be reached (" +
                                 s.error_message() + "); retry when the link is back");
    }
    return common::Status(
        static_cast<common::StatusCode>(s.error_code()),
        "server refused tile " + common::ToString(tile) + ": " + s.error_message());
  }
  const int64_t now = NowUnix();
  out.wire_bytes = static_cast<int64_t>(resp.ByteSizeLong());
  if (resp.not_modified()) {
    if (!have)
      return common::Internal("server said not modified for a tile this client does not hold");
    NAVMARK_RETURN_IF_ERROR(cache_->Touch(tile, q, now));
    out.tile = std::move(cached->response);
    out.from_cache = true;
    out.not_modified = true;
    return out;
  }
  NAVMARK_RETURN_IF_ERROR(cache_->Put(resp, q, now));
  out.tile = std::move(resp);
  return out;
}

}  // namespace navmark::client::cache
