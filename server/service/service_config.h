// What the services may do and how NavRank is computed: server configuration.
#pragma once

#include <cstdint>

#include "common/navrank.h"

namespace navmark::server::service {

struct ServiceConfig {
  uint32_t max_k = 50000;                 // landmarks per tile reply
  int64_t max_batch_landmarks = 1000000;  // landmarks per observation batch
  uint32_t max_region_tiles = 20000;      // tiles per region stream
  int64_t max_reply_bytes = 64 << 20;     // the server's send limit: list pages stay under it
  int64_t tile_cache_bytes = 512 << 20;   // tile replies kept in memory by etag; 0: none
  common::NavRankThresholds thresholds;   // tau_r0, tau_r1, tau_r2, tau_max of eq. 80
};

}  // namespace navmark::server::service
