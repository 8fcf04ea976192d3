// What fine tracking takes and gives, whichever landmarks matched (keypoints by descriptor,
// templates by correlation): the INS prior, the options and quality gates, and the result with
// the sets the flight recorder keeps (Q_t, I_t, O_t, eq. 75-79).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "client/pose/lo_ransac.h"
#include "common/attitude.h"
#include "common/geodesy.h"

namespace navmark::client::track {

struct PosePrior {
  common::Geodetic body;      // INS position (radians, ellipsoidal height)
  common::Attitude attitude;  // INS attitude
  Eigen::Matrix3d cov_ned = Eigen::Matrix3d::Identity();  // m^2
  double attitude_sigma_rad = 0.0017;
  // The INS's own horizontal sigma (m), when cov_ned is tighter because it carries an earlier
  // fix; 0: cov_ned's. A fix less certain than the INS alone is refused.
  double ins_sigma_h_m = 0;
};

// What a fix does with the INS attitude.
enum class AttitudeMode {
  // Estimated, the INS attitude its prior of the INS's sigma (prior_pose.h): the maximum a
  // posteriori pose, between trusting the INS (a tactical-grade unit's 0.05 deg) and ignoring
  // it (an AHRS's 2 deg). An INS that states sigma 0 is held.
  kEstimate,
  kHold,  // 3-DoF: the INS attitude as given, its error folded into the fix's covariance
  kFree,  // 6-DoF: P3P, the INS attitude ignored
};

struct TrackerOptions {
  AttitudeMode attitude = AttitudeMode::kEstimate;
  double ratio = 0.8;          // Lowe's ratio test on the two nearest
  uint32_t max_hamming = 100;  // of 512 bits for BRISK
  double search_sigmas = 3;    // search radius in prior standard deviations
  double min_radius_px = 8;
  double pixel_sigma = 1.0;  // keypoint error at the finest scale (px)
  pose::RansacOptions ransac{4.0, 0.999, 50, 2000, 1};
  bool landmark_uncertainty = true;
  // Of a landmark's vertical sigma, the part that is its own, not the footprint's common
  // offset (m; correspondence.h, SetLandmarkUncertainty). Infinite: all of it its own.
  double landmark_relief_sigma_m = 3;
  // A fix whose attitude is this far from the prior's (deg) is matched again where it puts
  // the landmarks, inside its own uncertainty, and solved against the same prior; 0: never.
  // With the INS attitude degrees off, the prior's window (3 sigma of it on the ground) lets
  // wrong matches in and the templates' grid is rectified as far off (docs/aircraft.md,
  // "Matched again where the image says it is").
  double rematch_attitude_deg = 0.3;
  // Quality gates.
  int min_inliers = 12;
  double min_inlier_ratio = 0.08;
  double max_rms_px = 3;
  double max_sigma_h_m = 150;
  double max_prior_sigmas = 6;  // the fix must lie within this many prior sigmas
  // > 0: a fix whose horizontal sigma exceeds the INS's times this is refused (it adds nothing
  // the INS did not know). Off by default: at 6 km above the ground the held attitude's share
  // of a fix's sigma alone exceeds a fresh INS's, and the gate halved the fixes of accurate
  // frames (docs/operator.md, "Template landmarks"); fusing the fix with the INS is the better
  // answer.
  double max_sigma_over_prior = 0;
  // The map's error under the footprint (m per horizontal axis): an offset its landmarks share
  // (an orthoimage's registration, the disagreement between years), which no number of them
  // averages away. Added to the fix's reported covariance, not to the parts a filter that
  // carries it as a state of its own is fed (cov_ned_independent, image_cov).
  double map_sigma_m = 0;
  // Scale the image's noise by its residuals' a posteriori sigma factor, min_noise_scale-10
  // times what pixel_sigma and the landmarks' sigma say (pose_refinement.h): across years the
  // templates localise worse than stated, within a year better, and a covariance at the stated
  // noise claims too much of the attitude and the position there, too little here.
  bool scale_noise_by_residuals = true;
  // Never below this share of the stated noise: the residuals show only the part of the
  // matches' error they do not share. Keypoints keep half (BRISK's residuals say 0.4 within a
  // year, and at 0.2 its solution was 10 % worse and one flight's overconfident); templates
  // go lower over a map the flight has learned to agree with it (TemplateNoiseFloor).
  double min_noise_scale = 0.5;
  // The refinement's Cauchy loss, in sigmas of a match's stated noise (pose_refinement.h);
  // 0: least squares.
  double cauchy_scale = 1;
};

struct TrackResult {
  bool fix = false;
  std::string reason;         // why not, when no fix
  common::Geodetic body;      // fixed position of the body origin
  common::Attitude attitude;  // estimated, or the prior's when held
  bool attitude_estimated = false;
  // Of the attitude (rad; roll, pitch, yaw), estimated or the prior's when held.
  Eigen::Vector3d attitude_sigma = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cov_ned = Eigen::Matrix3d::Zero();  // of the fix against the truth, m^2
  double map_var_m2 = 0;  // the map's share of cov_ned's north and east variances
  // How the INS attitude error moves the fix: fix - truth = -J (INS - true attitude) + the
  // part independent of it, whose covariance is cov_ned_independent (what a filter that
  // carries the INS attitude error as a state is fed; cov_ned = that + J P J^T).
  Eigen::Matrix3d attitude_jacobian = Eigen::Matrix3d::Zero();  // m per rad, NED x r,p,y
  Eigen::Matrix3d cov_ned_independent = Eigen::Matrix3d::Zero();
  // With the attitude estimated: what the image alone says, the INS attitude prior's
  // information taken out of the maximum a posteriori pose (Sigma_image^-1 = Sigma_post^-1 -
  // prior information, linearised at the fix). A filter that carries the INS attitude error
  // as a state takes this, not the fix, so the prior is not counted twice; it measures the
  // attitude directly, which the position alone (through J) hardly does.
  bool image_measurement = false;
  common::Geodetic image_body;  // the image's own body position
  // The image's own attitude minus the prior's (rad; roll, pitch, yaw).
  Eigen::Vector3d image_attitude_offset = Eigen::Vector3d::Zero();
  // Of (north, east, down in m; roll, pitch, yaw in rad), the image's own.
  Eigen::Matrix<double, 6, 6> image_cov = Eigen::Matrix<double, 6, 6>::Zero();
  // Matched a second time, on the frame rectified with the first fix's pose (templates).
  bool rematched = false;
  int inliers = 0, candidates = 0;
  double rms_px = 0, search_radius_px = 0;
  // The image residuals' a posteriori sigma factor (1 when the noise model fits; the noise is
  // scaled by it, clamped, with scale_noise_by_residuals) and the factor applied (1 without).
  double noise_scale = 0, noise_scale_applied = 1;
  double match_ms = 0, ransac_ms = 0, refine_ms = 0;
  std::vector<int64_t> queried, inlier_ids, outlier_ids;  // Q_t, I_t, O_t
  // Parallel to inlier_ids: where each inlier was seen (distorted pixels) and its landmark's
  // stored position (ECEF): the correspondences a calibration flight collects (§5.3.2).
  std::vector<Eigen::Vector2d> inlier_pixels;
  std::vector<Eigen::Vector3d> inlier_ecef;
};

}  // namespace navmark::client::track
