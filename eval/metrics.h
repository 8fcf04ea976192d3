// The dissertation's figures of merit for one run over one flight. Fine tracking (ch. V):
// north/east/down and 3-D RSS error of each fix against the truth (mean, median, p95), fixes
// per frame, inliers per fix, and how often the error lies within the reported 1-sigma
// (§5.5.4; a consistent estimator gives 68 %). Wide-area search (ch. IV, Tables 2-4):
// correct-detection rate (the peak cell holds the ground truly under the image centre, which
// is what the search estimates: in a 28-degree bank it lies some 800 m from the aircraft's
// nadir), the first confident, correct peak, time to first fix (the first fine-tracking fix)
// and likelihood time per frame.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "common/status.h"
#include "eval/nav_metrics.h"
#include "flight/flight_folder.h"
#include "flight/run_folder.h"

namespace navmark::eval {

struct Summary {
  int n = 0;
  double mean = 0, median = 0, p95 = 0, max = 0;
};
Summary Summarise(std::vector<double> v);

// One fix against the truth of its frame.
struct FixError {
  int64_t frame = 0;
  double time_s = 0;
  double lat_deg = 0, lon_deg = 0;  // truth
  double n = 0, e = 0, d = 0;       // estimate - truth, local NED at the truth (m)
  double rss = 0;                   // 3-D
  double sigma_n = 0, sigma_e = 0, sigma_d = 0;
  int64_t inliers = 0;
};

inline constexpr double kTurnRollDeg = 5;

// An angle difference in degrees wrapped to (-180, 180].
double WrapDeg(double d);

struct TrackingMetrics {
  int frames = 0;  // frames in the flight
  int tried = 0;   // rows in fixes.csv
  int fixes = 0;
  double fix_rate = 0;  // fixes / frames
  Summary abs_n, abs_e, abs_d, rss, horizontal;
  Summary inliers;
  // Fractions of fixes; -1 (shown "-") when there is no fix.
  double within_1sigma_n = -1, within_1sigma_e = -1, within_1sigma_d = -1;
  // Frames on straight legs and in turns (|true roll| >= kTurnRollDeg), and their fixes.
  int leg_frames = 0, leg_fixes = 0, turn_frames = 0, turn_fixes = 0;
  // Fixes whose error on some axis exceeds 5 reported sigmas: wrong fixes that claim to be
  // right, worse than a refusal.
  int beyond_5sigma = 0;
  // The fixes' attitude against the truth: the largest of the roll, pitch and yaw errors per
  // fix (deg), and the fraction of those axis errors within the fix's stated attitude sigma
  // (-1: the run states none, as runs before the attitude was estimated).
  Summary attitude_error_deg;
  double attitude_within_1sigma = -1;
  double first_fix_s = -1;  // time of the first fix since the flight's first frame; -1: never
  Summary total_ms;         // extract + match + RANSAC + refine, per tried frame
  Summary extract_ms, match_ms, ransac_ms, refine_ms;
  std::map<std::string, int> refusals;  // reason -> frames
  std::vector<FixError> errors;
};

struct SearchMetrics {
  int frames = 0;
  int correct = 0;
  double detection_rate = 0;             // correct / frames searched
  double detection_rate_after_fix = -1;  // from the first correct peak on; -1 without one
  double first_correct_peak_s = -1;      // the first confident, correct peak; -1: never
  int confident_wrong = 0;               // confident peaks that were wrong (false handovers)
  // From search.csv's event column (runs that have it): handovers to fine tracking, handovers
  // whose peak was wrong, tracking's lost locks, and the longest time from a lost lock to the
  // next handover (-1: none lost, or never found again).
  int handovers = 0, wrong_handovers = 0, lost_locks = 0;
  double reacquire_s_max = -1;
  bool reacquired_all = true;  // every lost lock was followed by a handover
  Summary likelihood_ms;
  std::vector<bool> correct_by_row;
};

struct RunMetrics {
  std::string label;
  std::string settings_json;
  bool has_tracking = false, has_search = false, has_nav = false;
  TrackingMetrics tracking;
  SearchMetrics search;
  NavMetrics nav;
};

// Fails when the run names frames the flight does not have.
common::StatusOr<RunMetrics> Evaluate(const flight::Flight& flight, const flight::RunOutput& run);

}  // namespace navmark::eval
