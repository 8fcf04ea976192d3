// Fetches tiles of landmarks for the aircraft: from the cache when it holds them, from the
// server when a link exists (revalidating cached copies with their etag), and from the cache
// alone, with its age visible, when the link is down.
#pragma once

#include <grpcpp/channel.h>

#include <memory>
#include <string>

#include "client/cache/tile_cache.h"
#include "navmark/v1/tiles.grpc.pb.h"

namespace navmark::client::cache {

enum class FetchPolicy {
  kCacheFirst,  // a cached copy is used as it is; the server only for misses
  kRevalidate,  // ask the server with the cached etag; fall back to the cache if unreachable
  kOffline,     // the cache only
};

struct FetchedTile {
  v1::GetTileResponse tile;   // always the full content
  bool from_cache = false;    // content came from disk (a hit, a not-modified, or link down)
  bool not_modified = false;  // the server confirmed the cached copy
  bool stale = false;         // served from cache because the server could not be reached
  int64_t age_s = 0;          // seconds since the server last confirmed this content
  int64_t wire_bytes = 0;     // reply size on the wire (0 when not fetched)
};

class TileClient {
 public:
  // `channel` may be null (no link); `token` is the bearer token; `cache` is required.
  TileClient(std::shared_ptr<grpc::Channel> channel, std::string token, TileCache* cache,
             std::chrono::milliseconds deadline = std::chrono::seconds(20));

  common::StatusOr<FetchedTile> Get(const common::TileId& tile, const v1::TileQuery& query,
                                    FetchPolicy policy);

 private:
  std::unique_ptr<v1::TileService::Stub> stub_;
  std::string token_;
  TileCache* cache_;
  std::chrono::milliseconds deadline_;
};

}  // namespace navmark::client::cache
