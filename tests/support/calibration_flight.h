// Synthetic calibration flights for the calibration's tests and benchmark: inliers projected
// with a known true camera from landmarks stored with a known per-source bias (two sources),
// seen from known reference poses over flat ground with 30 m of relief.
#pragma once

#include <map>
#include <vector>

#include "calib/calibration_data.h"
#include "common/camera.h"

namespace navmark::testing {

// 1024 x 768, 40 degrees across, principal point at the centre: the spec sheet's camera.
common::PinholeIntrinsics NominalCamera();

struct CalibrationTruth {
  common::PinholeIntrinsics camera = NominalCamera();
  common::CameraMount mount = common::CameraMount::Downward(0);
  std::map<int, Eigen::Vector3d> bias;  // per source, NED m
};

// The seed's experiment (§5.5.2): mount 1.5 degrees off in each axis, focal length 2 % off,
// principal point 10 px off, a little barrel distortion, a source bias of about 10 m
// horizontally and 5 m vertically, and a second source with a bias of its own.
CalibrationTruth SeedTruth();

enum class CalibrationPath {
  kTurnsAndClimbs,  // a 2.5 km circle banked 20 degrees, height 700-1300 m above the ground
  kStraightLevel,   // one line, one heading, one height
};

struct CalibrationFlight {
  std::vector<calib::ReferenceFrame> frames;
  std::vector<calib::Observation> obs;
};

// `per_frame` inliers per frame with Gaussian pixel noise of `noise_px`.
CalibrationFlight FlyCalibration(const CalibrationTruth& t, CalibrationPath path, int n_frames,
                                 double noise_px, unsigned seed, int per_frame = 60);

}  // namespace navmark::testing
