#include "client/pose/correspondence.h"

#include <algorithm>
#include <limits>

namespace navmark::client::pose {

double ReprojectionError(const common::PinholeIntrinsics& camera, const Pose& pose,
                         const Correspondence& c) {
  const auto p = camera.Project(pose.R_world_cam * (c.world - pose.center));
  if (!p) return std::numeric_limits<double>::infinity();
  return (*p - c.pixel).norm();
}

void SetLandmarkUncertainty(double sh, double sv, double relief, Correspondence* c) {
  const double own_v = std::min(sv, relief);
  c->world_cov = Eigen::Vector3d(sh * sh, sh * sh, own_v * own_v).asDiagonal();
  c->common_down_var = sv * sv - own_v * own_v;
}

}  // namespace navmark::client::pose
