// Where the NMEA stream goes: "udp:HOST:PORT" (datagrams, one sentence each), "pty:PATH" (a
// pseudo-terminal, its slave linked at PATH, for a reader that wants a serial device: gpsd,
// an autopilot's SITL), or a device path (a serial port, set raw at `baud`; or a file).
// A reader that is slow or gone never blocks the navigator: what cannot be written at once is
// dropped and counted.
#pragma once

#include <memory>
#include <string>

#include "common/status.h"

namespace navmark::client::live {

class NmeaSink {
 public:
  // INVALID_ARGUMENT for a spec that is none of the above or a baud rate a port cannot take;
  // UNAVAILABLE when it cannot be opened.
  static common::StatusOr<std::unique_ptr<NmeaSink>> Open(const std::string& spec, int baud);
  virtual ~NmeaSink() = default;
  // Writes one or more whole sentences. A device that vanished is reopened on a later write;
  // the error says so and the caller logs it.
  virtual common::Status Write(const std::string& sentences) = 0;
  // Sentences dropped because the reader was not keeping up (or gone).
  int64_t dropped() const { return dropped_; }
  // What the stream goes to, for the log ("udp 127.0.0.1:10110", "pty /dev/pts/3 as PATH").
  const std::string& describe() const { return describe_; }

 protected:
  int64_t dropped_ = 0;
  std::string describe_;
};

}  // namespace navmark::client::live
