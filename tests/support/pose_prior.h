// An INS prior near a frame's true pose, as the fine-tracking tests give it: the position
// `offset_ned` metres off with `sigma_h` horizontal sigma, the attitude a few hundredths of a
// degree off with a sigma of 0.1 degree.
#pragma once

#include <Eigen/Core>

#include "client/track/track_types.h"
#include "common/geodesy.h"

namespace navmark::testing {

inline client::track::PosePrior PriorNear(const common::Geodetic& truth,
                                          const common::Attitude& attitude,
                                          const Eigen::Vector3d& offset_ned, double sigma_h) {
  client::track::PosePrior p;
  p.body = common::LocalNed(truth).FromNed(offset_ned);
  p.attitude = {attitude.roll + common::DegToRad(0.05), attitude.pitch - common::DegToRad(0.04),
                attitude.yaw + common::DegToRad(0.05)};
  p.cov_ned = Eigen::Vector3d(sigma_h * sigma_h, sigma_h * sigma_h, 100).asDiagonal();
  p.attitude_sigma_rad = common::DegToRad(0.1);
  return p;
}

}  // namespace navmark::testing
