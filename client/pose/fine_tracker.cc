#include "client/pose/fine_tracker.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "client/match/guided_matcher.h"
#include "client/pose/absolute_pose.h"
#include "client/pose/pose_refinement.h"
#include "client/pose/translation_pose.h"
#include "common/camera_pose.h"
#include "common/stopwatch.h"

namespace navmark::client::pose {
namespace {

// A local NED frame at the prior's nadir point keeps the solvers' numbers small.
struct LocalFrame {
  Eigen::Vector3d origin;  // ECEF
  Eigen::Matrix3d R_ecef_ned;
  Pose prior_pose;  // the prior camera pose in the frame
  Eigen::Vector3d ToLocal(const Eigen::Vector3d& ecef) const {
    return R_ecef_ned * (ecef - origin);
  }
};

LocalFrame LocalFrameAtPrior(const PosePrior& prior, const common::CameraMount& mount) {
  const common::CameraPose cam = common::CameraPoseFromBody(prior.body, prior.attitude, mount);
  const common::Geodetic origin_g{prior.body.lat, prior.body.lon, 0};
  LocalFrame f;
  f.origin = common::GeodeticToEcef(origin_g);
  f.R_ecef_ned = common::EcefToNedAt(origin_g);
  f.prior_pose.R_world_cam = cam.R_cam_ecef.transpose() * f.R_ecef_ned.transpose();
  f.prior_pose.center = f.R_ecef_ned * (cam.center_ecef - f.origin);
  return f;
}

// Every landmark projected with the prior: those inside the image are Q_t, what the camera
// should see.
struct Projection {
  std::vector<Eigen::Vector3d> local;  // every landmark in the local frame
  std::vector<int32_t> visible;        // landmarks inside the image
  std::vector<Eigen::Vector2d> pixel;  // where each visible one projects
  double mean_depth = 0;               // of the visible ones (m)
};

Projection ProjectLandmarks(const match::Landmarks& lm, const common::PinholeIntrinsics& k,
                            const LocalFrame& frame) {
  Projection out;
  out.local.resize(lm.size());
  for (size_t j = 0; j < lm.size(); ++j) {
    out.local[j] = frame.ToLocal(lm.ecef[j]);
    const Eigen::Vector3d x =
        frame.prior_pose.R_world_cam * (out.local[j] - frame.prior_pose.center);
    const auto p = k.Project(x);
    if (!p || p->x() < -0.5 || p->y() < -0.5 || p->x() > k.width - 0.5 || p->y() > k.height - 0.5) {
      continue;
    }
    out.visible.push_back(int32_t(j));
    out.pixel.push_back(*p);
    out.mean_depth += x.z();
  }
  if (!out.visible.empty()) out.mean_depth /= out.visible.size();
  return out;
}

// The guided matching radius: the prior's position and attitude uncertainty, seen from the
// camera at the landmarks' depth.
double SearchRadiusPx(const PosePrior& prior, const common::PinholeIntrinsics& k, double depth,
                      const TrackerOptions& o) {
  const double f = std::sqrt(k.fx * k.fy);
  const double sigma_h = std::sqrt(std::max(prior.cov_ned(0, 0), prior.cov_ned(1, 1)));
  return std::clamp(
      o.search_sigmas * std::hypot(sigma_h * f / depth, prior.attitude_sigma_rad * f) + 2,
      o.min_radius_px, double(std::max(k.width, k.height)));
}

// The matches as the estimators take them, with each landmark's position uncertainty and the
// keypoint's (coarser scales are located less precisely).
void Correspondences(const match::ImageKeypoints& kp, const match::Landmarks& lm,
                     const std::vector<match::GuidedMatch>& matches, const Projection& proj,
                     const common::PinholeIntrinsics& k, const TrackerOptions& o,
                     std::vector<Correspondence>* corr, std::vector<int32_t>* corr_landmark) {
  for (const match::GuidedMatch& m : matches) {
    const int32_t j = m.landmark;
    Correspondence c;
    c.pixel = kp.pixel[m.keypoint];
    c.ray = k.Ray(c.pixel);
    c.world = proj.local[j];
    const double sh = lm.sigma_h_m[j], sv = lm.sigma_v_m[j];
    c.world_cov = Eigen::Vector3d(sh * sh, sh * sh, sv * sv).asDiagonal();
    c.pixel_sigma = o.pixel_sigma * std::clamp(std::sqrt(kp.size_px[m.keypoint] / 12.0), 1.0, 4.0);
    corr->push_back(c);
    corr_landmark->push_back(j);
  }
}

// The refined camera pose back to the body origin in geodetic coordinates, with its
// covariance; then the last quality gates. Sets out->fix or out->reason.
void FixFromRefined(const RefineResult& ref, const LocalFrame& frame, double mean_depth,
                    const common::CameraMount& mount, const PosePrior& prior,
                    const TrackerOptions& o, TrackResult* out) {
  const Eigen::Matrix3d R_cam_ecef = (ref.pose.R_world_cam * frame.R_ecef_ned).transpose();
  const Eigen::Vector3d cam_ecef = frame.origin + frame.R_ecef_ned.transpose() * ref.pose.center;
  const Eigen::Matrix3d R_body_ecef = R_cam_ecef * mount.R_cam_body.transpose();
  out->body = common::EcefToGeodetic(cam_ecef - R_body_ecef * mount.lever_arm_body);
  out->attitude = o.six_dof
                      ? common::AttitudeFromBodyToNed(common::EcefToNedAt(out->body) * R_body_ecef)
                      : prior.attitude;
  out->cov_ned = ref.center_cov;  // the local frame is NED at the prior, metres from the fix
  if (!o.six_dof) {
    // With the attitude held, its error moves the fix: tilting the camera by d(theta) shifts
    // the centre by about depth x d(theta) horizontally. Without this term the 3-DoF
    // covariance claims centimetres while the INS attitude alone costs decimetres.
    const double a = mean_depth * prior.attitude_sigma_rad;
    out->cov_ned(0, 0) += a * a;
    out->cov_ned(1, 1) += a * a;
  }
  const double sigma_fix_h = std::sqrt(std::max(out->cov_ned(0, 0), out->cov_ned(1, 1)));
  if (!(sigma_fix_h <= o.max_sigma_h_m)) {
    out->reason = "fix too uncertain";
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

TrackResult TrackFrame(const match::ImageKeypoints& kp, const match::Landmarks& lm,
                       const common::PinholeIntrinsics& k, const common::CameraMount& mount,
                       const PosePrior& prior, const TrackerOptions& o) {
  TrackResult out;
  const common::Stopwatch t_match;
  if (kp.size() == 0 || lm.size() == 0) {
    out.reason = kp.size() == 0 ? "no keypoints in the frame" : "no landmarks for this area";
    return out;
  }
  if (kp.descriptor_bytes != lm.descriptor_bytes) {
    out.reason = "keypoint and landmark descriptors differ in size";
    return out;
  }
  const LocalFrame frame = LocalFrameAtPrior(prior, mount);
  const Projection proj = ProjectLandmarks(lm, k, frame);
  for (int32_t j : proj.visible) out.queried.push_back(lm.id[j]);
  if (proj.visible.empty()) {
    out.reason = "no landmark of the cache projects into the frame";
    return out;
  }
  out.search_radius_px = SearchRadiusPx(prior, k, proj.mean_depth, o);

  match::GuidedMatchOptions mo;
  mo.radius_px = out.search_radius_px;
  mo.ratio = o.ratio;
  mo.max_hamming = o.max_hamming;
  mo.width = k.width;
  mo.height = k.height;
  std::vector<Correspondence> corr;
  std::vector<int32_t> corr_landmark;
  Correspondences(kp, lm, match::MatchAroundProjections(kp, lm, proj.visible, proj.pixel, mo), proj,
                  k, o, &corr, &corr_landmark);
  out.candidates = int(corr.size());
  out.match_ms = t_match.Ms();
  if (int(corr.size()) < o.min_inliers) {
    out.reason = "too few matches";
    for (int32_t j : corr_landmark) out.outlier_ids.push_back(lm.id[j]);
    return out;
  }

  const common::Stopwatch t_ransac;
  const RansacResult<Pose> rr =
      o.six_dof ? EstimateAbsolutePose(k, corr, o.ransac)
                : EstimateTranslation(k, corr, frame.prior_pose.R_world_cam, o.ransac);
  out.ransac_ms = t_ransac.Ms();
  std::vector<bool> is_in(corr.size(), false);
  for (int i : rr.inliers) is_in[i] = true;
  for (size_t i = 0; i < corr.size(); ++i) {
    (is_in[i] ? out.inlier_ids : out.outlier_ids).push_back(lm.id[corr_landmark[i]]);
  }
  out.inliers = int(rr.inliers.size());
  if (!rr.found || out.inliers < o.min_inliers) {
    out.reason = "too few inliers";
    return out;
  }
  if (double(out.inliers) / corr.size() < o.min_inlier_ratio) {
    out.reason = "inlier ratio too low";
    return out;
  }

  const common::Stopwatch t_refine;
  std::vector<Correspondence> in;
  for (int i : rr.inliers) in.push_back(corr[i]);
  RefineOptions ro;
  ro.fix_rotation = !o.six_dof;
  ro.landmark_uncertainty = o.landmark_uncertainty;
  auto ref = RefinePose(k, in, rr.model, ro);
  out.refine_ms = t_refine.Ms();
  if (!ref.ok()) {
    out.reason = ref.status().message();
    return out;
  }
  out.rms_px = ref->rms_px;
  if (ref->rms_px > o.max_rms_px) {
    out.reason = "residuals too large";
    return out;
  }
  FixFromRefined(*ref, frame, proj.mean_depth, mount, prior, o, &out);
  return out;
}

}  // namespace navmark::client::pose
