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
  // Re-state the image's noise at what its residuals show (the a posteriori variance factor,
  // from kMinScaleDof degrees of freedom on, between min_noise_scale and kMaxNoiseScale), and
  // solve again: the pose weighs the image against the prior by it, and the covariance scales
  // by it.
  bool scale_noise_by_residuals = false;
  double min_noise_scale = 0.5;  // kMinNoiseScale, below

  // > 0: each correspondence's whitened residual r under a Cauchy loss of this scale,
  // rho(|r|^2) = c^2 log(1 + |r|^2 / c^2), so a match several sigmas off weighs less than one
  // at its sigma (the RANSAC threshold admits matches up to a few pixels off, and another
  // year's imagery has many); the covariance is the robust cost's (Triggs-corrected Jacobian).
  // 0: least squares.
  double cauchy_scale = 0;
};

// Fewer residual degrees of freedom leave the variance factor too noisy to use (its relative
// sigma is sqrt(2 / dof): 20 % at 50).
inline constexpr int kMinScaleDof = 50;
// The factor applied: by default at most halving the stated noise (the residuals show only the
// part of the matches' error they do not share; a matcher whose errors share less may lower
// it: RefineOptions::min_noise_scale), at most ten times it.
inline constexpr double kMinNoiseScale = 0.5, kMaxNoiseScale = 10;

struct RefineResult {
  Pose pose;
  Eigen::Matrix3d center_cov = Eigen::Matrix3d::Zero();  // m^2, world frame
  // rad^2 of the rotation vector about the camera axes (R = exp([w]) R_estimated); 0 in 3-DoF.
  Eigen::Matrix3d rotation_cov = Eigen::Matrix3d::Zero();
  // Cross covariance of the centre (rows, m) and the rotation (columns, rad, camera axes).
  Eigen::Matrix3d center_rotation_cov = Eigen::Matrix3d::Zero();
  double rms_whitened = 0;  // RMS of the whitened image residuals (about 1 when the noise fits)
  // The image residuals' a posteriori sigma factor at the first solution, sqrt(chi^2 / dof)
  // (with a loss, both weighted as it weighs each residual); noise_scale_applied is what the
  // image's noise was scaled by (1: not).
  double noise_scale = 1, noise_scale_applied = 1;
  double rms_px = 0;  // RMS reprojection error in pixels
  int iterations = 0;
};

common::StatusOr<RefineResult> RefinePose(const common::PinholeIntrinsics& camera,
                                          const std::vector<Correspondence>& inliers,
                                          const Pose& start, const RefineOptions& options = {});

}  // namespace navmark::client::pose
