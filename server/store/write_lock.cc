#include "server/store/write_lock.h"

#include <cstdint>
#include <string>

namespace navmark::server::store {
namespace {

// pg_advisory_xact_lock key ("NAVRANK" in ASCII).
constexpr int64_t kLandmarkUpdateLockKey = 0x4e415652414e4bLL;

}  // namespace

Status LockLandmarkUpdates(Connection& conn) {
  return conn.Query("SELECT pg_advisory_xact_lock(" + std::to_string(kLandmarkUpdateLockKey) + ")")
      .status();
}

}  // namespace navmark::server::store
