// The landmarks of cached tiles as navigation reads them during a flight: each tile decoded
// once, from the tile cache alone.
//
// The rule for a damaged entry (one that fails its checksum; the cache deletes it): it is
// never used and never fatal, and never silent either. The tile reads as absent, as if it had
// not been preloaded, and is named in damaged() so that the run reports it; a warning is
// logged once per tile. `navmark cache verify` finds such entries before a flight and a
// preload replaces them. Any other read error (the cache folder unreadable) is returned.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "client/cache/tile_cache.h"
#include "common/status.h"
#include "common/tiles.h"
#include "navmark/v1/tiles.pb.h"

namespace navmark::client::cache {

class CachedLandmarks {
 public:
  // `query` as preloaded (the cache keys tiles by query). At most `max_tiles` decoded tiles
  // are kept (BoundMemory).
  CachedLandmarks(TileCache* cache, v1::TileQuery query, size_t max_tiles = 512);
  // The tile's landmarks, or null when it is not cached or its entry was damaged.
  common::StatusOr<const v1::LandmarkColumns*> Tile(const common::TileId& tile);
  // Forgets every decoded tile once more than max_tiles are held (bounded memory on long
  // flights); the next Tile reads from the cache again.
  void BoundMemory();
  const v1::TileQuery& query() const { return query_; }
  // Tiles whose entries failed their checksum this flight, in the order found.
  const std::vector<common::TileId>& damaged() const { return damaged_; }

 private:
  TileCache* cache_;
  v1::TileQuery query_;
  size_t max_tiles_;
  std::map<uint64_t, std::optional<v1::LandmarkColumns>> tiles_;  // by packed id
  std::vector<common::TileId> damaged_;
};

}  // namespace navmark::client::cache
