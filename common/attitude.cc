#include "common/attitude.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace navmark::common {

Eigen::Matrix3d BodyToNed(const Attitude& a) {
  return (Eigen::AngleAxisd(a.yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(a.pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(a.roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Attitude AttitudeFromBodyToNed(const Eigen::Matrix3d& R) {
  Attitude a;
  a.pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  a.roll = std::atan2(R(2, 1), R(2, 2));
  a.yaw = std::atan2(R(1, 0), R(0, 0));
  return a;
}

double WrapPi(double a) {
  a = std::remainder(a, 2 * std::numbers::pi);
  return a <= -std::numbers::pi ? a + 2 * std::numbers::pi : a;
}

}  // namespace navmark::common
