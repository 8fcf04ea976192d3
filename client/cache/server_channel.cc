#include "client/cache/server_channel.h"

#include <arpa/inet.h>
#include <grpcpp/create_channel.h>
#include <netdb.h>
#include <sys/socket.h>

#include <charconv>

namespace navmark::client::cache {
namespace {

// Round robin over every address the target resolves to, and retries of calls that failed as
// UNAVAILABLE (the server was down or went away before replying). Every method retried is
// idempotent: reads, and uploads, which the store applies once per (flight, seq).
constexpr char kServiceConfig[] = R"({
  "loadBalancingConfig": [{"round_robin": {}}],
  "methodConfig": [{
    "name": [{"service": "navmark.v1.TileService"}, {"service": "navmark.v1.ObservationService"}],
    "retryPolicy": {
      "maxAttempts": 4,
      "initialBackoff": "0.05s",
      "maxBackoff": "1s",
      "backoffMultiplier": 2,
      "retryableStatusCodes": ["UNAVAILABLE"]
    }
  }]
})";

std::string Trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return "";
  return std::string(s.substr(b, s.find_last_not_of(" \t") - b + 1));
}

struct HostPort {
  std::string host, port;
};

common::StatusOr<HostPort> SplitHostPort(const std::string& a) {
  HostPort hp;
  size_t colon;
  if (!a.empty() && a[0] == '[') {  // [v6]:port
    const size_t close = a.find(']');
    if (close == std::string::npos || close + 1 >= a.size() || a[close + 1] != ':')
      return common::InvalidArgument("'" + a + "' is not [address]:port");
    hp.host = a.substr(1, close - 1);
    colon = close + 1;
  } else {
    colon = a.rfind(':');
    if (colon == std::string::npos || colon == 0)
      return common::InvalidArgument("'" + a + "' has no host:port (for example 10.0.0.5:50051)");
    hp.host = a.substr(0, colon);
  }
  hp.port = a.substr(colon + 1);
  int port = 0;
  const auto [end, ec] = std::from_chars(hp.port.data(), hp.port.data() + hp.port.size(), port);
  if (hp.port.empty() || ec != std::errc() || end != hp.port.data() + hp.port.size() || port < 1 ||
      port > 65535)
    return common::InvalidArgument("'" + a + "' has no port between 1 and 65535");
  return hp;
}

// The address `hp` resolves to first, as a literal, and its family.
common::StatusOr<std::pair<std::string, int>> Resolve(const HostPort& hp) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* res = nullptr;
  const int rc = getaddrinfo(hp.host.c_str(), hp.port.c_str(), &hints, &res);
  if (rc != 0 || res == nullptr)
    return common::InvalidArgument("cannot resolve the server '" + hp.host +
                                   "': " + gai_strerror(rc));
  char text[INET6_ADDRSTRLEN] = {};
  const int family = res->ai_family;
  const void* addr =
      family == AF_INET6
          ? static_cast<const void*>(&reinterpret_cast<sockaddr_in6*>(res->ai_addr)->sin6_addr)
          : static_cast<const void*>(&reinterpret_cast<sockaddr_in*>(res->ai_addr)->sin_addr);
  inet_ntop(family, addr, text, sizeof text);
  freeaddrinfo(res);
  return std::pair<std::string, int>{text, family};
}

}  // namespace

common::StatusOr<std::string> ServerTarget(const std::string& servers) {
  std::vector<std::string> list;
  for (size_t at = 0;;) {
    const size_t comma = servers.find(',', at);
    list.push_back(Trim(std::string_view(servers).substr(at, comma - at)));
    if (list.back().empty())
      return common::InvalidArgument("an empty server address in '" + servers +
                                     "': give host:port, or several separated by commas");
    if (comma == std::string::npos) break;
    at = comma + 1;
  }
  if (list.size() == 1) return list[0];
  std::string target;
  int family = AF_UNSPEC;
  for (const auto& a : list) {
    NAVMARK_ASSIGN_OR_RETURN(const HostPort hp, SplitHostPort(a));
    NAVMARK_ASSIGN_OR_RETURN(const auto literal, Resolve(hp));
    if (family != AF_UNSPEC && literal.second != family)
      return common::InvalidArgument("the servers '" + servers +
                                     "' mix IPv4 and IPv6 addresses: give them all in one");
    family = literal.second;
    target += target.empty() ? (family == AF_INET6 ? "ipv6:" : "ipv4:") : ",";
    target +=
        family == AF_INET6 ? "[" + literal.first + "]:" + hp.port : literal.first + ":" + hp.port;
  }
  return target;
}

common::StatusOr<std::shared_ptr<grpc::Channel>> ServerChannel(
    const std::string& servers, const std::shared_ptr<grpc::ChannelCredentials>& credentials,
    grpc::ChannelArguments args) {
  NAVMARK_ASSIGN_OR_RETURN(const std::string target, ServerTarget(servers));
  if (target != servers) {
    // The name TLS checks, and the :authority header: the first server as the user wrote it.
    const std::string first = servers.substr(0, servers.find(','));
    args.SetString(GRPC_ARG_DEFAULT_AUTHORITY, Trim(first));
  }
  args.SetServiceConfigJSON(kServiceConfig);
  args.SetInt(GRPC_ARG_ENABLE_RETRIES, 1);
  return grpc::CreateCustomChannel(target, credentials, args);
}

}  // namespace navmark::client::cache
