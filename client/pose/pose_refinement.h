// Levenberg-Marquardt refinement of a camera pose on its inlier correspondences with Ceres
// (dissertation eq. 87-93), and the covariance of the result. The landmark position
// uncertainty of eq. 89-91 enters by marginalising each landmark: since a landmark appears in
// exactly one residual of one view, eliminating its three coordinates leaves a 2-D residual
// whose covariance is sigma_px^2 I + J_X Sigma_w J_X^T (J_X the projection's Jacobian in the
// landmark), which is what the augmented 5x5 system of eq. 91 reduces to, at a fraction of
// the cost. With the attitude held (3-DoF) only the centre is estimated.
#pragma once

#include <optional>
#include <vector>

#include "client/pose/correspondence.h"
#include "common/status.h"

namespace navmark::client::pose {

struct RefineOptions {
  bool fix_rotation = false;  // 3-DoF: translation only, the attitude as given
  // > 0: the starting rotation is a prior of this standard deviation per axis (rad), and the
  // rotation its maximum a posteriori estimate (the INS attitude as a measurement; between
  // 3-DoF, which trusts it fully, and 6-DoF, which ignores it). Not with fix_rotation.
  double rotation_prior_sigma_rad = 0;
  // The prior's rotation R_world_cam when it is not the starting one (LO-RANSAC refits from
  // a hypothesis, the prior staying the INS attitude).
  std::optional<Eigen::Matrix3d> rotation_prior;
  bool covariance = true;            // false: the pose only (a local optimisation step)
  bool landmark_uncertainty = true;  // eq. 89-91; off: pixel noise only
  int max_iterations = 30;
};

struct RefineResult {
  Pose pose;
  Eigen::Matrix3d center_cov = Eigen::Matrix3d::Zero();  // m^2, world frame
  // rad^2 of the rotation vector about the camera axes (R = exp([w]) R_estimated); 0 in 3-DoF.
  Eigen::Matrix3d rotation_cov = Eigen::Matrix3d::Zero();
  // Cross covariance of the centre (rows, m) and the rotation (columns, rad, camera axes).
  Eigen::Matrix3d center_rotation_cov = Eigen::Matrix3d::Zero();
  double rms_whitened = 0;  // RMS of the whitened residuals (about 1 when the noise model fits)
  double rms_px = 0;        // RMS reprojection error in pixels
  int iterations = 0;
};

common::StatusOr<RefineResult> RefinePose(const common::PinholeIntrinsics& camera,
                                          const std::vector<Correspondence>& inliers,
                                          const Pose& start, const RefineOptions& options = {});

}  // namespace navmark::client::pose
