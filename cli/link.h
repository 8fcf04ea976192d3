// What the commands that talk to navmark-server share: the bearer token from its file and the
// channel credentials (TLS when a CA is given).
#pragma once

#include <grpcpp/security/credentials.h>

#include <memory>
#include <string>

#include "common/status.h"

namespace navmark::cli {

common::StatusOr<std::string> ReadToken(const std::string& token_file);
// Insecure without a CA file; TLS verified against `tls_ca` (PEM) otherwise.
common::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> ChannelCredentials(
    const std::string& tls_ca);

}  // namespace navmark::cli
