// Tile replies kept in memory by etag under a byte budget, least recently used out first
// (issue: serve a fleet). An etag names the tile, the query and the versions of the base tiles
// the reply draws on, read in the reply's snapshot, so an entry is the reply for exactly that
// state of the store: a changed tile has a new etag and misses; an entry is never stale, only
// unused, and a reply from here is never older than the etag it is sent with.
#pragma once

#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>

#include "navmark/v1/tiles.pb.h"

namespace navmark::server::service {

class TileReplyCache {
 public:
  // `budget_bytes` bounds the entries' memory (protobuf's SpaceUsedLong); 0 keeps nothing.
  explicit TileReplyCache(int64_t budget_bytes) : budget_(budget_bytes) {}

  std::shared_ptr<const v1::LandmarkColumns> Find(const std::string& etag);
  // Keeps a copy of `columns` under `etag`, dropping the least recently used past the budget.
  // A reply larger than a quarter of the budget is not kept (it would push out many others),
  // and is not copied.
  void Insert(const std::string& etag, const v1::LandmarkColumns& columns);

  struct Stats {
    int64_t entries = 0, bytes = 0, hits = 0, misses = 0, evictions = 0;
  };
  Stats stats() const;

 private:
  struct Entry {
    std::shared_ptr<const v1::LandmarkColumns> columns;
    int64_t bytes;
    std::list<std::string>::iterator age;
  };
  const int64_t budget_;
  mutable std::mutex mu_;
  std::list<std::string> by_age_;  // most recently used first
  std::unordered_map<std::string, Entry> entries_;
  Stats stats_;
};

}  // namespace navmark::server::service
