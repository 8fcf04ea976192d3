#include "client/live/serial_port.h"

#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace navmark::client::live {
unsigned BaudConstant(int baud) {
  switch (baud) {
    case 4800:
      return B4800;
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    default:
      return 0;
  }
}

void MakeRawTerminal(int fd, int baud) {
  termios t{};
  if (tcgetattr(fd, &t) != 0) return;
  cfmakeraw(&t);
  if (const speed_t speed = BaudConstant(baud)) {
    cfsetispeed(&t, speed);
    cfsetospeed(&t, speed);
  }
  tcsetattr(fd, TCSANOW, &t);
}

common::StatusOr<int> OpenSerial(const std::string& path, int flags, int baud) {
  const bool is_device = path.rfind("/dev/", 0) == 0;
  const bool writing = (flags & O_ACCMODE) != O_RDONLY;
  flags |= O_NOCTTY | O_NONBLOCK | O_CLOEXEC;
  if (!is_device && writing) flags |= O_CREAT | O_APPEND;
  const int fd = open(path.c_str(), flags, 0644);
  if (fd < 0) return common::Unavailable("cannot open '" + path + "': " + std::strerror(errno));
  if (isatty(fd)) MakeRawTerminal(fd, baud);
  return fd;
}

}  // namespace navmark::client::live
