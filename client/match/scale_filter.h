// Scale filtering (§2.4.4 eq. 56, §5.5.5). A camera at a height above terrain resolves ground
// structure between its GSD and its IFOV; the database's landmarks are kept only within that
// absolute-scale window, and the image's keypoints only if they are not finer than the
// database's finest landmarks (the seed dropped the first octave this way: its frames had
// 0.23 m GSD against a 0.5 m database).
#pragma once

#include <vector>

#include "common/camera_footprint.h"

namespace navmark::client::match {

struct ScaleWindow {
  double min_m = 0, max_m = 0;
};

// Absolute scales (m) of landmarks the camera can match: a keypoint of the camera's smallest
// detectable size (in pixels) up to the smaller side of the footprint (eq. 56).
common::StatusOr<ScaleWindow> ResolvableLandmarkScales(const common::PinholeIntrinsics& k,
                                                       double height_above_terrain_m,
                                                       double min_keypoint_px);

// Which image keypoints to keep: absolute scale (size in pixels x GSD) at least the database's
// smallest absolute scale.
std::vector<bool> KeypointsNotFinerThanDatabase(const std::vector<float>& sizes_px, double gsd_m,
                                                double database_min_scale_m);

}  // namespace navmark::client::match
