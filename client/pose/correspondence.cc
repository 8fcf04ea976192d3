#include "client/pose/correspondence.h"

#include <limits>

namespace navmark::client::pose {

double ReprojectionError(const common::PinholeIntrinsics& camera, const Pose& pose,
                         const Correspondence& c) {
  const auto p = camera.Project(pose.R_world_cam * (c.world - pose.center));
  if (!p) return std::numeric_limits<double>::infinity();
  return (*p - c.pixel).norm();
}

}  // namespace navmark::client::pose
