#include "client/pose/translation_pose.h"

#include <Eigen/Dense>

namespace navmark::client::pose {

TranslationEstimator::TranslationEstimator(const common::PinholeIntrinsics& camera,
                                           const std::vector<Correspondence>& data,
                                           const Eigen::Matrix3d& R)
    : camera_(camera), data_(data), R_(R) {
  dirs_.reserve(data.size());
  for (const auto& c : data) dirs_.push_back((R.transpose() * c.ray).normalized());
}

bool TranslationEstimator::Solve(const std::vector<int>& pts, const std::vector<double>& w,
                                 Pose* out) const {
  // Minimise sum_i w_i |(I - d_i d_i^T)(C - X_i)|^2: the normal equations are
  // [sum w_i P_i] C = sum w_i P_i X_i with P_i the projector orthogonal to d_i. Coordinates
  // relative to the first landmark keep the sums well conditioned.
  const Eigen::Vector3d o = data_[pts[0]].world;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < pts.size(); ++k) {
    const Eigen::Vector3d& d = dirs_[pts[k]];
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();
    A += w[k] * P;
    b += w[k] * P * (data_[pts[k]].world - o);
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const auto s = svd.singularValues();
  if (!(s[2] > 1e-9 * s[0])) return false;  // parallel rays: the centre is not determined
  out->R_world_cam = R_;
  out->center = o + svd.solve(b);
  // In front of the camera for every point used.
  for (int i : pts) {
    if ((R_ * (data_[i].world - out->center)).z() <= 0) return false;
  }
  return true;
}

void TranslationEstimator::Minimal(const std::vector<int>& s, std::vector<Pose>* models) const {
  Pose p;
  if (Solve(s, std::vector<double>(s.size(), 1.0), &p)) models->push_back(p);
}

bool TranslationEstimator::NonMinimal(const std::vector<int>& pts, const Pose& start,
                                      Pose* out) const {
  if (pts.size() < 2) return false;
  // Weighting by 1 / range^2 turns distances to the lines into angles, the errors the camera
  // makes; two passes settle the ranges.
  Pose cur = start;
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<double> w;
    w.reserve(pts.size());
    for (int i : pts) w.push_back(1.0 / std::max(1.0, (data_[i].world - cur.center).squaredNorm()));
    if (!Solve(pts, w, &cur)) return false;
  }
  *out = cur;
  return true;
}

double TranslationEstimator::Residual(const Pose& m, int i) const {
  return ReprojectionError(camera_, m, data_[i]);
}

RansacResult<Pose> EstimateTranslation(const common::PinholeIntrinsics& camera,
                                       const std::vector<Correspondence>& data,
                                       const Eigen::Matrix3d& R, const RansacOptions& options) {
  TranslationEstimator est(camera, data, R);
  return LoRansac(est, options);
}

}  // namespace navmark::client::pose
