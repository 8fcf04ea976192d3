// The calibration state of a camera and its database, from one calibration flight
// (dissertation §5.3.2, §5.5.1): intrinsics (fx, fy, cx, cy, k1, k2), the camera-to-body
// rotation and lever arm, and one NED position bias per reference source, estimated together
// in one robust least-squares problem over every inlier of every frame, with the frames' poses
// held at their reference.
//
// Each parameter has a weak prior at its nominal value (what the spec sheet leaves open). A
// parameter the flight does not observe — its posterior sigma is not much below its prior's —
// is held at the nominal value and reported with the reason, least observed first, because
// near-degenerate pairs (principal point and mount rotation; focal length and vertical bias
// over flat ground; lever arm and bias without turns) are observed together but not apart.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include "calib/calibration_data.h"
#include "common/camera.h"
#include "common/status.h"

namespace navmark::calib {

// The camera's parameters, in the order of CameraParameterName.
enum CameraParameter {
  kFx,
  kFy,
  kCx,
  kCy,
  kK1,
  kK2,
  kMountRoll,
  kMountPitch,
  kMountYaw,  // rotation of the mount from nominal, body axes (rad)
  kLeverX,
  kLeverY,
  kLeverZ,  // lever arm change from nominal, body axes (m)
  kNumCameraParameters
};
const char* CameraParameterName(int p);

struct CalibrationOptions {
  // Prior sigmas around the nominal camera.
  double focal_sigma_fraction = 0.1;
  double principal_point_sigma_px = 50;
  double k1_sigma = 0.3, k2_sigma = 0.3;
  double mount_sigma_rad = 0.0873;  // 5 degrees
  double lever_arm_sigma_m = 1;
  double bias_sigma_m = 50;  // per source and axis
  // Robust loss: Huber on reprojection errors in pixel sigmas.
  double huber_sigmas = 2;
  // A parameter whose posterior sigma exceeds this fraction of its prior sigma is not seen by
  // the data and is held at nominal.
  double max_sigma_ratio = 0.5;
  // Of two parameters correlated beyond this, the less observed one is held: the flight sees
  // their combination only (e.g. the lever arm and the mount rotation from high above).
  double max_correlation = 0.999;
  // Count a frame's inliers as one frame's worth of evidence in the covariance (errors within a
  // frame are correlated); false treats every inlier as independent.
  bool frame_correlated = true;
  // What to estimate at all; false holds the group at nominal (reported as asked).
  bool distortion = true, lever_arm = true, bias = true;
  // Below these the flight is too short to calibrate anything: refused.
  int min_frames = 10;
  int min_observations = 200;
};

struct HeldParameter {
  std::string name;    // e.g. "lever_arm_x", "bias_down[3]"
  std::string reason;  // why it was held
};

struct CalibrationResult {
  common::PinholeIntrinsics camera;
  common::CameraMount mount;
  std::array<double, kNumCameraParameters> delta{};  // estimate minus nominal, native units
  std::array<double, kNumCameraParameters> sigma{};  // posterior 1-sigma (0 when held)
  std::array<bool, kNumCameraParameters> held{};
  // Per reference source: the bias (stored minus true position, NED m) and its covariance.
  std::map<int, Eigen::Vector3d> bias_ned;
  std::map<int, Eigen::Matrix3d> bias_cov;
  std::map<int, int> observations_per_source;
  std::vector<HeldParameter> held_parameters;
  double pixel_sigma = 1;  // robust scale of the residuals after calibration (px)
  double rms_before_px = 0, rms_after_px = 0;      // over the inliers of the final fit
  int frames = 0, observations = 0, outliers = 0;  // outliers: beyond 3 pixel sigmas after
  std::vector<Eigen::Vector2d> residual_before, residual_after;  // per observation (px)
  int solver_iterations = 0;
};

// Estimates the calibration; refused (FailedPrecondition) when the flight is too short, or does
// not observe the focal length or the mount rotation (too straight and level), saying so.
common::StatusOr<CalibrationResult> CalibrateCamera(const common::PinholeIntrinsics& nominal,
                                                    const common::CameraMount& nominal_mount,
                                                    const std::vector<ReferenceFrame>& frames,
                                                    const std::vector<Observation>& observations,
                                                    const CalibrationOptions& options);

// Pixel of a stored landmark under a calibration, with the frame's reference pose and the
// source's bias (for residuals and tests); nullopt behind the camera.
std::optional<Eigen::Vector2d> ProjectWithCalibration(const common::PinholeIntrinsics& camera,
                                                      const common::CameraMount& mount,
                                                      const ReferenceFrame& frame,
                                                      const Eigen::Vector3d& landmark_ecef,
                                                      const Eigen::Vector3d& bias_ned);

}  // namespace navmark::calib
