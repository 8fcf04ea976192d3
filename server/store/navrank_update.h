// NavRank recomputed in the store (§3.5, eq. 80) from the landmarks' observation counts.
#pragma once

#include <cstdint>

#include "common/navrank.h"
#include "server/store/connection.h"

namespace navmark::server::store {

// Recomputes NavRank in one transaction: of the landmarks whose counts changed since they were
// last ranked, or of every landmark with `all`. Only rows whose rank changes are written, so
// tiles nobody observed keep their etag. Returns how many changed.
common::StatusOr<int64_t> RecomputeNavRank(Connection& conn, bool all,
                                           const common::NavRankThresholds& thresholds);

}  // namespace navmark::server::store
