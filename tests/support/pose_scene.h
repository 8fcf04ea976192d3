// A synthetic frame for the pose solvers' tests: a camera, its true pose, 2-D/3-D
// correspondences and which of them are true matches (each test builds its own geometry).
#pragma once

#include <vector>

#include "client/pose/correspondence.h"
#include "common/camera.h"

namespace navmark::testing {

struct PoseScene {
  common::PinholeIntrinsics camera;
  client::pose::Pose truth;
  std::vector<client::pose::Correspondence> data;
  std::vector<bool> inlier;
};

}  // namespace navmark::testing
