// Aircraft attitude as roll, pitch and yaw (rad) of the body frame (x nose, y right wing,
// z down) against local north-east-down, in the aerospace Z-Y-X order (§2.2):
// R_body_ned = Rz(yaw) Ry(pitch) Rx(roll).
#pragma once

#include <Eigen/Core>

namespace navmark::common {

struct Attitude {
  double roll = 0, pitch = 0, yaw = 0;
};

Eigen::Matrix3d BodyToNed(const Attitude& a);
// Inverse of BodyToNed; pitch in [-pi/2, pi/2], yaw and roll in (-pi, pi].
Attitude AttitudeFromBodyToNed(const Eigen::Matrix3d& R_body_ned);
// Angle wrapped to (-pi, pi].
double WrapPi(double a);

}  // namespace navmark::common
