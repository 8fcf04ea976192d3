// Post-flight observation counts into the store (§3.5.2): one numbered batch of a flight's
// per-landmark multiplicities m(Q), m(I), m(O), applied at most once.
#pragma once

#include <cstdint>
#include <string>

#include "navmark/v1/observations.pb.h"
#include "server/store/connection.h"

namespace navmark::server::store {

enum class BatchOutcome { kApplied, kAlreadyApplied };

// Adds the batch's counts to the landmarks' statistics (marking them for NavRank) in one
// transaction, unless batch `seq` of `flight_id` was applied before: with the same `checksum`
// that is kAlreadyApplied and nothing changes; with another, ALREADY_EXISTS. A landmark id the
// store does not hold refuses the whole batch (INVALID_ARGUMENT).
common::StatusOr<BatchOutcome> ApplyObservationBatch(Connection& conn, const std::string& flight_id,
                                                     uint32_t seq, const std::string& checksum,
                                                     const v1::LandmarkCounts& counts);

}  // namespace navmark::server::store
