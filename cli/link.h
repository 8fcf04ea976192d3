// What the commands that talk to navmark-server share: the bearer token from its file, the
// channel credentials (TLS when a CA is given) and the channel to one server or several.
#pragma once

#include <grpcpp/channel.h>
#include <grpcpp/security/credentials.h>
#include <grpcpp/support/channel_arguments.h>

#include <memory>
#include <string>

#include "common/status.h"

namespace navmark::cli {

common::StatusOr<std::string> ReadToken(const std::string& token_file);
// Insecure without a CA file; TLS verified against `tls_ca` (PEM) otherwise.
common::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> ChannelCredentials(
    const std::string& tls_ca);
// The channel to `servers` (one address, or several separated by commas: round-robin, and a
// server that is down is skipped; client::cache::ServerChannel).
common::StatusOr<std::shared_ptr<grpc::Channel>> ServerChannel(
    const std::string& servers, const std::shared_ptr<grpc::ChannelCredentials>& creds,
    grpc::ChannelArguments args = {});

// The --server option's help, the same in every command.
inline constexpr char kServerHelp[] =
    "navmark-server address, or several separated by commas (calls go round-robin over the "
    "servers that are up; a stream cut by one resumes on another)";

}  // namespace navmark::cli
