// The channel to navmark-server: one address, or several stateless servers over one store that
// gRPC's own round-robin balancer spreads calls across, with retries on a server that is down.
#pragma once

#include <grpcpp/channel.h>
#include <grpcpp/security/credentials.h>
#include <grpcpp/support/channel_arguments.h>

#include <memory>
#include <string>
#include <vector>

#include "common/status.h"

namespace navmark::client::cache {

// `servers` is "host:port" or "host1:port1,host2:port2,...". One address is dialled as given
// (a DNS name that resolves to several servers is spread too). Several are resolved here, must
// all be of one address family, and become one channel: calls go round-robin over the servers
// that are up, a call refused as UNAVAILABLE before any reply is retried on the next one, and
// a region stream cut by a dying server resumes on another with its token (every server over
// one store accepts the others' tokens). With TLS every certificate must name the first host.
common::StatusOr<std::shared_ptr<grpc::Channel>> ServerChannel(
    const std::string& servers, const std::shared_ptr<grpc::ChannelCredentials>& credentials,
    grpc::ChannelArguments args = {});

// The gRPC target for `servers` (what ServerChannel dials): the list itself for one address,
// "ipv4:a:p,b:q" or "ipv6:[a]:p,[b]:q" for several. Errors say which address is wrong.
common::StatusOr<std::string> ServerTarget(const std::string& servers);

}  // namespace navmark::client::cache
