#include "client/live/nmea.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

namespace navmark::client::live {
namespace {

std::vector<std::string> Fields(const std::string& sentence) {
  // "$BODY*hh\r\n" -> the comma-separated fields of BODY.
  const std::string body = sentence.substr(1, sentence.find('*') - 1);
  std::vector<std::string> f;
  size_t start = 0;
  while (true) {
    const size_t c = body.find(',', start);
    f.push_back(body.substr(start, c == std::string::npos ? std::string::npos : c - start));
    if (c == std::string::npos) return f;
    start = c + 1;
  }
}

bool ChecksumHolds(const std::string& s) {
  const size_t star = s.find('*');
  if (s[0] != '$' || star == std::string::npos || s.substr(s.size() - 2) != "\r\n") return false;
  unsigned x = 0;
  for (size_t i = 1; i < star; ++i) x ^= static_cast<unsigned char>(s[i]);
  return std::strtoul(s.substr(star + 1, 2).c_str(), nullptr, 16) == x;
}

NmeaFix AFix() {
  NmeaFix f;
  f.utc_s = 1766143425.25;  // 2025-12-19 11:23:45.25 UTC
  f.valid = true;
  f.lat_deg = -8.0123456;
  f.lon_deg = -34.9876543;
  f.msl_height_m = 1523.4;
  f.geoid_separation_m = -5.2;
  f.sigma_n_m = 3;
  f.sigma_e_m = 4;
  f.sigma_d_m = 10;
  f.speed_mps = 51.4444;
  f.course_deg = -90;
  f.satellites = 10;
  f.hdop = 5;
  return f;
}

TEST(Nmea, ChecksumIsTheXorOfTheBody) {
  // The textbook example of NMEA 0183's GGA (checksum 47).
  EXPECT_EQ(NmeaChecksum("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"), "*47");
}

TEST(Nmea, GgaCarriesPositionHeightAndQuality) {
  const std::string s = Gga(AFix());
  EXPECT_TRUE(ChecksumHolds(s)) << s;
  const auto f = Fields(s);
  ASSERT_EQ(f.size(), 15u) << s;
  EXPECT_EQ(f[0], "GPGGA");
  EXPECT_EQ(f[1], "112345.25");
  // 8.0123456 deg = 8 deg 0.740736 min.
  EXPECT_EQ(f[2], "0800.740736");
  EXPECT_EQ(f[3], "S");
  EXPECT_EQ(f[4], "03459.259258");
  EXPECT_EQ(f[5], "W");
  EXPECT_EQ(f[6], "1");
  EXPECT_EQ(f[7], "10");
  EXPECT_EQ(f[9], "1523.40");
  EXPECT_EQ(f[11], "-5.20");
}

TEST(Nmea, NoFixClaimsNoPosition) {
  NmeaFix f = AFix();
  f.valid = false;
  for (const std::string& s : {Gga(f), Rmc(f), Gst(f)}) {
    EXPECT_TRUE(ChecksumHolds(s)) << s;
    EXPECT_EQ(s.find("0800."), std::string::npos) << s;
  }
  EXPECT_EQ(Fields(Gga(f))[6], "0");
  EXPECT_EQ(Fields(Rmc(f))[2], "V");
}

TEST(Nmea, RmcCarriesSpeedCourseAndDate) {
  const auto f = Fields(Rmc(AFix()));
  EXPECT_EQ(f[2], "A");
  EXPECT_NEAR(std::stod(f[7]), 100.0, 0.01);  // knots
  EXPECT_EQ(f[8], "270.0");
  EXPECT_EQ(f[9], "191225");
}

TEST(Nmea, GstCarriesSigmasAndTheEllipse) {
  NmeaFix fix = AFix();
  auto f = Fields(Gst(fix));
  ASSERT_EQ(f.size(), 9u);
  EXPECT_EQ(f[6], "3.00");
  EXPECT_EQ(f[7], "4.00");
  EXPECT_EQ(f[8], "10.00");
  EXPECT_EQ(f[3], "4.00");  // no correlation: the axes are east (major) and north
  EXPECT_EQ(f[4], "3.00");
  EXPECT_EQ(f[5], "90.0");
  // Fully correlated north and east: the ellipse lies along north-east, its minor axis gone.
  fix.sigma_e_m = 3;
  fix.cov_ne_m2 = 9;
  f = Fields(Gst(fix));
  EXPECT_NEAR(std::stod(f[3]), 3 * std::sqrt(2.0), 0.01);
  EXPECT_NEAR(std::stod(f[4]), 0, 0.01);
  EXPECT_EQ(f[5], "45.0");
}

TEST(Nmea, TimeOfDayNeverPrintsSixtySeconds) {
  NmeaFix f = AFix();
  f.utc_s = 86400.0 * 20000 + 59.999;
  EXPECT_EQ(Fields(Gga(f))[1], "000100.00");
}

}  // namespace
}  // namespace navmark::client::live
