#include "support/tcp_proxy.h"

#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <utility>

namespace navmark::testing {
namespace {

sockaddr_in Loopback(int port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<uint16_t>(port));
  return a;
}

}  // namespace

TcpProxy::TcpProxy(int target_port) : target_port_(target_port) {
  listen_fd_ = socket(AF_INET, SOCK_STREAM, 0);
  int one = 1;
  setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a = Loopback(0);
  bind(listen_fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
  listen(listen_fd_, 64);
  socklen_t len = sizeof a;
  getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&a), &len);
  port_ = ntohs(a.sin_port);
  (void)pipe(wake_);
  thread_ = std::thread([this] { Loop(); });
}

TcpProxy::~TcpProxy() {
  stop_ = true;
  (void)write(wake_[1], "x", 1);
  thread_.join();
  close(listen_fd_);
  close(wake_[0]);
  close(wake_[1]);
}

void TcpProxy::Cut() {
  cut_ = true;
  drop_ = true;
  (void)write(wake_[1], "x", 1);
}

// One thread, poll over every pair: a handful of connections (Patroni's to etcd) is all it has.
void TcpProxy::Loop() {
  std::vector<std::pair<int, int>> pairs;  // client, server
  auto close_all = [&] {
    for (auto [c, s] : pairs) {
      // SO_LINGER 0: a reset, as a broken link looks to the peer after its timeout.
      linger l{1, 0};
      setsockopt(c, SOL_SOCKET, SO_LINGER, &l, sizeof l);
      close(c);
      close(s);
    }
    pairs.clear();
  };
  while (!stop_) {
    if (drop_.exchange(false)) close_all();
    std::vector<pollfd> fds = {{listen_fd_, POLLIN, 0}, {wake_[0], POLLIN, 0}};
    for (auto [c, s] : pairs) {
      fds.push_back({c, POLLIN, 0});
      fds.push_back({s, POLLIN, 0});
    }
    if (poll(fds.data(), fds.size(), 200) <= 0) continue;
    const size_t polled = pairs.size();  // a pair accepted below has no pollfd yet
    if (fds[1].revents) {
      char buf[16];
      (void)read(wake_[0], buf, sizeof buf);
    }
    if (fds[0].revents & POLLIN) {
      const int c = accept(listen_fd_, nullptr, nullptr);
      if (c >= 0 && cut_) {
        close(c);
      } else if (c >= 0) {
        const int s = socket(AF_INET, SOCK_STREAM, 0);
        sockaddr_in t = Loopback(target_port_);
        if (connect(s, reinterpret_cast<sockaddr*>(&t), sizeof t) == 0) {
          pairs.emplace_back(c, s);
        } else {
          close(c);
          close(s);
        }
      }
    }
    std::vector<size_t> dead;
    for (size_t i = 0; i < polled; ++i) {
      for (int side = 0; side < 2; ++side) {
        const pollfd& p = fds[2 + 2 * i + side];
        if (!(p.revents & (POLLIN | POLLHUP | POLLERR))) continue;
        const int from = side == 0 ? pairs[i].first : pairs[i].second;
        const int to = side == 0 ? pairs[i].second : pairs[i].first;
        char buf[16384];
        const ssize_t n = read(from, buf, sizeof buf);
        if (n <= 0 || write(to, buf, static_cast<size_t>(n)) != n) {
          dead.push_back(i);
          break;
        }
      }
    }
    for (auto it = dead.rbegin(); it != dead.rend(); ++it) {
      close(pairs[*it].first);
      close(pairs[*it].second);
      pairs.erase(pairs.begin() + static_cast<long>(*it));
    }
  }
  close_all();
}

}  // namespace navmark::testing
