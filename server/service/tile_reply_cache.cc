#include "server/service/tile_reply_cache.h"

#include <utility>

namespace navmark::server::service {

int64_t TileReplyCache::EntryBytes(const std::string& etag, size_t reply_bytes) {
  // The key twice (map and age list), the entry, and two nodes' worth of pointers.
  return static_cast<int64_t>(reply_bytes + 2 * etag.size() + sizeof(Entry) + 8 * sizeof(void*));
}

std::optional<grpc::Slice> TileReplyCache::Find(const std::string& etag) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = entries_.find(etag);
  if (it == entries_.end()) {
    ++stats_.misses;
    return std::nullopt;
  }
  ++stats_.hits;
  by_age_.splice(by_age_.begin(), by_age_, it->second.age);
  return it->second.reply;
}

void TileReplyCache::Insert(const std::string& etag, const grpc::Slice& reply) {
  const int64_t bytes = EntryBytes(etag, reply.size());
  if (bytes > budget_ / 4) return;
  std::lock_guard<std::mutex> lock(mu_);
  if (entries_.count(etag)) return;  // another call made the same reply meanwhile
  by_age_.push_front(etag);
  entries_.emplace(etag, Entry{reply, bytes, by_age_.begin()});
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
