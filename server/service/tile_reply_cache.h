// Tile replies kept in memory by etag under a byte budget, least recently used out first
// (issue: serve a fleet). An etag names the tile, the query and the versions of the base tiles
// the reply draws on, read in the reply's snapshot, so an entry is the reply for exactly that
// state of the store: a changed tile has a new etag and misses; an entry is never stale, only
// unused, and a reply from here is never older than the etag it is sent with.
//
// Entries are the serialised GetTileResponse in a gRPC slice: a hit is sent as it is, by
// reference (no copy, no re-serialisation), and the slice lives while any send still uses it.
#pragma once

#include <grpcpp/support/slice.h>

#include <cstdint>
#include <list>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>

namespace navmark::server::service {

class TileReplyCache {
 public:
  // `budget_bytes` bounds the entries' memory (their bytes, keys and bookkeeping); 0 keeps
  // nothing.
  explicit TileReplyCache(int64_t budget_bytes) : budget_(budget_bytes) {}

  // The reply kept under `etag` (a new reference to its bytes), or nothing.
  std::optional<grpc::Slice> Find(const std::string& etag);
  // Keeps `reply` (a reference, not a copy) under `etag`, dropping the least recently used past
  // the budget. A reply larger than a quarter of the budget is not kept (it would push out many
  // others).
  void Insert(const std::string& etag, const grpc::Slice& reply);

  struct Stats {
    int64_t entries = 0, bytes = 0, hits = 0, misses = 0, evictions = 0;
  };
  Stats stats() const;
  // What one entry of `reply_bytes` under `etag` counts against the budget.
  static int64_t EntryBytes(const std::string& etag, size_t reply_bytes);

 private:
  struct Entry {
    grpc::Slice reply;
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
