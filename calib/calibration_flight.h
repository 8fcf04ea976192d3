// The calibration procedure of a calibration flight (dissertation §5.3.2): locate the flight on
// board with the current camera (the nominal one first), keep the inliers of the frames fixed
// near their reference pose, estimate the camera and each source's bias from them
// (calibrate_camera.h), and again with the new camera until the estimate settles. The part
// `navmark calibrate` is flags and reporting around, for an integrator to call from code.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "calib/calibrate_camera.h"
#include "calib/calibration_data.h"
#include "client/cache/tile_cache.h"
#include "client/navigator.h"
#include "common/camera.h"
#include "common/status.h"

namespace navmark::calib {

// One frame of the flight as the procedure takes it.
struct CalibrationFrame {
  ReferenceFrame reference;  // GPS on a calibration flight (the truth in simulation)
  double time_s = 0;
  common::InsSample ins;  // what the INS reported
  double agl_m = 0;       // height above the ground below (widens the search: pointing sigma)
};

struct CalibrationFlightOptions {
  client::NavigatorOptions navigator;  // tracking as `navmark locate` does it
  CalibrationOptions estimator;
  int iterations = 10;  // at most this many locate-and-estimate passes
  // Frames whose fix lies within this distance (3-D) of the reference are used; 0: 30 m + the
  // largest bias estimated so far + 3 x height x tan(pointing sigma).
  double max_error_m = 0;
  // How far off the nominal camera may point (1 sigma): widens the first pass's search by
  // height x tan of it, a quarter of that each pass after.
  double pointing_sigma_deg = 3;
  int max_per_frame = 60;  // inliers used per frame, spread over its list (0: all)
  std::string journal;     // the flight recorder's scratch journal, removed after each pass
  std::string flight_name;
};

// What a pass did, for a report.
struct CalibrationPass {
  int iteration = 0;
  int fixes = 0, near = 0;  // frames fixed; of them, near the reference
  int inliers = 0;          // observations given to the estimator
  double mean_error_m = 0;  // of the fixes near the reference
  // Set when the estimate failed: an earlier pass's estimate is kept (or the procedure fails).
  common::Status estimate_status;
  CalibrationResult estimate;  // when estimate_status is ok
};

struct CalibrationFlightResult {
  CalibrationResult estimate;             // the last pass estimated
  std::vector<Observation> observations;  // that pass's inliers
  double mean_error_m = 0;                // that pass's fixes near the reference
  int passes = 0;                         // estimated
  bool converged = false;                 // settled before `iterations` ran out
  double solve_s = 0;                     // in the estimator, all passes
};

struct CalibrationObserver {
  // After each frame of a pass: frames done of `total`, and how many were near the reference.
  std::function<void(int iteration, int64_t done, int64_t total, int near)> frame;
  std::function<void(int iteration)> pass_done;      // the pass's frames are all located
  std::function<void(const CalibrationPass&)> pass;  // after each pass's estimate
};

// Calibrates `nominal` (and its mount) from `frames`, whose images `image(i)` gives (8-bit
// grey), over the landmarks of `cache`; `source_of` maps a landmark id to its reference source
// (empty: no bias per source). FAILED_PRECONDITION from the estimator when the first pass
// cannot estimate (too few frames near the reference, a flight that does not observe the
// camera), with the pass's counts; a later pass that cannot keeps the earlier estimate.
common::StatusOr<CalibrationFlightResult> CalibrateFlight(
    client::cache::TileCache* cache, const common::PinholeIntrinsics& nominal,
    const common::CameraMount& nominal_mount, const std::vector<CalibrationFrame>& frames,
    const std::function<common::StatusOr<cv::Mat>(size_t)>& image,
    const std::map<int64_t, int>& source_of, const CalibrationFlightOptions& options,
    const CalibrationObserver& observer = {});

// Whether a calibration stopped moving between passes: no image point moves by more than
// 0.1 px (a 9 x 9 grid of pixels: intrinsics and mount together, since k1 and k2, or the
// principal point and the mount, trade against each other), the lever arm by 10 cm, and each
// bias by 10 cm.
bool Settled(const CalibrationResult& a, const CalibrationResult& b);

}  // namespace navmark::calib
