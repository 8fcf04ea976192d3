// A loopback TCP forwarder that a test can cut: stands between one process and a server (a
// Patroni node and etcd) to partition exactly that pair, as a failed network link would.
#pragma once

#include <atomic>
#include <mutex>
#include <thread>
#include <vector>

namespace navmark::testing {

class TcpProxy {
 public:
  // Listens on a free loopback port and forwards every connection to 127.0.0.1:`target_port`.
  explicit TcpProxy(int target_port);
  ~TcpProxy();
  TcpProxy(const TcpProxy&) = delete;
  TcpProxy& operator=(const TcpProxy&) = delete;

  int port() const { return port_; }
  // Cut: open connections are reset and new ones are refused (closed at once) until Restore().
  void Cut();
  void Restore() { cut_ = false; }

 private:
  void Loop();
  int target_port_;
  int listen_fd_ = -1;
  int port_ = 0;
  int wake_[2] = {-1, -1};
  std::atomic<bool> stop_{false}, cut_{false}, drop_{false};
  std::thread thread_;
};

}  // namespace navmark::testing
