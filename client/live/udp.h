// UDP datagrams on the live link: the INS's samples in, the NMEA stream out (IPv4, POSIX
// sockets). An address is "HOST:PORT" (HOST a name or dotted quad).
#pragma once

#include <netinet/in.h>

#include <optional>
#include <string>

#include "common/status.h"

namespace navmark::client::live {

// INVALID_ARGUMENT for a malformed address, NOT_FOUND for a host that does not resolve.
common::StatusOr<sockaddr_in> ResolveUdp(const std::string& host_port);

// A bound socket that datagrams arrive on.
class UdpReceiver {
 public:
  // UNAVAILABLE when the port is taken. Port 0 picks a free one (port() says which).
  static common::StatusOr<UdpReceiver> Bind(const std::string& host_port);
  UdpReceiver(UdpReceiver&& o) noexcept : fd_(o.fd_), port_(o.port_) { o.fd_ = -1; }
  UdpReceiver& operator=(UdpReceiver&&) = delete;
  ~UdpReceiver();
  // The next datagram, or nullopt after timeout_ms with none.
  common::StatusOr<std::optional<std::string>> Receive(int timeout_ms);
  int port() const { return port_; }

 private:
  UdpReceiver(int fd, int port) : fd_(fd), port_(port) {}
  int fd_ = -1;
  int port_ = 0;
};

// A socket that sends to one address.
class UdpSender {
 public:
  static common::StatusOr<UdpSender> Open(const std::string& host_port);
  UdpSender(UdpSender&& o) noexcept : fd_(o.fd_), to_(o.to_) { o.fd_ = -1; }
  UdpSender& operator=(UdpSender&&) = delete;
  ~UdpSender();
  // UNAVAILABLE with the system's reason (nobody listening is not an error for UDP).
  common::Status Send(const std::string& datagram);

 private:
  UdpSender(int fd, sockaddr_in to) : fd_(fd), to_(to) {}
  int fd_ = -1;
  sockaddr_in to_{};
};

}  // namespace navmark::client::live
