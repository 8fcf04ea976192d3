// The lock every transaction that updates existing landmark rows takes first (NavRank
// recompute, corrections): such updates touch many rows in no fixed order, so two at once could
// deadlock; one at a time they cannot. Uploads and ingests do not take it.
#pragma once

#include "server/store/connection.h"

namespace navmark::server::store {

// Waits for the lock; it is released when the enclosing transaction ends.
Status LockLandmarkUpdates(Connection& conn);

}  // namespace navmark::server::store
