#include "client/live/nmea_solution.h"

#include <cmath>

namespace navmark::client::live {

NmeaFix SolutionAt(const std::optional<SolutionSnapshot>& snap, const TimedIns& newest,
                   const std::optional<TimedIns>& previous, double age_s, double utc_s,
                   const NmeaPolicy& policy) {
  const InsSample& s = newest.ins;
  const common::Geodetic ins{common::DegToRad(s.lat_deg), common::DegToRad(s.lon_deg), s.height_m};
  common::Geodetic at = ins;
  Eigen::Matrix3d cov;
  cov << s.var_n_m2, s.cov_ne_m2, 0, s.cov_ne_m2, s.var_e_m2, 0, 0, 0, s.var_d_m2;
  if (snap) {
    // The INS's error at the frame (INS minus fused, NED at the fused position), carried to
    // the newest sample by the estimated velocity error.
    const double dt = std::max(newest.time_s - snap->time_s, 0.0);
    Eigen::Vector3d offset = common::LocalNed(snap->fused).ToNed(snap->ins);
    offset.x() += snap->velocity_error.x() * dt;
    offset.y() += snap->velocity_error.y() * dt;
    at = common::LocalNed(ins).FromNed(-offset);
    cov = snap->cov_ned;
    cov(0, 0) += std::pow(snap->velocity_sigma.x() * dt, 2);
    cov(1, 1) += std::pow(snap->velocity_sigma.y() * dt, 2);
  }
  NmeaFix f;
  f.utc_s = utc_s;
  f.lat_deg = common::RadToDeg(at.lat);
  f.lon_deg = common::RadToDeg(at.lon);
  f.msl_height_m = at.height - policy.geoid_separation_m;
  f.geoid_separation_m = policy.geoid_separation_m;
  f.sigma_n_m = std::sqrt(std::max(cov(0, 0), 0.0));
  f.sigma_e_m = std::sqrt(std::max(cov(1, 1), 0.0));
  f.sigma_d_m = std::sqrt(std::max(cov(2, 2), 0.0));
  f.cov_ne_m2 = cov(0, 1);
  // HDOP as receivers mean it is geometry alone; with no satellites, the nearest honest number
  // is the horizontal sigma in metres over a nominal 1 m user range error (docs/aircraft.md).
  f.hdop = std::min(std::hypot(f.sigma_n_m, f.sigma_e_m), 99.9);
  if (previous && newest.time_s > previous->time_s) {
    const common::Geodetic p{common::DegToRad(previous->ins.lat_deg),
                             common::DegToRad(previous->ins.lon_deg), previous->ins.height_m};
    const Eigen::Vector3d d = common::LocalNed(p).ToNed(ins);
    const double dt = newest.time_s - previous->time_s;
    f.speed_mps = std::hypot(d.x(), d.y()) / dt;
    f.course_deg = common::RadToDeg(std::atan2(d.y(), d.x()));
  }
  const bool finite = std::isfinite(f.lat_deg) && std::isfinite(f.lon_deg) &&
                      std::isfinite(f.sigma_n_m) && std::isfinite(f.sigma_e_m);
  f.valid = finite && age_s <= policy.stale_s && f.sigma_n_m <= policy.max_sigma_m &&
            f.sigma_e_m <= policy.max_sigma_m;
  f.satellites = f.valid ? policy.satellites : 0;
  return f;
}

}  // namespace navmark::client::live
