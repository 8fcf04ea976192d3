#include "client/preload.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

namespace navmark::client {

PreloadReport Preload(TileClient& client, const std::vector<common::TileId>& tiles,
                      const v1::TileQuery& query,
                      const std::function<void(int64_t, int64_t)>& progress) {
  PreloadReport rep;
  const auto t0 = std::chrono::steady_clock::now();
  rep.tiles = static_cast<int64_t>(tiles.size());
  for (size_t i = 0; i < tiles.size(); ++i) {
    auto r = client.Get(tiles[i], query, FetchPolicy::kRevalidate);
    if (!r.ok()) {
      ++rep.failed;
      if (rep.errors.size() < 5) rep.errors.push_back(r.status().message());
    } else {
      if (r->not_modified) {
        ++rep.not_modified;
      } else if (r->from_cache) {
        ++rep.from_cache;
      } else {
        ++rep.fetched;
      }
      rep.landmarks += r->tile.landmarks().id_size();
      rep.wire_bytes += r->wire_bytes;
    }
    if (progress) progress(static_cast<int64_t>(i + 1), rep.tiles);
  }
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace navmark::client
