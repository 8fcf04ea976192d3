#include "client/track/solve_fix.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "client/pose/absolute_pose.h"
#include "client/pose/pose_refinement.h"
#include "client/pose/prior_pose.h"
#include "client/pose/translation_pose.h"
#include "common/attitude.h"
#include "common/camera_pose.h"
#include "common/stopwatch.h"

namespace navmark::client::track {
namespace {

// The camera's rotation vector (camera axes, left perturbation) per radian of the INS's roll,
// pitch and yaw, at the prior: central differences of the prior camera pose.
Eigen::Matrix3d CameraRotationPerEuler(const PosePrior& prior, const common::CameraMount& mount) {
  constexpr double kStep = 1e-5;
  Eigen::Matrix3d D;
  for (int k = 0; k < 3; ++k) {
    PosePrior a = prior, b = prior;
    double* pa[] = {&a.attitude.roll, &a.attitude.pitch, &a.attitude.yaw};
    double* pb[] = {&b.attitude.roll, &b.attitude.pitch, &b.attitude.yaw};
    *pa[k] += kStep;
    *pb[k] -= kStep;
    const Eigen::Matrix3d Ra = LocalFrameAtPrior(a, mount).prior_pose.R_world_cam;
    const Eigen::Matrix3d Rb = LocalFrameAtPrior(b, mount).prior_pose.R_world_cam;
    const Eigen::AngleAxisd d(Ra * Rb.transpose());
    D.col(k) = d.angle() * d.axis() / (2 * kStep);
  }
  return D;
}

// What the image alone says: the prior's information (I / sigma^2 on the rotation vector, the
// residual RotationPriorCost adds) taken out of the posterior's, and the image's own estimate
// where the posterior's information equation puts it, linearised at the fix. Stated in metres
// and milliradians inside, so that the 6x6 is well conditioned; a difference that is not
// positive definite (rounding, at a prior far tighter than the image) leaves none.
void ImageMeasurement(const pose::RefineResult& ref, const Eigen::Matrix3d& R_prior,
                      const Eigen::Matrix3d& Dinv, double sigma_rad, TrackResult* out) {
  using Matrix6 = Eigen::Matrix<double, 6, 6>;
  using Vector6 = Eigen::Matrix<double, 6, 1>;
  constexpr double kMrad = 1e3;
  Matrix6 post;
  post << ref.center_cov, ref.center_rotation_cov * kMrad,
      ref.center_rotation_cov.transpose() * kMrad, ref.rotation_cov * (kMrad * kMrad);
  const Eigen::LLT<Matrix6> post_llt(0.5 * (post + post.transpose()));
  if (post_llt.info() != Eigen::Success) return;
  Matrix6 info = post_llt.solve(Matrix6::Identity());
  const double prior_info = 1 / (sigma_rad * kMrad * sigma_rad * kMrad);
  info.bottomRightCorner<3, 3>().diagonal().array() -= prior_info;
  const Eigen::LLT<Matrix6> image(0.5 * (info + info.transpose()));
  if (image.info() != Eigen::Success) return;
  // The posterior's rotation from the prior's (camera axes, left, as the prior's residual):
  // Lambda_image (image - posterior) = prior information (posterior - prior).
  const Eigen::AngleAxisd d(ref.pose.R_world_cam * R_prior.transpose());
  const Eigen::Vector3d w = d.angle() * d.axis() * kMrad;
  Vector6 b = Vector6::Zero();
  b.tail<3>() = prior_info * w;
  const Vector6 u = image.solve(b);
  Matrix6 T = Matrix6::Identity();
  T.bottomRightCorner<3, 3>() = Dinv / kMrad;
  Matrix6 cov = T * image.solve(Matrix6::Identity()) * T.transpose();
  cov = 0.5 * (cov + cov.transpose());
  const Eigen::Vector3d offset = Dinv * (w + u.tail<3>()) / kMrad;
  if (!cov.allFinite() || !offset.allFinite() || !u.allFinite()) return;
  out->image_cov = cov;
  out->image_attitude_offset = offset;
  out->image_body = common::LocalNed(out->body).FromNed(u.head<3>());
  out->image_measurement = true;
}

// The attitude's share of an estimated pose: its sigma per Euler angle, and how the INS
// attitude (the prior) moves the centre. The MAP centre moves with the prior's mean by
// Sigma_c,theta P^-1 (P = sigma^2 I the prior's covariance), and the rest of its covariance,
// Sigma_cc - Sigma_c,theta P^-1 Sigma_theta,c, is what the image's own noise leaves.
void AttitudeShare(const pose::RefineResult& ref, const PosePrior& prior,
                   const Eigen::Matrix3d& R_prior, const common::CameraMount& mount,
                   bool with_prior, TrackResult* out) {
  const Eigen::Matrix3d D = CameraRotationPerEuler(prior, mount);
  const Eigen::Matrix3d Dinv = D.inverse();
  const Eigen::Matrix3d euler_cov = Dinv * ref.rotation_cov * Dinv.transpose();
  for (int k = 0; k < 3; ++k) out->attitude_sigma[k] = std::sqrt(std::max(0.0, euler_cov(k, k)));
  out->cov_ned_independent = out->cov_ned;
  out->attitude_jacobian.setZero();
  if (!with_prior) return;
  const double p = prior.attitude_sigma_rad * prior.attitude_sigma_rad;
  const Eigen::Matrix3d G = ref.center_rotation_cov / p;  // centre per prior rotation
  Eigen::Matrix3d ind = ref.center_cov - ref.center_rotation_cov * G.transpose();
  ind = 0.5 * (ind + ind.transpose());
  if (Eigen::LLT<Eigen::Matrix3d>(ind).info() != Eigen::Success) return;  // keep it whole
  out->cov_ned_independent = ind;
  out->attitude_jacobian = -G * D;  // fix - truth = -J (INS - true attitude)
  ImageMeasurement(ref, R_prior, Dinv, prior.attitude_sigma_rad, out);
}

// The refined camera pose back to the body origin in geodetic coordinates, with its
// covariance; then the last quality gates. Sets out->fix or out->reason.
void FixFromRefined(const pose::RefineResult& ref, const LocalFrame& frame, double mean_depth,
                    const common::CameraMount& mount, const PosePrior& prior, bool held,
                    bool with_prior, const TrackerOptions& o, TrackResult* out) {
  const Eigen::Matrix3d R_cam_ecef = (ref.pose.R_world_cam * frame.R_ecef_ned).transpose();
  const Eigen::Vector3d cam_ecef = frame.origin + frame.R_ecef_ned.transpose() * ref.pose.center;
  const Eigen::Matrix3d R_body_ecef = R_cam_ecef * mount.R_cam_body.transpose();
  out->body = common::EcefToGeodetic(cam_ecef - R_body_ecef * mount.lever_arm_body);
  out->attitude_estimated = !held;
  out->attitude = held
                      ? prior.attitude
                      : common::AttitudeFromBodyToNed(common::EcefToNedAt(out->body) * R_body_ecef);
  out->cov_ned = ref.center_cov;  // the local frame is NED at the prior, metres from the fix
  if (held) {
    // With the attitude held, its error moves the fix: tilting the camera by d(theta) shifts
    // the centre by about depth x d(theta) horizontally. Without this term the 3-DoF
    // covariance claims centimetres while the INS attitude alone costs decimetres.
    const double a = mean_depth * prior.attitude_sigma_rad;
    out->cov_ned_independent = out->cov_ned;
    out->cov_ned(0, 0) += a * a;
    out->cov_ned(1, 1) += a * a;
    out->attitude_sigma.setConstant(prior.attitude_sigma_rad);
  } else {
    AttitudeShare(ref, prior, frame.prior_pose.R_world_cam, mount, with_prior, out);
  }
  // The map's shared offset moves the fix by as much, whatever the geometry.
  out->map_var_m2 = o.map_sigma_m * o.map_sigma_m;
  out->cov_ned(0, 0) += out->map_var_m2;
  out->cov_ned(1, 1) += out->map_var_m2;
  const double sigma_fix_h = std::sqrt(std::max(out->cov_ned(0, 0), out->cov_ned(1, 1)));
  if (!(sigma_fix_h <= o.max_sigma_h_m)) {
    out->reason = "fix too uncertain";
    return;
  }
  const double sigma_ins_h = prior.ins_sigma_h_m > 0
                                 ? prior.ins_sigma_h_m
                                 : std::sqrt(std::max(prior.cov_ned(0, 0), prior.cov_ned(1, 1)));
  if (o.max_sigma_over_prior > 0 && !(sigma_fix_h <= o.max_sigma_over_prior * sigma_ins_h)) {
    out->reason = "fix less certain than the INS";
    return;
  }
  // Consistent with the prior: the INS is drifting, not jumping.
  const Eigen::Vector3d d = common::LocalNed(prior.body).ToNed(out->body);
  const Eigen::Matrix2d S =
      prior.cov_ned.topLeftCorner<2, 2>() + out->cov_ned.topLeftCorner<2, 2>();
  const double m2 = d.head<2>().dot(S.ldlt().solve(d.head<2>()));
  if (!(m2 <= o.max_prior_sigmas * o.max_prior_sigmas)) {
    out->reason = "fix beyond the INS uncertainty";
    return;
  }
  out->fix = true;
}

}  // namespace

void SolveFix(const std::vector<pose::Correspondence>& corr,
              const std::vector<int64_t>& landmark_ids, const LocalFrame& frame, double mean_depth,
              const common::PinholeIntrinsics& k, const common::CameraMount& mount,
              const PosePrior& prior, const TrackerOptions& o, TrackResult* out) {
  out->candidates = int(corr.size());
  if (int(corr.size()) < o.min_inliers) {
    out->reason = "too few matches";
    out->outlier_ids = landmark_ids;
    return;
  }
  // An INS that states no attitude error (or a simulation's exact one) is held: there is
  // nothing for the image to correct.
  constexpr double kExactAttitudeRad = 1e-7;
  const bool free = o.attitude == AttitudeMode::kFree;
  const bool with_prior =
      o.attitude == AttitudeMode::kEstimate && prior.attitude_sigma_rad > kExactAttitudeRad;
  const bool held = !free && !with_prior;
  const common::Stopwatch t_ransac;
  const Eigen::Matrix3d& R_ins = frame.prior_pose.R_world_cam;
  const pose::RansacResult<pose::Pose> rr =
      free         ? pose::EstimateAbsolutePose(k, corr, o.ransac)
      : with_prior ? pose::EstimatePoseWithPrior(k, corr, R_ins, prior.attitude_sigma_rad, o.ransac)
                   : pose::EstimateTranslation(k, corr, R_ins, o.ransac);
  out->ransac_ms = t_ransac.Ms();
  std::vector<bool> is_in(corr.size(), false);
  for (int i : rr.inliers) is_in[i] = true;
  for (size_t i = 0; i < corr.size(); ++i) {
    (is_in[i] ? out->inlier_ids : out->outlier_ids).push_back(landmark_ids[i]);
    if (is_in[i]) {
      out->inlier_pixels.push_back(corr[i].pixel);
      out->inlier_ecef.push_back(frame.origin + frame.R_ecef_ned.transpose() * corr[i].world);
    }
  }
  out->inliers = int(rr.inliers.size());
  if (!rr.found || out->inliers < o.min_inliers) {
    out->reason = "too few inliers";
    return;
  }
  if (double(out->inliers) / corr.size() < o.min_inlier_ratio) {
    out->reason = "inlier ratio too low";
    return;
  }

  const common::Stopwatch t_refine;
  std::vector<pose::Correspondence> in;
  for (int i : rr.inliers) in.push_back(corr[i]);
  pose::RefineOptions ro;
  ro.fix_rotation = held;
  if (with_prior) {
    ro.rotation_prior_sigma_rad = prior.attitude_sigma_rad;
    ro.rotation_prior = R_ins;
  }
  ro.landmark_uncertainty = o.landmark_uncertainty;
  ro.scale_noise_by_residuals = o.scale_noise_by_residuals;
  ro.min_noise_scale = o.min_noise_scale;
  ro.cauchy_scale = o.cauchy_scale;
  auto ref = pose::RefinePose(k, in, rr.model, ro);
  out->refine_ms = t_refine.Ms();
  if (!ref.ok()) {
    out->reason = ref.status().message();
    return;
  }
  out->rms_px = ref->rms_px;
  out->noise_scale = ref->noise_scale;
  out->noise_scale_applied = ref->noise_scale_applied;
  if (ref->rms_px > o.max_rms_px) {
    out->reason = "residuals too large";
    return;
  }
  // The landmarks' common height offset moves the camera's height by as much.
  double common_down = 0;
  for (const auto& c : in) common_down += c.common_down_var;
  common_down /= double(in.size());
  ref->center_cov(2, 2) += common_down;
  FixFromRefined(*ref, frame, mean_depth, mount, prior, held, with_prior, o, out);
}

bool WorthMatchingAgain(const PosePrior& prior, const TrackResult& fix, const TrackerOptions& o) {
  if (!fix.fix || !fix.attitude_estimated || !(o.rematch_attitude_deg > 0)) return false;
  const Eigen::AngleAxisd d(common::BodyToNed(prior.attitude).transpose() *
                            common::BodyToNed(fix.attitude));
  return std::abs(d.angle()) > common::DegToRad(o.rematch_attitude_deg);
}

PosePrior PriorAtFix(const TrackResult& fix) {
  PosePrior at;
  at.body = fix.body;
  at.attitude = fix.attitude;
  at.cov_ned = fix.cov_ned;
  at.attitude_sigma_rad = fix.attitude_sigma.maxCoeff();
  return at;
}

void TakeSecondPass(TrackResult&& again, TrackResult* out) {
  if (!again.fix) return;
  again.rematched = true;
  again.match_ms += out->match_ms;
  again.ransac_ms += out->ransac_ms;
  again.refine_ms += out->refine_ms;
  *out = std::move(again);
}

}  // namespace navmark::client::track
