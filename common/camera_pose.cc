#include "common/camera_pose.h"

#include <cmath>

namespace navmark::common {

Eigen::Matrix3d EcefToNedAt(const Geodetic& p) {
  const double sl = std::sin(p.lat), cl = std::cos(p.lat);
  const double so = std::sin(p.lon), co = std::cos(p.lon);
  Eigen::Matrix3d R;
  R << -sl * co, -sl * so, cl,  //
      -so, co, 0.0,             //
      -cl * co, -cl * so, -sl;
  return R;
}

CameraPose CameraPoseFromBody(const Geodetic& body, const Attitude& attitude,
                              const CameraMount& mount) {
  const Eigen::Matrix3d R_ned_ecef = EcefToNedAt(body).transpose();
  const Eigen::Matrix3d R_body_ecef = R_ned_ecef * BodyToNed(attitude);
  CameraPose pose;
  pose.R_cam_ecef = R_body_ecef * mount.R_cam_body;
  pose.center_ecef = GeodeticToEcef(body) + R_body_ecef * mount.lever_arm_body;
  return pose;
}

std::optional<Eigen::Vector2d> ProjectEcef(const CameraPose& pose, const PinholeIntrinsics& k,
                                           const Eigen::Vector3d& x_ecef) {
  return k.Project(pose.R_cam_ecef.transpose() * (x_ecef - pose.center_ecef));
}

}  // namespace navmark::common
