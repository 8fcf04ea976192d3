// NMEA 0183 sentences for an autopilot's GPS port: GGA (position, quality), RMC (position,
// speed, course, date) and GST (the position's standard deviations and error ellipse), the
// three that ArduPilot's and PX4's NMEA drivers and gpsd read (NMEA 0183 v4.10; gpsd's
// "NMEA 0183 Revealed" for the fields receivers actually fill).
#pragma once

#include <cstdint>
#include <string>

namespace navmark::client::live {

// One navigation solution as a GPS receiver would report it.
struct NmeaFix {
  // UTC: seconds since the Unix epoch (the date for RMC, the time of day for all three).
  double utc_s = 0;
  bool valid = false;  // false: quality 0 and status V, no position is claimed
  double lat_deg = 0, lon_deg = 0;
  // Height above mean sea level and the geoid's height above the ellipsoid (GGA's two
  // fields; their sum is the ellipsoidal height).
  double msl_height_m = 0, geoid_separation_m = 0;
  // Standard deviations (m) of north, east and height, and the north-east covariance (m^2).
  double sigma_n_m = 0, sigma_e_m = 0, sigma_d_m = 0, cov_ne_m2 = 0;
  double speed_mps = 0, course_deg = 0;  // over the ground; course from true north
  int satellites = 0;                    // GGA's count "in use" (see docs/aircraft.md)
  double hdop = 99.9;
};

// "*hh": the XOR of every character between '$' and '*' (exclusive), as two upper-case hex digits.
std::string NmeaChecksum(const std::string& body);
// Each sentence complete: "$GPGGA,...*hh\r\n".
std::string Gga(const NmeaFix& fix);
std::string Rmc(const NmeaFix& fix);
std::string Gst(const NmeaFix& fix);

}  // namespace navmark::client::live
