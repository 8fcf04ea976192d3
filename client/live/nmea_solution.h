// What goes to the autopilot between frames: the fused solution after the last frame carried
// forward on the newest INS sample (the INS's motion since, less the error the filter
// estimated, its velocity error integrated), with the covariance grown by that velocity
// error's sigma. "No fix" (quality 0) when the INS has gone stale or the solution's sigma
// passed the threshold: a position NavMark does not hold is never sent as fresh.
#pragma once

#include <Eigen/Core>
#include <optional>

#include "client/live/ins_line.h"
#include "client/live/nmea.h"
#include "common/geodesy.h"

namespace navmark::client::live {

// The navigation solution after a frame (client::NavOutcome), with the INS it corrected.
struct SolutionSnapshot {
  double time_s = 0;
  common::Geodetic fused;  // radians, ellipsoidal height
  Eigen::Matrix3d cov_ned = Eigen::Matrix3d::Zero();
  common::Geodetic ins;                                      // the INS's at that time
  Eigen::Vector2d velocity_error = Eigen::Vector2d::Zero();  // the INS's, m/s N, E
  Eigen::Vector2d velocity_sigma = Eigen::Vector2d::Zero();
};

struct NmeaPolicy {
  double max_sigma_m = 50;        // beyond this horizontal sigma (either axis): quality 0
  double stale_s = 1.0;           // no INS sample for this long: quality 0
  double geoid_separation_m = 0;  // GGA's: the MSL height is the ellipsoidal minus it
  int satellites = 10;            // GGA's count with a fix (docs/aircraft.md: why a count at all)
};

// The fix to send at the newest INS sample (`newest`, arrived `age_s` ago; `previous` the one
// before, for speed and course), from the last frame's snapshot (none before the first frame:
// the INS's own solution and covariance). `utc_s`: the UTC of the newest sample.
NmeaFix SolutionAt(const std::optional<SolutionSnapshot>& snapshot, const TimedIns& newest,
                   const std::optional<TimedIns>& previous, double age_s, double utc_s,
                   const NmeaPolicy& policy);

}  // namespace navmark::client::live
