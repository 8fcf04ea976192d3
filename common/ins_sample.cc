#include "common/ins_sample.h"

#include <cmath>
#include <initializer_list>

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
  // Angles that wrap (longitude, roll, heading) go the short way round the circle.
  for (double InsSample::*m : {&InsSample::lon_deg, &InsSample::roll_deg, &InsSample::yaw_deg})
    out.*m = LerpDeg(a.*m, b.*m, w);
  for (double InsSample::*m :
       {&InsSample::lat_deg, &InsSample::height_m, &InsSample::pitch_deg, &InsSample::var_n_m2,
        &InsSample::var_e_m2, &InsSample::var_d_m2, &InsSample::cov_ne_m2,
        &InsSample::sigma_roll_deg, &InsSample::sigma_pitch_deg, &InsSample::sigma_yaw_deg})
    out.*m = Lerp(a.*m, b.*m, w);
  return out;
}

}  // namespace navmark::common
