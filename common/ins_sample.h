// The INS solution at an instant: position and attitude with their uncertainty, and how much
// the position variance grew since the previous sample (the INS delta's own error). One type
// from the flight folder's poses.csv (its ins_ columns) and the live INS lines to the navigator.
#pragma once

namespace navmark::common {

struct InsSample {
  double lat_deg = 0, lon_deg = 0, height_m = 0;  // WGS 84, ellipsoidal height
  double roll_deg = 0, pitch_deg = 0, yaw_deg = 0;
  double var_n_m2 = 0, var_e_m2 = 0, var_d_m2 = 0, cov_ne_m2 = 0;  // NED, m^2
  double sigma_roll_deg = 0, sigma_pitch_deg = 0, sigma_yaw_deg = 0;
  double dvar_n_m2 = 0, dvar_e_m2 = 0, dvar_d_m2 = 0;

  bool operator==(const InsSample&) const = default;
};

// The sample a fraction w (0..1) of the way from a to b: positions, attitudes (the short way
// round), covariances and sigmas interpolated; dvar_* are b's (what they mean between two
// samples is the caller's to say).
InsSample Interpolate(const InsSample& a, const InsSample& b, double w);

}  // namespace navmark::common
