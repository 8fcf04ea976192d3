// The INS's link: over a serial device (a pseudo-terminal stands for it) the lines come whole
// however the bytes are split, and a device that vanishes is said, not fatal; over UDP a
// datagram; a bad baud or address is refused saying what is wrong.
#include "client/live/ins_link.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

#include "client/live/udp.h"

namespace navmark::client::live {
namespace {

// A pseudo-terminal: the test writes on `master`, the link reads the slave at `name`.
struct Pty {
  int master = -1;
  std::string name;
  Pty() {
    master = posix_openpt(O_RDWR | O_NOCTTY);
    if (master >= 0 && grantpt(master) == 0 && unlockpt(master) == 0) name = ptsname(master);
  }
  ~Pty() {
    if (master >= 0) close(master);
  }
  void Write(const std::string& s) const {
    ASSERT_EQ(write(master, s.data(), s.size()), ssize_t(s.size()));
  }
};

std::string ReceiveAll(InsLink& link, int tries) {
  std::string got;
  for (int i = 0; i < tries; ++i) {
    auto d = link.Receive(50);
    EXPECT_TRUE(d.ok()) << d.status().ToString();
    if (d.ok() && *d) got += **d;
  }
  return got;
}

TEST(InsLink, ASerialDeviceGivesWholeLinesHoweverTheBytesAreSplit) {
  Pty pty;
  ASSERT_FALSE(pty.name.empty());
  auto link = InsLink::Open(pty.name, 115200);
  ASSERT_TRUE(link.ok()) << link.status().ToString();
  EXPECT_EQ((*link)->describe(), "serial " + pty.name + " at 115200");
  pty.Write("ins,1,2,");
  EXPECT_EQ(ReceiveAll(**link, 3), "") << "half a line is kept until its end comes";
  pty.Write("3\nins,4\nins,5");
  EXPECT_EQ(ReceiveAll(**link, 3), "ins,1,2,3\nins,4\n");
  pty.Write(",6\n");
  EXPECT_EQ(ReceiveAll(**link, 3), "ins,5,6\n");
}

TEST(InsLink, ADeviceThatVanishesIsSaidAndTheLinkGoesOn) {
  auto pty = std::make_unique<Pty>();
  auto link = InsLink::Open(pty->name, 115200);
  ASSERT_TRUE(link.ok());
  pty->Write("ins,1\n");
  EXPECT_EQ(ReceiveAll(**link, 2), "ins,1\n");
  pty.reset();  // unplugged
  // Receive keeps returning (nothing), never an error that would stop the INS thread.
  EXPECT_EQ(ReceiveAll(**link, 5), "");
  EXPECT_EQ((*link)->reopened(), 0) << "the pseudo-terminal is gone for good";
}

TEST(InsLink, UdpGivesTheDatagram) {
  // A free port: bound, read, released, then the link's.
  int port = 0;
  {
    auto probe = UdpReceiver::Bind("127.0.0.1:0");
    ASSERT_TRUE(probe.ok());
    port = probe->port();
  }
  const std::string at = "127.0.0.1:" + std::to_string(port);
  auto link = InsLink::Open(at, 115200);
  ASSERT_TRUE(link.ok()) << link.status().ToString();
  EXPECT_EQ((*link)->describe(), "udp " + at);
  auto tx = UdpSender::Open(at);
  ASSERT_TRUE(tx.ok());
  ASSERT_TRUE(tx->Send("ins,1\nins,2\n").ok());
  EXPECT_EQ(ReceiveAll(**link, 3), "ins,1\nins,2\n");
}

TEST(InsLink, RefusesABadBaudOrAddressSayingWhy) {
  auto baud = InsLink::Open("/dev/ttyUSB9", 12345);
  ASSERT_FALSE(baud.ok());
  EXPECT_NE(baud.status().message().find("baud rate 12345"), std::string::npos);
  auto gone = InsLink::Open("/dev/ttyUSB9", 115200);
  ASSERT_FALSE(gone.ok());
  EXPECT_NE(gone.status().message().find("cannot open '/dev/ttyUSB9'"), std::string::npos);
  EXPECT_FALSE(InsLink::Open("nowhere", 115200).ok());
}

}  // namespace
}  // namespace navmark::client::live
