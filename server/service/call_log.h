// One structured log line per RPC (method, caller, status, duration), at info level: shown
// with navmark-server -v, silent by default.
#pragma once

#include <grpcpp/support/status.h>

#include <string>

#include "common/log.h"
#include "common/stopwatch.h"

namespace navmark::server::service {

class CallLog {
 public:
  explicit CallLog(const char* method) : method_(method) {}
  void set_caller(std::string who) { caller_ = std::move(who); }
  // Logs and passes the status through: `return log.Done(status);`
  grpc::Status Done(grpc::Status s) const {
    if (common::log::GetLevel() <= common::log::Level::kInfo) {
      const double ms = clock_.Ms();
      common::log::Info("rpc", {{"method", method_},
                                {"caller", caller_.empty() ? "-" : caller_},
                                {"code", std::to_string(static_cast<int>(s.error_code()))},
                                {"ms", std::to_string(ms)},
                                {"error", s.ok() ? "" : s.error_message()}});
    }
    return s;
  }

 private:
  const char* method_;
  std::string caller_;
  common::Stopwatch clock_;
};

}  // namespace navmark::server::service
