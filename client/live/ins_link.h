// Where the INS's lines (docs/formats.md, "INS lines") come in: a UDP port ("HOST:PORT") or a
// serial device ("/dev/ttyUSB1", at a baud rate). A serial INS that vanishes (unplugged, its
// driver reset) is opened again every second; the lines meanwhile are what is lost.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "common/status.h"

namespace navmark::client::live {

class InsLink {
 public:
  // INVALID_ARGUMENT for a malformed address or baud; UNAVAILABLE for a port that is taken or
  // a device that cannot be opened.
  static common::StatusOr<std::unique_ptr<InsLink>> Open(const std::string& spec, int baud);
  virtual ~InsLink() = default;
  // Text holding whole lines that came (a datagram, or what a serial port delivered up to its
  // last newline), or nullopt after timeout_ms with none.
  virtual common::StatusOr<std::optional<std::string>> Receive(int timeout_ms) = 0;
  // "udp 0.0.0.0:10120", "serial /dev/ttyUSB1 at 115200"
  const std::string& describe() const { return describe_; }
  // How often a serial device was opened again after it vanished.
  int64_t reopened() const { return reopened_; }

 protected:
  std::string describe_;
  int64_t reopened_ = 0;
};

}  // namespace navmark::client::live
