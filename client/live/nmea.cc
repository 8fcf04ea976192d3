#include "client/live/nmea.h"

#include <cmath>
#include <cstdio>
#include <ctime>

namespace navmark::client::live {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string Sentence(const std::string& body) { return "$" + body + NmeaChecksum(body) + "\r\n"; }

// hhmmss.ss of the UTC time; the date ddmmyy for RMC.
std::string TimeOfDay(double utc_s) {
  const double day_s = std::fmod(std::fmod(utc_s, 86400.0) + 86400.0, 86400.0);
  // Rounded to the hundredth first, so that 59.999 s does not print as "60.00".
  const int64_t cs = std::llround(day_s * 100) % (86400 * 100);
  char b[48];
  std::snprintf(b, sizeof b, "%02d%02d%05.2f", int(cs / 360000), int(cs / 6000 % 60),
                double(cs % 6000) / 100);
  return b;
}
std::string Date(double utc_s) {
  const std::time_t t = std::time_t(std::floor(utc_s));
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[40];
  std::snprintf(b, sizeof b, "%02d%02d%02d", tm.tm_mday % 100, (tm.tm_mon + 1) % 100,
                tm.tm_year % 100);
  return b;
}
// ddmm.mmmmmm,N / dddmm.mmmmmm,E: 1e-6 minute is 2 mm.
std::string Angle(double deg, bool lat) {
  const char hemi = lat ? (deg < 0 ? 'S' : 'N') : (deg < 0 ? 'W' : 'E');
  const int64_t micro_min = std::llround(std::abs(deg) * 60e6);
  const int64_t d = micro_min / 60000000, m = micro_min % 60000000;
  char b[96];
  std::snprintf(b, sizeof b, lat ? "%02lld%02lld.%06lld,%c" : "%03lld%02lld.%06lld,%c",
                static_cast<long long>(d), static_cast<long long>(m / 1000000),
                static_cast<long long>(m % 1000000), hemi);
  return b;
}

}  // namespace

std::string NmeaChecksum(const std::string& body) {
  unsigned char x = 0;
  for (char c : body) x ^= static_cast<unsigned char>(c);
  char b[4];
  std::snprintf(b, sizeof b, "*%02X", x);
  return b;
}

std::string Gga(const NmeaFix& f) {
  char b[320];
  if (!f.valid) {
    std::snprintf(b, sizeof b, "GPGGA,%s,,,,,0,00,99.9,,M,,M,,", TimeOfDay(f.utc_s).c_str());
    return Sentence(b);
  }
  std::snprintf(b, sizeof b, "GPGGA,%s,%s,%s,1,%02d,%.1f,%.2f,M,%.2f,M,,",
                TimeOfDay(f.utc_s).c_str(), Angle(f.lat_deg, true).c_str(),
                Angle(f.lon_deg, false).c_str(), f.satellites, f.hdop, f.msl_height_m,
                f.geoid_separation_m);
  return Sentence(b);
}

std::string Rmc(const NmeaFix& f) {
  char b[320];
  if (!f.valid) {
    std::snprintf(b, sizeof b, "GPRMC,%s,V,,,,,,,%s,,,N", TimeOfDay(f.utc_s).c_str(),
                  Date(f.utc_s).c_str());
    return Sentence(b);
  }
  // Mode indicator "E" (estimated, dead reckoning) would make some drivers refuse the fix;
  // "A" with the solution's sigma in GST says what NavMark knows (docs/aircraft.md).
  std::snprintf(b, sizeof b, "GPRMC,%s,A,%s,%s,%.2f,%.1f,%s,,,A", TimeOfDay(f.utc_s).c_str(),
                Angle(f.lat_deg, true).c_str(), Angle(f.lon_deg, false).c_str(),
                f.speed_mps / 0.514444, std::fmod(f.course_deg + 360.0, 360.0),
                Date(f.utc_s).c_str());
  return Sentence(b);
}

std::string Gst(const NmeaFix& f) {
  char b[320];
  if (!f.valid) {
    std::snprintf(b, sizeof b, "GPGST,%s,,,,,,,", TimeOfDay(f.utc_s).c_str());
    return Sentence(b);
  }
  // The horizontal error ellipse from the 2x2 covariance: its axes' sigmas and the major
  // axis's orientation from true north.
  const double vn = f.sigma_n_m * f.sigma_n_m, ve = f.sigma_e_m * f.sigma_e_m, c = f.cov_ne_m2;
  const double mean = (vn + ve) / 2, half = std::hypot((vn - ve) / 2, c);
  const double major = std::sqrt(std::max(mean + half, 0.0));
  const double minor = std::sqrt(std::max(mean - half, 0.0));
  double orient = 0.5 * std::atan2(2 * c, vn - ve) * 180 / kPi;  // from north towards east
  if (orient < 0) orient += 180;
  const double rms = std::sqrt(vn + ve + f.sigma_d_m * f.sigma_d_m);
  std::snprintf(b, sizeof b, "GPGST,%s,%.2f,%.2f,%.2f,%.1f,%.2f,%.2f,%.2f",
                TimeOfDay(f.utc_s).c_str(), rms, major, minor, orient, f.sigma_n_m, f.sigma_e_m,
                f.sigma_d_m);
  return Sentence(b);
}

}  // namespace navmark::client::live
