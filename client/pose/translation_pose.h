// 3-DoF camera position with the attitude known (from the INS): each correspondence puts the
// camera centre on the line through its landmark along its world ray, so two landmarks fix it
// (a linear 2-point minimal solver) and many give a least-squares point. Inside LO-RANSAC.
// With the attitude known the problem is linear and far better conditioned than 6-DoF for a
// narrow camera, where rotation and translation trade off (the seed's §5.5, ≈15x less error).
#pragma once

#include <vector>

#include "client/pose/correspondence.h"
#include "client/pose/lo_ransac.h"

namespace navmark::client::pose {

class TranslationEstimator {
 public:
  using Model = Pose;  // rotation as given, centre estimated
  static constexpr int kMinimalSample = 2;
  TranslationEstimator(const common::PinholeIntrinsics& camera,
                       const std::vector<Correspondence>& data, const Eigen::Matrix3d& R_world_cam);
  void Minimal(const std::vector<int>& sample, std::vector<Pose>* models) const;
  bool NonMinimal(const std::vector<int>& points, const Pose& start, Pose* out) const;
  double Residual(const Pose& m, int i) const;
  int size() const { return int(data_.size()); }

 private:
  // Least-squares point closest to the lines (landmark, world ray) with weights.
  bool Solve(const std::vector<int>& pts, const std::vector<double>& w, Pose* out) const;
  const common::PinholeIntrinsics& camera_;
  const std::vector<Correspondence>& data_;
  Eigen::Matrix3d R_;
  std::vector<Eigen::Vector3d> dirs_;  // world ray directions
};

RansacResult<Pose> EstimateTranslation(const common::PinholeIntrinsics& camera,
                                       const std::vector<Correspondence>& data,
                                       const Eigen::Matrix3d& R_world_cam,
                                       const RansacOptions& options);

}  // namespace navmark::client::pose
