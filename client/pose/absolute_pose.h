// 6-DoF camera pose from 2-D/3-D correspondences: P3P minimal samples (Ke & Roumeliotis 2017,
// OpenCV's AP3P) inside LO-RANSAC, the local optimisation being Levenberg-Marquardt on the
// inliers (OpenCV's solvePnPRefineLM). Dissertation §5.2 and §5.2.1.
#pragma once

#include <vector>

#include "client/pose/correspondence.h"
#include "client/pose/lo_ransac.h"

namespace navmark::client::pose {

class AbsolutePoseEstimator {
 public:
  using Model = Pose;
  static constexpr int kMinimalSample = 3;
  AbsolutePoseEstimator(const common::PinholeIntrinsics& camera,
                        const std::vector<Correspondence>& data);
  void Minimal(const std::vector<int>& sample, std::vector<Pose>* models) const;
  bool NonMinimal(const std::vector<int>& points, const Pose& start, Pose* out) const;
  double Residual(const Pose& m, int i) const;
  int size() const { return int(data_.size()); }

 private:
  const common::PinholeIntrinsics& camera_;
  const std::vector<Correspondence>& data_;
  Eigen::Vector3d origin_;  // centroid of the landmarks: solvers see small coordinates
};

RansacResult<Pose> EstimateAbsolutePose(const common::PinholeIntrinsics& camera,
                                        const std::vector<Correspondence>& data,
                                        const RansacOptions& options);

}  // namespace navmark::client::pose
