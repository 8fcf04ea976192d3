// Secrets the servers over one store share (migration 0006): the resume-token key.
#pragma once

#include <string>

#include "server/store/connection.h"

namespace navmark::server::store {

// The key that authenticates region-stream resume tokens (raw bytes).
StatusOr<std::string> LoadResumeTokenKey(Connection& conn);

}  // namespace navmark::server::store
