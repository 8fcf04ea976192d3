// What one run of the onboard pipeline over a flight leaves behind (`navmark locate` writes it,
// `navmark eval` reads it):
//
//   run.json           label and settings of the run (mode, scale filter, k, j, ...)
//   fixes.csv          fine tracking, one row per frame tried: fix or refusal and why,
//                      position, attitude, covariance, inliers, stage timings
//   search.csv         wide-area search, one row per frame: peak cell, its posterior mass,
//                      whether it was confident (handed over), likelihood time
//   posterior_sum.csv  the search grid with the posterior summed over the flight (Figure 18)
//   nav.csv            the navigation solution (the INS fused with the fixes), one row per
//                      frame: position, covariance, the INS velocity error, and what became of
//                      the frame's fix
//
// Each file is optional: a tracking-only run has no search files and the other way round.
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/status.h"

namespace navmark::flight {

inline constexpr int kRunFormatVersion = 1;

struct FixRow {
  int64_t frame = 0;
  double time_s = 0;
  std::string status;  // "fix" or "refused"
  std::string reason;  // why refused ("" for a fix); no commas
  std::string mode;    // "estimate" (the default), "3dof" (attitude held) or "6dof"
  double lat_deg = 0, lon_deg = 0, height_m = 0;
  double roll_deg = 0, pitch_deg = 0, yaw_deg = 0;
  // The attitude's sigma (estimated, or the INS's when held); 0 in runs written before it.
  double sigma_roll_deg = 0, sigma_pitch_deg = 0, sigma_yaw_deg = 0;
  double var_n_m2 = 0, var_e_m2 = 0, var_d_m2 = 0;
  int64_t inliers = 0, candidates = 0;
  double extract_ms = 0, match_ms = 0, ransac_ms = 0, refine_ms = 0;
  // The inliers' RMS reprojection error (px), and their residuals' a posteriori sigma factor
  // (1 when the stated noise fits; the covariance is scaled by it when above 1); 0 in runs
  // written before them and on frames with no pose.
  double rms_px = 0, noise_scale = 0;
  // The map's share of var_n_m2 and var_e_m2 as a sigma (m per axis: the offset the
  // footprint's landmarks share, as stated or as the flight learned it); 0 as above.
  double map_sigma_m = 0;
  // How many times the frame was matched: 2 when its first fix's attitude was far from the
  // prior's and it was matched again where that fix put the landmarks; 1 in older runs.
  int64_t passes = 1;
  bool operator==(const FixRow&) const = default;
};

struct SearchRow {
  int64_t frame = 0;
  double time_s = 0;
  double peak_min_lat_deg = 0, peak_min_lon_deg = 0, peak_max_lat_deg = 0, peak_max_lon_deg = 0;
  double peak_mass = 0;  // posterior probability of the peak cell
  bool confident = false;
  double likelihood_ms = 0;
  // What the navigator did: searching, candidate, handover, tracking or lost (client/navigator.h);
  // empty in runs written before it.
  std::string event;
  double check_ms = 0;        // the geometric check's time
  int64_t check_inliers = 0;  // its inliers (0: none passed)
  bool operator==(const SearchRow&) const = default;
};

struct PosteriorCell {
  double min_lat_deg = 0, min_lon_deg = 0, max_lat_deg = 0, max_lon_deg = 0;
  double mass = 0;  // posterior summed over the flight's frames
  bool operator==(const PosteriorCell&) const = default;
};

struct NavRow {
  int64_t frame = 0;
  double time_s = 0;
  double lat_deg = 0, lon_deg = 0, height_m = 0;
  double var_n_m2 = 0, var_e_m2 = 0, var_d_m2 = 0, cov_ne_m2 = 0;
  double vel_err_n_mps = 0, vel_err_e_mps = 0, sigma_vel_n_mps = 0, sigma_vel_e_mps = 0;
  // The INS attitude error (the INS's minus the truth, degrees) and its sigma.
  double att_err_roll_deg = 0, att_err_pitch_deg = 0, att_err_yaw_deg = 0;
  double sigma_att_roll_deg = 0, sigma_att_pitch_deg = 0, sigma_att_yaw_deg = 0;
  // The map's error under the footprint (the fixes' minus the truth, m), its sigma, and the
  // probability that the map is off rather than good (older runs lack them: 0).
  double map_err_n_m = 0, map_err_e_m = 0, sigma_map_n_m = 0, sigma_map_e_m = 0, map_off_p = 0;
  std::string fix;     // used, refused, reset or "" (no fix this frame)
  double fix_d2 = 0;   // the fix's Mahalanobis distance squared in the solution
  std::string reason;  // why refused or reset; why the INS sample was skipped; no commas
  bool operator==(const NavRow&) const = default;
};

struct RunOutput {
  std::string dir;
  std::string label;
  std::string settings_json = "{}";
  std::vector<FixRow> fixes;
  std::vector<SearchRow> search;
  std::vector<PosteriorCell> posterior;
  std::vector<NavRow> nav;
  bool has_fixes = false, has_search = false, has_nav = false;
};

// Writes the run's files into `dir` (created if missing), each by write-then-rename.
common::Status WriteRun(const std::string& dir, const RunOutput& run);

// The same files written as a run goes (the live mode): fixes.csv, nav.csv and search.csv a
// row at a time, each row flushed, so that memory does not grow with the flight and a run cut
// short keeps every row written; run.json (and posterior_sum.csv) when it ends, by
// write-then-rename. Lines are byte for byte WriteRun's.
class RunStream {
 public:
  static common::StatusOr<std::unique_ptr<RunStream>> Open(const std::string& dir,
                                                           bool with_search);
  ~RunStream();
  RunStream(const RunStream&) = delete;
  RunStream& operator=(const RunStream&) = delete;
  common::Status Add(const FixRow& row);
  common::Status Add(const NavRow& row);
  common::Status Add(const SearchRow& row);  // FAILED_PRECONDITION without search
  common::Status Finish(const std::string& label, const std::string& settings_json,
                        const std::vector<PosteriorCell>* posterior);

 private:
  RunStream() = default;
  common::Status Append(FILE* f, const char* name, const std::string& line);
  std::string dir_;
  FILE *fixes_ = nullptr, *nav_ = nullptr, *search_ = nullptr;
};

// One row of each table as WriteRun writes it (with its newline), and the tables' headers.
std::string FixesCsvHeader();
std::string NavCsvHeader();
std::string SearchCsvHeader();
std::string CsvLine(const FixRow& row);
std::string CsvLine(const NavRow& row);
std::string CsvLine(const SearchRow& row);
common::StatusOr<RunOutput> ReadRun(const std::string& dir);

}  // namespace navmark::flight
