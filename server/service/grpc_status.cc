#include "server/service/grpc_status.h"

// Codes are numbered alike on both sides (common/status.h); checked at compile time here.
static_assert(static_cast<int>(navmark::common::StatusCode::kUnauthenticated) ==
              grpc::StatusCode::UNAUTHENTICATED);
static_assert(static_cast<int>(navmark::common::StatusCode::kResourceExhausted) ==
              grpc::StatusCode::RESOURCE_EXHAUSTED);
static_assert(static_cast<int>(navmark::common::StatusCode::kPermissionDenied) ==
              grpc::StatusCode::PERMISSION_DENIED);
