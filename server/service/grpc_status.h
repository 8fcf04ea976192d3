// The one place a common::Status becomes a grpc::Status: no exceptions cross the boundary, and
// no internals either. A server fault (INTERNAL, UNKNOWN, UNAVAILABLE, DATA_LOSS) or a status
// whose message holds operator-only detail reaches the client as a stable message with an
// incident number; the detail goes to the server's log under that number.
#pragma once

#include <grpcpp/support/status.h>

#include "common/status.h"

namespace navmark::server::service {

grpc::Status ToGrpc(const common::Status& s);

}  // namespace navmark::server::service
