#include "server/service/grpc_status.h"

#include <atomic>
#include <chrono>
#include <cstdio>

#include "common/log.h"

// Codes are numbered alike on both sides (common/status.h); checked at compile time here.
static_assert(static_cast<int>(navmark::common::StatusCode::kUnauthenticated) ==
              grpc::StatusCode::UNAUTHENTICATED);
static_assert(static_cast<int>(navmark::common::StatusCode::kResourceExhausted) ==
              grpc::StatusCode::RESOURCE_EXHAUSTED);
static_assert(static_cast<int>(navmark::common::StatusCode::kPermissionDenied) ==
              grpc::StatusCode::PERMISSION_DENIED);

namespace navmark::server::service {
namespace {

using common::StatusCode;

bool IsServerFault(StatusCode c) {
  return c == StatusCode::kInternal || c == StatusCode::kUnknown || c == StatusCode::kUnavailable ||
         c == StatusCode::kDataLoss;
}

const char* GenericMessage(StatusCode c) {
  switch (c) {
    case StatusCode::kUnavailable:
      return "the server cannot serve this now; retry later";
    case StatusCode::kDataLoss:
      return "the server found damaged data; an operator must look at its log";
    default:
      return "the server failed on this call";
  }
}

// Unique per process and time-ordered enough for an operator to find the log line.
std::string NextIncident() {
  static std::atomic<uint32_t> counter{0};
  static const uint32_t start =
      static_cast<uint32_t>(std::chrono::system_clock::now().time_since_epoch().count() & 0xffffff);
  char id[16];
  std::snprintf(id, sizeof id, "%06x-%u", start, counter.fetch_add(1) + 1);
  return id;
}

}  // namespace

grpc::Status ToGrpc(const common::Status& s) {
  if (s.ok()) return grpc::Status::OK;
  const auto code = static_cast<grpc::StatusCode>(static_cast<int>(s.code()));
  if (s.public_message().empty() && !IsServerFault(s.code())) {
    return grpc::Status(code, s.message());
  }
  const std::string incident = NextIncident();
  common::log::Warn("rpc_error_detail", {{"incident", incident},
                                         {"code", common::StatusCodeName(s.code())},
                                         {"detail", s.message()}});
  const std::string shown =
      s.public_message().empty() ? GenericMessage(s.code()) : s.public_message();
  return grpc::Status(code, shown + " (incident " + incident + " in the server log)");
}

}  // namespace navmark::server::service
