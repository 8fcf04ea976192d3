#include "client/live/udp.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace navmark::client::live {

common::StatusOr<sockaddr_in> ResolveUdp(const std::string& host_port) {
  const size_t colon = host_port.rfind(':');
  auto bad = [&](const std::string& why) {
    return common::InvalidArgument("UDP address '" + host_port + "' " + why +
                                   ": give HOST:PORT, e.g. 127.0.0.1:10110");
  };
  if (colon == std::string::npos) return bad("has no port");
  const std::string host = host_port.substr(0, colon), port = host_port.substr(colon + 1);
  char* end = nullptr;
  const long p = std::strtol(port.c_str(), &end, 10);
  if (port.empty() || *end != '\0' || p < 0 || p > 65535) return bad("has no valid port");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(uint16_t(p));
  if (host.empty() || host == "*") {
    a.sin_addr.s_addr = htonl(INADDR_ANY);
    return a;
  }
  if (inet_pton(AF_INET, host.c_str(), &a.sin_addr) == 1) return a;
  addrinfo hints{}, *res = nullptr;
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  if (getaddrinfo(host.c_str(), nullptr, &hints, &res) != 0 || !res) {
    return common::NotFound("UDP host '" + host + "' does not resolve");
  }
  a.sin_addr = reinterpret_cast<sockaddr_in*>(res->ai_addr)->sin_addr;
  freeaddrinfo(res);
  return a;
}

common::StatusOr<UdpReceiver> UdpReceiver::Bind(const std::string& host_port) {
  NAVMARK_ASSIGN_OR_RETURN(sockaddr_in a, ResolveUdp(host_port));
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return common::Unavailable(std::string("socket: ") + std::strerror(errno));
  if (bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    const std::string why = std::strerror(errno);
    close(fd);
    return common::Unavailable("cannot listen for UDP on " + host_port + ": " + why +
                               " (another process on that port?)");
  }
  socklen_t len = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  return UdpReceiver(fd, ntohs(a.sin_port));
}

UdpReceiver::~UdpReceiver() {
  if (fd_ >= 0) close(fd_);
}

common::StatusOr<std::optional<std::string>> UdpReceiver::Receive(int timeout_ms) {
  pollfd p{fd_, POLLIN, 0};
  const int r = poll(&p, 1, timeout_ms);
  if (r < 0 && errno != EINTR)
    return common::Unavailable(std::string("poll: ") + std::strerror(errno));
  if (r <= 0) return std::optional<std::string>();
  char buf[65536];
  const ssize_t n = recv(fd_, buf, sizeof buf, 0);
  if (n < 0) {
    if (errno == EINTR || errno == EAGAIN) return std::optional<std::string>();
    return common::Unavailable(std::string("recv: ") + std::strerror(errno));
  }
  return std::optional<std::string>(std::string(buf, size_t(n)));
}

common::StatusOr<UdpSender> UdpSender::Open(const std::string& host_port) {
  NAVMARK_ASSIGN_OR_RETURN(sockaddr_in a, ResolveUdp(host_port));
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return common::Unavailable(std::string("socket: ") + std::strerror(errno));
  return UdpSender(fd, a);
}

UdpSender::~UdpSender() {
  if (fd_ >= 0) close(fd_);
}

common::Status UdpSender::Send(const std::string& datagram) {
  const ssize_t n = sendto(fd_, datagram.data(), datagram.size(), 0,
                           reinterpret_cast<const sockaddr*>(&to_), sizeof to_);
  // ECONNREFUSED: an ICMP "port unreachable" from an earlier datagram; the listener may come.
  if (n < 0 && errno != ECONNREFUSED) {
    return common::Unavailable(std::string("UDP send: ") + std::strerror(errno));
  }
  return common::OkStatus();
}

}  // namespace navmark::client::live
