// The one place a common::Status becomes a grpc::Status: no exceptions cross the boundary.
#pragma once

#include <grpcpp/support/status.h>

#include "common/status.h"

namespace navmark::server::service {

inline grpc::Status ToGrpc(const common::Status& s) {
  if (s.ok()) return grpc::Status::OK;
  return grpc::Status(static_cast<grpc::StatusCode>(static_cast<int>(s.code())), s.message());
}

}  // namespace navmark::server::service
