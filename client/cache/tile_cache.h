// The onboard tile cache: tiles of landmarks on disk under a byte budget, least recently used
// evicted first. Entries are written atomically (temporary file, fsync, rename, fsync of the
// folder) and carry an XXH3 checksum verified on every read: a corrupt or truncated entry is
// dropped and reported, never served. Offline-first: a cached tile needs no network.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "common/status.h"
#include "common/tiles.h"
#include "navmark/v1/tiles.pb.h"

namespace navmark::client::cache {

struct CacheEntryInfo {
  common::TileId tile;
  std::string query_key;  // which query of the tile (kind, k, scale window, floor)
  std::string etag;
  int64_t fetched_unix = 0;  // when the server last confirmed this content
  int64_t bytes = 0;
  int64_t landmarks = 0;
  std::filesystem::path path;
};

struct CachedTile {
  v1::GetTileResponse response;
  int64_t fetched_unix = 0;
};

struct VerifyReport {
  int64_t entries = 0, bytes = 0, corrupt_dropped = 0;
};

class TileCache {
 public:
  // Opens (creating) a cache folder; entries over the budget are evicted at once.
  static common::StatusOr<std::unique_ptr<TileCache>> Open(const std::filesystem::path& dir,
                                                           int64_t budget_bytes);

  // A stable key for a query: equal queries share cache entries.
  static std::string QueryKey(const v1::TileQuery& q);

  // NOT_FOUND if absent; DATA_LOSS (and the entry deleted) if it fails verification.
  common::StatusOr<CachedTile> Get(const common::TileId& tile, const v1::TileQuery& q);
  // Stores a full reply (not a not-modified one), evicting LRU entries to stay in budget.
  common::Status Put(const v1::GetTileResponse& response, const v1::TileQuery& q,
                     int64_t fetched_unix);
  // Records that the server confirmed the cached copy (not modified) at `fetched_unix`.
  common::Status Touch(const common::TileId& tile, const v1::TileQuery& q, int64_t fetched_unix);

  std::vector<CacheEntryInfo> List();
  VerifyReport Verify();  // reads every entry, drops corrupt ones
  common::Status Clear();
  int64_t bytes() const;
  int64_t budget() const { return budget_; }

 private:
  TileCache(std::filesystem::path dir, int64_t budget) : dir_(std::move(dir)), budget_(budget) {}
  std::filesystem::path PathFor(const common::TileId& tile, const std::string& key) const;
  common::StatusOr<CachedTile> ReadEntry(const std::filesystem::path& p, bool touch);
  common::Status WriteEntry(const std::filesystem::path& p, const v1::GetTileResponse& r,
                            int64_t fetched);
  void Evict();
  void Scan();

  std::filesystem::path dir_;
  int64_t budget_;
  mutable std::mutex mu_;
  // path -> (size, last use); the LRU order is derived from last use.
  struct Use {
    int64_t bytes;
    int64_t last_use_ns;
  };
  std::map<std::string, Use> entries_;
  int64_t total_ = 0;
};

}  // namespace navmark::client::cache
