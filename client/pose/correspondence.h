// The inputs and output of the fine-tracking estimators (dissertation ch. V): 2-D/3-D
// correspondences between image keypoints and database landmarks, and the camera pose they
// determine, in a local Euclidean world frame (e.g. NED at the tile; ECEF coordinates are too
// large for well-conditioned minimal solvers).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "common/camera.h"

namespace navmark::client::pose {

struct Correspondence {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();      // measured keypoint (distorted pixels)
  Eigen::Vector3d ray = Eigen::Vector3d::UnitZ();       // its unit ray in the camera frame
  Eigen::Vector3d world = Eigen::Vector3d::Zero();      // the landmark, local world frame (m)
  Eigen::Matrix3d world_cov = Eigen::Matrix3d::Zero();  // its own uncertainty (m^2), eq. 91
  double pixel_sigma = 1;                               // keypoint uncertainty (px)
  // The share of its height error that every landmark of the footprint has in common (m^2),
  // not in world_cov: a terrain height's or a DEM's offset over a few kilometres moves all
  // of them together, which moves the camera's height and nothing else of the pose.
  double common_down_var = 0;
};

// A landmark's covariance split into its own part (world_cov) and the footprint's common
// height offset (common_down_var), from its stated sigmas (m): of the vertical sigma, at most
// `relief_sigma_m` is its own (the relief a terrain height or a DEM leaves within one
// footprint), the rest common. Treated as independent, a constant terrain height's 30 m hides
// the perspective that tells the attitude from the position (measured, docs/results.md).
void SetLandmarkUncertainty(double sigma_h_m, double sigma_v_m, double relief_sigma_m,
                            Correspondence* c);

// Camera pose in the local world frame: x_cam = R_world_cam (x_world - center).
struct Pose {
  Eigen::Matrix3d R_world_cam = Eigen::Matrix3d::Identity();
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
};

// Reprojection error (px) of a correspondence under a pose; +inf behind the camera.
double ReprojectionError(const common::PinholeIntrinsics& camera, const Pose& pose,
                         const Correspondence& c);

}  // namespace navmark::client::pose
