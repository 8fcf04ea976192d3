#include "client/pose/prior_pose.h"

#include "client/pose/pose_refinement.h"

namespace navmark::client::pose {

PriorPoseEstimator::PriorPoseEstimator(const common::PinholeIntrinsics& camera,
                                       const std::vector<Correspondence>& data,
                                       const Eigen::Matrix3d& R_prior, double sigma_rad)
    : camera_(camera),
      data_(data),
      R_prior_(R_prior),
      sigma_rad_(sigma_rad),
      translation_(camera, data, R_prior) {}

void PriorPoseEstimator::Minimal(const std::vector<int>& sample, std::vector<Pose>* models) const {
  // The 2-point centre with the prior's attitude: the most likely attitude, and two points
  // are the fewest that can all be inliers among many outliers.
  translation_.Minimal(sample, models);
}

bool PriorPoseEstimator::NonMinimal(const std::vector<int>& points, const Pose& start,
                                    Pose* out) const {
  if (points.size() < 3) return false;
  std::vector<Correspondence> in;
  in.reserve(points.size());
  for (int i : points) in.push_back(data_[size_t(i)]);
  RefineOptions o;
  o.rotation_prior_sigma_rad = sigma_rad_;
  o.rotation_prior = R_prior_;
  o.covariance = false;
  o.max_iterations = 10;
  auto r = RefinePose(camera_, in, start, o);
  if (!r.ok()) return false;
  *out = r->pose;
  return true;
}

double PriorPoseEstimator::Residual(const Pose& m, int i) const {
  return ReprojectionError(camera_, m, data_[size_t(i)]);
}

RansacResult<Pose> EstimatePoseWithPrior(const common::PinholeIntrinsics& camera,
                                         const std::vector<Correspondence>& data,
                                         const Eigen::Matrix3d& R_prior, double sigma_rad,
                                         const RansacOptions& options) {
  return LoRansac(PriorPoseEstimator(camera, data, R_prior, sigma_rad), options);
}

}  // namespace navmark::client::pose
