#include "server/service/tile_reply_cache.h"

#include <utility>

namespace navmark::server::service {

std::shared_ptr<const v1::LandmarkColumns> TileReplyCache::Find(const std::string& etag) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = entries_.find(etag);
  if (it == entries_.end()) {
    ++stats_.misses;
    return nullptr;
  }
  ++stats_.hits;
  by_age_.splice(by_age_.begin(), by_age_, it->second.age);
  return it->second.columns;
}

void TileReplyCache::Insert(const std::string& etag, const v1::LandmarkColumns& columns) {
  const int64_t bytes = static_cast<int64_t>(columns.SpaceUsedLong() + etag.size() + sizeof(Entry));
  if (bytes > budget_ / 4) return;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (entries_.count(etag)) return;  // another call made the same reply meanwhile
  }
  // Copied outside the lock: other fetches go on meanwhile.
  auto kept = std::make_shared<const v1::LandmarkColumns>(columns);
  std::lock_guard<std::mutex> lock(mu_);
  if (entries_.count(etag)) return;
  by_age_.push_front(etag);
  entries_.emplace(etag, Entry{std::move(kept), bytes, by_age_.begin()});
  stats_.bytes += bytes;
  ++stats_.entries;
  while (stats_.bytes > budget_ && !by_age_.empty()) {
    auto old = entries_.find(by_age_.back());
    stats_.bytes -= old->second.bytes;
    --stats_.entries;
    ++stats_.evictions;
    entries_.erase(old);
    by_age_.pop_back();
  }
}

TileReplyCache::Stats TileReplyCache::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_;
}

}  // namespace navmark::server::service
