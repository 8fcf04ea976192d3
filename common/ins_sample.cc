#include "common/ins_sample.h"

#include <cmath>

namespace navmark::common {
namespace {

double Lerp(double a, double b, double w) { return a + (b - a) * w; }
// Angles in degrees, the short way round, in (-180, 180].
double LerpDeg(double a, double b, double w) {
  const double d = std::fmod(b - a + 540.0, 360.0) - 180.0;
  double v = a + d * w;
  if (v > 180) v -= 360;
  if (v <= -180) v += 360;
  return v;
}

}  // namespace

InsSample Interpolate(const InsSample& a, const InsSample& b, double w) {
  if (w == 1.0) return b;
  InsSample out = b;
  out.lat_deg = Lerp(a.lat_deg, b.lat_deg, w);
  out.lon_deg = LerpDeg(a.lon_deg, b.lon_deg, w);
  out.height_m = Lerp(a.height_m, b.height_m, w);
  out.roll_deg = LerpDeg(a.roll_deg, b.roll_deg, w);
  out.pitch_deg = Lerp(a.pitch_deg, b.pitch_deg, w);
  out.yaw_deg = LerpDeg(a.yaw_deg, b.yaw_deg, w);
  out.var_n_m2 = Lerp(a.var_n_m2, b.var_n_m2, w);
  out.var_e_m2 = Lerp(a.var_e_m2, b.var_e_m2, w);
  out.var_d_m2 = Lerp(a.var_d_m2, b.var_d_m2, w);
  out.cov_ne_m2 = Lerp(a.cov_ne_m2, b.cov_ne_m2, w);
  out.sigma_roll_deg = Lerp(a.sigma_roll_deg, b.sigma_roll_deg, w);
  out.sigma_pitch_deg = Lerp(a.sigma_pitch_deg, b.sigma_pitch_deg, w);
  out.sigma_yaw_deg = Lerp(a.sigma_yaw_deg, b.sigma_yaw_deg, w);
  return out;
}

}  // namespace navmark::common
