// The camera pose with the INS attitude as a soft prior, robustly: 2-point hypotheses with the
// INS attitude (translation_pose.h) inside LO-RANSAC, each local optimisation the maximum a
// posteriori 6-DoF pose (pose_refinement.h, the attitude's prior of the INS's sigma), so that
// the inliers an attitude error hides at the image's edges are found as the attitude moves.
// Between 3-DoF, which trusts the INS attitude, and P3P, which ignores it (dissertation §5.2,
// §5.5): the INS's sigma decides how far the image may move it.
#pragma once

#include <vector>

#include "client/pose/correspondence.h"
#include "client/pose/lo_ransac.h"
#include "client/pose/translation_pose.h"

namespace navmark::client::pose {

class PriorPoseEstimator {
 public:
  using Model = Pose;
  static constexpr int kMinimalSample = 2;
  // `R_prior` is the INS's R_world_cam; `sigma_rad` its attitude sigma per axis (> 0).
  PriorPoseEstimator(const common::PinholeIntrinsics& camera,
                     const std::vector<Correspondence>& data, const Eigen::Matrix3d& R_prior,
                     double sigma_rad);
  void Minimal(const std::vector<int>& sample, std::vector<Pose>* models) const;
  bool NonMinimal(const std::vector<int>& points, const Pose& start, Pose* out) const;
  double Residual(const Pose& m, int i) const;
  int size() const { return int(data_.size()); }

 private:
  const common::PinholeIntrinsics& camera_;
  const std::vector<Correspondence>& data_;
  Eigen::Matrix3d R_prior_;
  double sigma_rad_;
  TranslationEstimator translation_;  // the hypotheses
};

RansacResult<Pose> EstimatePoseWithPrior(const common::PinholeIntrinsics& camera,
                                         const std::vector<Correspondence>& data,
                                         const Eigen::Matrix3d& R_prior, double sigma_rad,
                                         const RansacOptions& options);

}  // namespace navmark::client::pose
