#include "client/cache/cached_landmarks.h"

#include <algorithm>

#include "common/log.h"

namespace navmark::client::cache {

CachedLandmarks::CachedLandmarks(TileCache* cache, v1::TileQuery query, size_t max_tiles)
    : cache_(cache), query_(std::move(query)), max_tiles_(max_tiles) {}

common::StatusOr<const v1::LandmarkColumns*> CachedLandmarks::Tile(const common::TileId& t) {
  const uint64_t key = common::PackTileId(t);
  auto it = tiles_.find(key);
  if (it == tiles_.end()) {
    auto got = cache_->Get(t, query_);
    if (got.ok()) {
      it = tiles_.emplace(key, std::move(*got->response.mutable_landmarks())).first;
    } else if (got.status().code() == common::StatusCode::kNotFound) {
      it = tiles_.emplace(key, std::nullopt).first;
    } else if (got.status().code() == common::StatusCode::kDataLoss) {
      const bool known = std::any_of(damaged_.begin(), damaged_.end(),
                                     [&](const auto& d) { return common::PackTileId(d) == key; });
      if (!known) {
        damaged_.push_back(t);
        common::log::Warn("cache_entry_damaged",
                          {{"tile", common::ToString(t)}, {"detail", got.status().message()}});
      }
      it = tiles_.emplace(key, std::nullopt).first;
    } else {
      return got.status();
    }
  }
  return it->second ? &*it->second : nullptr;
}

void CachedLandmarks::BoundMemory() {
  if (tiles_.size() > max_tiles_) tiles_.clear();
}

}  // namespace navmark::client::cache
