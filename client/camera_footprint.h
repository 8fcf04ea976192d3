// What a downward camera resolves on the ground (§2.4.4): instantaneous field of view of one
// pixel and the ground sample distance at a height above terrain. Scale filtering of landmarks
// and keypoints (§5.5.5) builds on these.
#pragma once

#include "common/status.h"

namespace navmark::client {

struct PinholeIntrinsics {
  double fx = 0, fy = 0;  // focal length in pixels
  double cx = 0, cy = 0;  // principal point in pixels
  int width = 0, height = 0;
  common::Status Validate() const;
};

// IFOV (rad) of one pixel at the principal point: atan(1 / f), geometric mean of x and y.
double PixelIfov(const PinholeIntrinsics& k);

// Nadir ground sample distance (m) from height above terrain (m): h * tan(IFOV) = h / f.
common::StatusOr<double> NadirGsd(const PinholeIntrinsics& k, double height_above_terrain_m);

}  // namespace navmark::client
