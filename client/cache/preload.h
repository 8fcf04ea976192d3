// Fetching the tiles a mission needs ahead of the flight (the tiles themselves come from
// common/region.h).
#pragma once

#include <functional>
#include <utility>
#include <vector>

#include "client/cache/tile_client.h"
#include "common/region.h"

namespace navmark::client::cache {

using common::LonLat;
using common::TilesAlongCorridor;
using common::TilesInBox;

struct PreloadReport {
  int64_t tiles = 0, fetched = 0, not_modified = 0, from_cache = 0, failed = 0, resumes = 0;
  int64_t landmarks = 0, wire_bytes = 0, cache_bytes = 0;
  double seconds = 0;
  std::vector<std::string> errors;  // the first few failures
};

// Fetches every tile with FetchPolicy::kRevalidate: rerunning after a broken link skips what is
// current and resumes where it stopped. `progress(done, total)` after each tile.
PreloadReport Preload(TileClient& client, const std::vector<common::TileId>& tiles,
                      const v1::TileQuery& query,
                      const std::function<void(int64_t, int64_t)>& progress = {});

struct StreamPreloadOptions {
  int max_resumes = 5;  // reconnections after a broken stream before giving up
  std::chrono::milliseconds deadline = std::chrono::minutes(30);
  std::function<void(int64_t, int64_t)> progress;  // (done, total)
  // Fault injection: return true to drop the connection after this many tiles of a stream.
  std::function<bool(int64_t)> cut_after;
};

// Preloads a region through TileService.StreamRegion into `cache`. Tiles the cache holds are
// sent as held (they come back not modified, without landmarks); a broken stream is resumed
// with the last token received.
PreloadReport PreloadRegion(const std::shared_ptr<grpc::Channel>& channel, const std::string& token,
                            TileCache& cache, v1::StreamRegionRequest request,
                            const StreamPreloadOptions& options = {});

struct SurveyReport {
  std::vector<v1::TileSurvey> tiles;  // one per tile of the region, in stream order
  int64_t resumes = 0;
  double seconds = 0;
  std::string error;  // empty when every tile was surveyed
};

// What PreloadRegion would fetch, through TileService.SurveyRegion: per tile its landmarks,
// NavRank histogram and reply size, and (with a cache) whether the cached copy is current.
// Nothing is written to the cache. A broken stream is resumed with the last token.
SurveyReport SurveyRegion(const std::shared_ptr<grpc::Channel>& channel, const std::string& token,
                          TileCache* cache, v1::StreamRegionRequest request,
                          const StreamPreloadOptions& options = {});

}  // namespace navmark::client::cache
