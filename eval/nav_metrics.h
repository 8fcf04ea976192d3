// The navigation solution (nav.csv) against the truth: its error, its consistency (NEES of the
// position against chi-square with 3 degrees of freedom, the share inside 1 sigma per axis),
// beside the raw fixes and the INS alone on the same frames, and how it coasts through
// stretches without a fix (the error at the stretch's end against its sigma and the INS's),
// and its attitude (the INS's minus the solution's estimate of its error) against the truth.
#pragma once

#include <vector>

#include "common/status.h"
#include "flight/flight_folder.h"
#include "flight/run_folder.h"

namespace navmark::eval {

struct NavPoint {
  double time_s = 0;
  double n = 0, e = 0, d = 0;  // solution - truth, NED at the truth (m)
  double sigma_n = 0, sigma_e = 0, sigma_d = 0;
  double fix_h = -1;  // this frame's raw fix, horizontal error (m); -1: none
  double ins_h = 0;   // the INS alone, horizontal error (m)
  double nees = 0;    // position NEES (3 degrees of freedom)
};

struct NavMetrics {
  int rows = 0, scored = 0;                           // rows in nav.csv; from the first fix used on
  int used = 0, refused = 0, reset = 0, skipped = 0;  // fixes, INS samples skipped
  double horizontal_mean = -1, rss_mean = -1, horizontal_p95 = -1;
  // On the frames with a raw fix: the solution's and the fixes' mean horizontal error, and
  // the INS alone's.
  int with_fix = 0;
  double nav_on_fixes = -1, fix_mean = -1, ins_mean = -1;
  // The same two on straight legs and in turns apart (true roll under / at least
  // kTurnRollDeg, metrics.h); -1 where the flight has no such frame with a fix.
  double leg_nav_on_fixes = -1, leg_fix_mean = -1, turn_nav_on_fixes = -1, turn_fix_mean = -1;
  double nees_mean = -1;       // ideal 3
  double nees_within_95 = -1;  // share under chi2(3, 0.95) = 7.81; ideal 0.95
  double within_1sigma_n = -1, within_1sigma_e = -1, within_1sigma_d = -1;
  // The solution's attitude, the INS's corrected by its estimated error: the largest axis's
  // error (deg), mean and 95th percentile, and the share of axes inside their sigma; -1 when
  // no row states an attitude sigma (an INS error model without attitude).
  double att_error_mean_deg = -1, att_error_p95_deg = -1, att_within_1sigma = -1;
  // Stretches of at least 5 frames without a fix used: how many, and at the worst one's end
  // the error in its sigmas (largest axis) and over the INS alone's error.
  int coasts = 0;
  double coast_worst_sigmas = -1, coast_worst_over_ins = -1, coast_longest_s = 0;
  std::vector<NavPoint> points;
};

common::StatusOr<NavMetrics> EvaluateNav(const flight::Flight& flight,
                                         const flight::RunOutput& run);

}  // namespace navmark::eval
