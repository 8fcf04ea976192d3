// A serial port (or a pseudo-terminal, or a file standing for one) opened raw and without
// blocking, at a baud rate: the NMEA stream out to an autopilot's GPS port, the INS's lines in.
#pragma once

#include <string>

#include "common/status.h"

namespace navmark::client::live {

// 0 for a rate the live link does not offer (4800 to 230400 are).
unsigned BaudConstant(int baud);

// Makes a terminal raw (no echo, no line editing, no CR mapping) at `baud` (kept when 0).
void MakeRawTerminal(int fd, int baud);

// Opens `path` with `flags` (O_RDONLY or O_WRONLY; O_NONBLOCK, O_NOCTTY and O_CLOEXEC are
// added; a path outside /dev/ is created for writing) and, when it is a terminal, makes it raw
// at `baud`. UNAVAILABLE with the system's reason.
common::StatusOr<int> OpenSerial(const std::string& path, int flags, int baud);

}  // namespace navmark::client::live
