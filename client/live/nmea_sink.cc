#include "client/live/nmea_sink.h"

#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "client/live/serial_port.h"
#include "client/live/udp.h"

namespace navmark::client::live {
namespace {

class UdpSink : public NmeaSink {
 public:
  UdpSink(UdpSender s, const std::string& to) : s_(std::move(s)) { describe_ = "udp " + to; }
  common::Status Write(const std::string& sentences) override {
    // One datagram per sentence, as GPS-over-UDP bridges send them.
    size_t start = 0;
    while (start < sentences.size()) {
      size_t end = sentences.find('\n', start);
      end = end == std::string::npos ? sentences.size() : end + 1;
      if (auto st = s_.Send(sentences.substr(start, end - start)); !st.ok()) {
        ++dropped_;
        return st;
      }
      start = end;
    }
    return common::OkStatus();
  }

 private:
  UdpSender s_;
};

// A file descriptor written without blocking: a pty's master, a serial port, a file.
class FdSink : public NmeaSink {
 public:
  FdSink(int fd, std::string path, std::string link, int baud)
      : fd_(fd), path_(std::move(path)), link_(std::move(link)), baud_(baud) {}
  ~FdSink() override {
    if (fd_ >= 0) close(fd_);
    if (!link_.empty()) std::filesystem::remove(link_);
  }
  common::Status Write(const std::string& s) override {
    if (fd_ < 0 && link_.empty()) {
      // The device vanished earlier: try it again.
      auto fd = OpenDevice(path_, baud_);
      if (!fd.ok()) {
        ++dropped_;
        return fd.status();
      }
      fd_ = *fd;
    }
    const ssize_t n = write(fd_, s.data(), s.size());
    if (n == ssize_t(s.size())) return common::OkStatus();
    ++dropped_;
    if (n >= 0 || errno == EAGAIN || errno == EWOULDBLOCK)
      return common::OkStatus();                                    // slow reader
    if (errno == EIO && !link_.empty()) return common::OkStatus();  // the pty has no reader yet
    const std::string why = std::strerror(errno);
    if (link_.empty()) {
      close(fd_);
      fd_ = -1;
    }
    return common::Unavailable("cannot write NMEA to " + path_ + ": " + why +
                               " (will reopen it on the next sentence)");
  }
  static common::StatusOr<int> OpenDevice(const std::string& path, int baud);

 private:
  int fd_;
  std::string path_, link_;
  int baud_;
};

common::StatusOr<int> FdSink::OpenDevice(const std::string& path, int baud) {
  auto fd = OpenSerial(path, O_WRONLY, baud);
  if (!fd.ok()) return common::Unavailable(fd.status().message() + " (the NMEA stream)");
  return fd;
}

}  // namespace

common::StatusOr<std::unique_ptr<NmeaSink>> NmeaSink::Open(const std::string& spec, int baud) {
  if (BaudConstant(baud) == 0) {
    return common::InvalidArgument("NMEA baud rate " + std::to_string(baud) +
                                   " is not one of 4800, 9600, 19200, 38400, 57600, 115200, "
                                   "230400");
  }
  if (spec.rfind("udp:", 0) == 0) {
    const std::string to = spec.substr(4);
    NAVMARK_ASSIGN_OR_RETURN(UdpSender s, UdpSender::Open(to));
    return std::unique_ptr<NmeaSink>(new UdpSink(std::move(s), to));
  }
  if (spec.rfind("pty:", 0) == 0) {
    const std::string link = spec.substr(4);
    if (link.empty()) return common::InvalidArgument("pty: needs a path to link the terminal at");
    const int m = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (m < 0 || grantpt(m) != 0 || unlockpt(m) != 0) {
      if (m >= 0) close(m);
      return common::Unavailable(std::string("cannot create a pseudo-terminal: ") +
                                 std::strerror(errno));
    }
    char name[128];
    if (ptsname_r(m, name, sizeof name) != 0) {
      close(m);
      return common::Unavailable("cannot name the pseudo-terminal");
    }
    // The slave raw, so that a reader gets the sentences as written (no echo, no CR mapping).
    if (const int s = open(name, O_RDWR | O_NOCTTY | O_CLOEXEC); s >= 0) {
      MakeRawTerminal(s, 115200);
      close(s);
    }
    // The link by write-then-rename, so that a reader never finds a half-made one.
    const std::string tmp = link + ".tmp";
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    std::filesystem::create_symlink(name, tmp, ec);
    if (!ec) std::filesystem::rename(tmp, link, ec);
    if (ec) {
      close(m);
      return common::Unavailable("cannot link the pseudo-terminal at '" + link +
                                 "': " + ec.message());
    }
    auto sink = std::make_unique<FdSink>(m, name, link, baud);
    sink->describe_ = std::string("pty ") + name + " linked at " + link;
    return std::unique_ptr<NmeaSink>(std::move(sink));
  }
  if (spec.empty()) return common::InvalidArgument("no NMEA output given");
  NAVMARK_ASSIGN_OR_RETURN(const int fd, FdSink::OpenDevice(spec, baud));
  auto sink = std::make_unique<FdSink>(fd, spec, "", baud);
  sink->describe_ = spec;
  return std::unique_ptr<NmeaSink>(std::move(sink));
}

}  // namespace navmark::client::live
