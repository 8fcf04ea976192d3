#include "client/pose/fine_tracker.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <unordered_map>

#include "client/hamming_knn.h"
#include "client/pose/absolute_pose.h"
#include "client/pose/pose_refinement.h"
#include "client/pose/translation_pose.h"
#include "common/camera_pose.h"

namespace navmark::client::pose {
namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

}  // namespace

common::Status Landmarks::Append(const navmark::v1::LandmarkColumns& c) {
  const int n = c.id_size();
  if (c.lat_deg_size() != n || c.lon_deg_size() != n || c.height_m_size() != n ||
      c.sigma_h_m_size() != n || c.sigma_v_m_size() != n || c.abs_scale_m_size() != n ||
      c.descriptors().size() != size_t(n) * c.descriptor_bytes()) {
    return common::DataLoss("landmark columns of different lengths: the tile is damaged");
  }
  if (n == 0) return common::OkStatus();
  const int padded = PaddedDescriptorBytes(int(c.descriptor_bytes()));
  if (descriptor_bytes != 0 && padded != descriptor_bytes) {
    return common::InvalidArgument("tiles mix descriptor sizes (" +
                                   std::to_string(descriptor_bytes) + " and " +
                                   std::to_string(c.descriptor_bytes()) + " bytes)");
  }
  descriptor_bytes = padded;
  for (int i = 0; i < n; ++i) {
    id.push_back(c.id(i));
    ecef.push_back(common::GeodeticToEcef(
        {common::DegToRad(c.lat_deg(i)), common::DegToRad(c.lon_deg(i)), c.height_m(i)}));
    sigma_h_m.push_back(c.sigma_h_m(i));
    sigma_v_m.push_back(c.sigma_v_m(i));
    abs_scale_m.push_back(c.abs_scale_m(i));
  }
  AppendPadded(reinterpret_cast<const uint8_t*>(c.descriptors().data()), size_t(n),
               int(c.descriptor_bytes()), &descriptors);
  return common::OkStatus();
}

TrackResult TrackFrame(const ImageKeypoints& kp, const Landmarks& lm,
                       const common::PinholeIntrinsics& k, const common::CameraMount& mount,
                       const PosePrior& prior, const TrackerOptions& o) {
  TrackResult out;
  const auto t_match = Clock::now();
  if (kp.size() == 0 || lm.size() == 0) {
    out.reason = kp.size() == 0 ? "no keypoints in the frame" : "no landmarks for this area";
    return out;
  }
  if (kp.descriptor_bytes != lm.descriptor_bytes) {
    out.reason = "keypoint and landmark descriptors differ in size";
    return out;
  }
  // Local NED frame at the prior's nadir point keeps the solvers' numbers small.
  const common::CameraPose cam = common::CameraPoseFromBody(prior.body, prior.attitude, mount);
  const common::Geodetic origin_g{prior.body.lat, prior.body.lon, 0};
  const Eigen::Vector3d origin = common::GeodeticToEcef(origin_g);
  const Eigen::Matrix3d R_ecef_ned = common::EcefToNedAt(origin_g);
  Pose prior_pose;
  prior_pose.R_world_cam = cam.R_cam_ecef.transpose() * R_ecef_ned.transpose();
  prior_pose.center = R_ecef_ned * (cam.center_ecef - origin);

  // Project every landmark with the prior: Q_t is what the camera should see.
  std::vector<Eigen::Vector3d> local(lm.size());
  std::vector<Eigen::Vector2d> proj;
  std::vector<int32_t> visible;
  double mean_depth = 0;
  for (size_t j = 0; j < lm.size(); ++j) {
    local[j] = R_ecef_ned * (lm.ecef[j] - origin);
    const Eigen::Vector3d x = prior_pose.R_world_cam * (local[j] - prior_pose.center);
    const auto p = k.Project(x);
    if (!p || p->x() < -0.5 || p->y() < -0.5 || p->x() > k.width - 0.5 || p->y() > k.height - 0.5) {
      continue;
    }
    visible.push_back(int32_t(j));
    proj.push_back(*p);
    mean_depth += x.z();
    out.queried.push_back(lm.id[j]);
  }
  if (visible.empty()) {
    out.reason = "no landmark of the cache projects into the frame";
    return out;
  }
  mean_depth /= visible.size();
  // Search radius: the prior's position and attitude uncertainty, seen from the camera.
  const double f = std::sqrt(k.fx * k.fy);
  const double sigma_h = std::sqrt(std::max(prior.cov_ned(0, 0), prior.cov_ned(1, 1)));
  const double r = std::clamp(
      o.search_sigmas * std::hypot(sigma_h * f / mean_depth, prior.attitude_sigma_rad * f) + 2,
      o.min_radius_px, double(std::max(k.width, k.height)));
  out.search_radius_px = r;

  // Bucket the projections in cells of the radius, then match each keypoint against the
  // landmarks within the radius (guided matching).
  const int gw = std::max(1, int(std::ceil(k.width / r))),
            gh = std::max(1, int(std::ceil(k.height / r)));
  std::vector<std::vector<int32_t>> grid(size_t(gw) * gh);
  for (size_t v = 0; v < visible.size(); ++v) {
    const int gx = std::clamp(int(proj[v].x() / r), 0, gw - 1),
              gy = std::clamp(int(proj[v].y() / r), 0, gh - 1);
    grid[size_t(gy) * gw + gx].push_back(int32_t(v));
  }
  const int bytes = lm.descriptor_bytes;
  std::vector<uint8_t> scratch;
  std::vector<int32_t> cand;
  struct Match {
    int32_t keypoint, landmark;  // landmark: index into lm
    uint32_t d0;
  };
  std::unordered_map<int32_t, Match> best_for_landmark;
  for (size_t i = 0; i < kp.size(); ++i) {
    const Eigen::Vector2d& p = kp.pixel[i];
    const int gx = std::clamp(int(p.x() / r), 0, gw - 1),
              gy = std::clamp(int(p.y() / r), 0, gh - 1);
    cand.clear();
    for (int y = std::max(0, gy - 1); y <= std::min(gh - 1, gy + 1); ++y) {
      for (int x = std::max(0, gx - 1); x <= std::min(gw - 1, gx + 1); ++x) {
        for (int32_t v : grid[size_t(y) * gw + x]) {
          if ((proj[v] - p).squaredNorm() <= r * r) cand.push_back(v);
        }
      }
    }
    if (cand.size() < 2) continue;  // no second neighbour: the ratio test cannot be applied
    scratch.resize(cand.size() * bytes);
    for (size_t c = 0; c < cand.size(); ++c) {
      std::memcpy(&scratch[c * bytes], &lm.descriptors[size_t(visible[cand[c]]) * bytes], bytes);
    }
    const TwoNearest nn =
        NearestTwo(&kp.descriptors[i * bytes], scratch.data(), cand.size(), bytes);
    if (nn.first < 0 || nn.d0 > o.max_hamming || !(nn.d0 < o.ratio * nn.d1)) continue;
    const int32_t j = visible[cand[nn.first]];
    auto it = best_for_landmark.find(j);
    if (it == best_for_landmark.end() || nn.d0 < it->second.d0) {
      best_for_landmark[j] = {int32_t(i), j, nn.d0};
    }
  }
  // In landmark order, so that a frame is processed the same way every time.
  std::vector<Match> matches;
  matches.reserve(best_for_landmark.size());
  for (const auto& [j, m] : best_for_landmark) matches.push_back(m);
  std::sort(matches.begin(), matches.end(),
            [](const Match& a, const Match& b) { return a.landmark < b.landmark; });
  std::vector<Correspondence> corr;
  std::vector<int32_t> corr_landmark;
  for (const Match& m : matches) {
    const int32_t j = m.landmark;
    Correspondence c;
    c.pixel = kp.pixel[m.keypoint];
    c.ray = k.Ray(c.pixel);
    c.world = local[j];
    const double sh = lm.sigma_h_m[j], sv = lm.sigma_v_m[j];
    c.world_cov = Eigen::Vector3d(sh * sh, sh * sh, sv * sv).asDiagonal();
    // Keypoints found at coarser scales are located less precisely.
    c.pixel_sigma = o.pixel_sigma * std::clamp(std::sqrt(kp.size_px[m.keypoint] / 12.0), 1.0, 4.0);
    corr.push_back(c);
    corr_landmark.push_back(j);
  }
  out.candidates = int(corr.size());
  out.match_ms = Ms(t_match);
  if (int(corr.size()) < o.min_inliers) {
    out.reason = "too few matches";
    for (int32_t j : corr_landmark) out.outlier_ids.push_back(lm.id[j]);
    return out;
  }

  const auto t_ransac = Clock::now();
  const RansacResult<Pose> rr =
      o.six_dof ? EstimateAbsolutePose(k, corr, o.ransac)
                : EstimateTranslation(k, corr, prior_pose.R_world_cam, o.ransac);
  out.ransac_ms = Ms(t_ransac);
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

  const auto t_refine = Clock::now();
  std::vector<Correspondence> in;
  for (int i : rr.inliers) in.push_back(corr[i]);
  RefineOptions ro;
  ro.fix_rotation = !o.six_dof;
  ro.landmark_uncertainty = o.landmark_uncertainty;
  auto ref = RefinePose(k, in, rr.model, ro);
  out.refine_ms = Ms(t_refine);
  if (!ref.ok()) {
    out.reason = ref.status().message();
    return out;
  }
  out.rms_px = ref->rms_px;
  if (ref->rms_px > o.max_rms_px) {
    out.reason = "residuals too large";
    return out;
  }
  // Back to the body origin in geodetic coordinates.
  const Eigen::Matrix3d R_cam_ecef = (ref->pose.R_world_cam * R_ecef_ned).transpose();
  const Eigen::Vector3d cam_ecef = origin + R_ecef_ned.transpose() * ref->pose.center;
  const Eigen::Matrix3d R_body_ecef = R_cam_ecef * mount.R_cam_body.transpose();
  out.body = common::EcefToGeodetic(cam_ecef - R_body_ecef * mount.lever_arm_body);
  out.attitude = o.six_dof
                     ? common::AttitudeFromBodyToNed(common::EcefToNedAt(out.body) * R_body_ecef)
                     : prior.attitude;
  out.cov_ned = ref->center_cov;  // the local frame is NED at the prior, metres from the fix
  if (!o.six_dof) {
    // With the attitude held, its error moves the fix: tilting the camera by d(theta) shifts
    // the centre by about depth x d(theta) horizontally. Without this term the 3-DoF
    // covariance claims centimetres while the INS attitude alone costs decimetres.
    const double a = mean_depth * prior.attitude_sigma_rad;
    out.cov_ned(0, 0) += a * a;
    out.cov_ned(1, 1) += a * a;
  }
  const double sigma_fix_h = std::sqrt(std::max(out.cov_ned(0, 0), out.cov_ned(1, 1)));
  if (!(sigma_fix_h <= o.max_sigma_h_m)) {
    out.reason = "fix too uncertain";
    return out;
  }
  // Consistent with the prior: the INS is drifting, not jumping.
  const Eigen::Vector3d d = common::LocalNed(prior.body).ToNed(out.body);
  const Eigen::Matrix2d S = prior.cov_ned.topLeftCorner<2, 2>() + out.cov_ned.topLeftCorner<2, 2>();
  const double m2 = d.head<2>().dot(S.ldlt().solve(d.head<2>()));
  if (!(m2 <= o.max_prior_sigmas * o.max_prior_sigmas)) {
    out.reason = "fix beyond the INS uncertainty";
    return out;
  }
  out.fix = true;
  return out;
}

}  // namespace navmark::client::pose
