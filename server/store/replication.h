// Positions in PostgreSQL's write-ahead log (bytes since 0/0), so that a read on a hot standby
// can be held to "no older than a write": a standby has applied a commit once its replay
// position reaches the primary's position taken after that commit.
#pragma once

#include <cstdint>

#include "server/store/connection.h"

namespace navmark::server::store {

// Where the primary's WAL ends now: every transaction committed before this call lies at or
// before it. FAILED_PRECONDITION on a standby.
common::StatusOr<int64_t> WalPosition(Connection& conn);

// How far a standby has replayed its primary's WAL, and how far it has received it (at least as
// far as replayed: WAL replayed from its own disk counts). FAILED_PRECONDITION on a primary.
struct StandbyPosition {
  int64_t replayed = -1;
  int64_t received = -1;
};
common::StatusOr<StandbyPosition> ReplayPosition(Connection& conn);

}  // namespace navmark::server::store
