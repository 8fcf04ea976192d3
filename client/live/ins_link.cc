#include "client/live/ins_link.h"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

#include "client/live/serial_port.h"
#include "client/live/udp.h"
#include "common/log.h"

namespace navmark::client::live {
namespace {

class UdpLink : public InsLink {
 public:
  UdpLink(UdpReceiver rx, const std::string& at) : rx_(std::move(rx)) { describe_ = "udp " + at; }
  common::StatusOr<std::optional<std::string>> Receive(int timeout_ms) override {
    return rx_.Receive(timeout_ms);
  }

 private:
  UdpReceiver rx_;
};

class SerialLink : public InsLink {
 public:
  SerialLink(int fd, std::string path, int baud) : fd_(fd), path_(std::move(path)), baud_(baud) {
    describe_ = "serial " + path_ + " at " + std::to_string(baud);
  }
  ~SerialLink() override {
    if (fd_ >= 0) close(fd_);
  }
  common::StatusOr<std::optional<std::string>> Receive(int timeout_ms) override {
    if (fd_ < 0 && !Reopen(timeout_ms)) return std::optional<std::string>();
    pollfd p{fd_, POLLIN, 0};
    const int r = poll(&p, 1, timeout_ms);
    if (r < 0 && errno != EINTR)
      return common::Unavailable(std::string("poll: ") + std::strerror(errno));
    if (r <= 0) return std::optional<std::string>();
    char buf[4096];
    const ssize_t n = read(fd_, buf, sizeof buf);
    if (n > 0) {
      partial_.append(buf, size_t(n));
      const size_t last = partial_.rfind('\n');
      if (last == std::string::npos) {
        // A line longer than any INS line: noise on the port; keep the tail only.
        if (partial_.size() > 4096) partial_.erase(0, partial_.size() - 512);
        return std::optional<std::string>();
      }
      std::string lines = partial_.substr(0, last + 1);
      partial_.erase(0, last + 1);
      return std::optional<std::string>(std::move(lines));
    }
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) return std::optional<std::string>();
    // End of file or an error with data waiting (POLLHUP, EIO): the device has gone.
    common::log::Warn("ins_device_lost", {{"device", path_},
                                          {"error", n < 0 ? std::strerror(errno) : "closed"},
                                          {"what_to_do",
                                           "check its cable; opened again every second, the "
                                           "solution coasts meanwhile"}});
    close(fd_);
    fd_ = -1;
    partial_.clear();
    last_try_ = Now();
    return std::optional<std::string>();
  }

 private:
  static double Now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }
  bool Reopen(int timeout_ms) {
    if (Now() - last_try_ < 1) {
      poll(nullptr, 0, timeout_ms);
      return false;
    }
    last_try_ = Now();
    auto fd = OpenSerial(path_, O_RDONLY, baud_);
    if (!fd.ok()) return false;
    fd_ = *fd;
    ++reopened_;
    common::log::Info("ins_device_back", {{"device", path_}});
    return true;
  }

  int fd_;
  std::string path_;
  int baud_;
  std::string partial_;
  double last_try_ = 0;
};

}  // namespace

common::StatusOr<std::unique_ptr<InsLink>> InsLink::Open(const std::string& spec, int baud) {
  if (spec.rfind("/dev/", 0) == 0) {
    if (BaudConstant(baud) == 0) {
      return common::InvalidArgument("baud rate " + std::to_string(baud) +
                                     " is not one of 4800, 9600, 19200, 38400, 57600, 115200, "
                                     "230400");
    }
    auto fd = OpenSerial(spec, O_RDONLY, baud);
    if (!fd.ok()) return common::Unavailable(fd.status().message() + " (the INS's lines)");
    return std::unique_ptr<InsLink>(new SerialLink(*fd, spec, baud));
  }
  NAVMARK_ASSIGN_OR_RETURN(UdpReceiver rx, UdpReceiver::Bind(spec));
  return std::unique_ptr<InsLink>(new UdpLink(std::move(rx), spec));
}

}  // namespace navmark::client::live
