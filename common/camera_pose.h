// Where a camera is and where it looks, in ECEF, from the aircraft's geodetic position, its
// attitude and the camera's mounting (§2.4.3, eq. 40-44): the pose both the renderer and the
// onboard solvers work in.
#pragma once

#include <Eigen/Core>
#include <optional>

#include "common/attitude.h"
#include "common/camera.h"
#include "common/geodesy.h"

namespace navmark::common {

struct CameraPose {
  Eigen::Vector3d center_ecef = Eigen::Vector3d::Zero();     // t^w of eq. 41
  Eigen::Matrix3d R_cam_ecef = Eigen::Matrix3d::Identity();  // R_cam^w
};

// Rotation from ECEF to the local NED frame at a geodetic position.
Eigen::Matrix3d EcefToNedAt(const Geodetic& p);

CameraPose CameraPoseFromBody(const Geodetic& body, const Attitude& attitude,
                              const CameraMount& mount);

// Pixel a world point (ECEF) projects to (eq. 44-48); nullopt behind the camera.
std::optional<Eigen::Vector2d> ProjectEcef(const CameraPose& pose, const PinholeIntrinsics& k,
                                           const Eigen::Vector3d& x_ecef);

}  // namespace navmark::common
