// What a downward camera resolves on the ground (§2.4.4): the ground sample distance at a
// height above terrain and the instantaneous field of view, which the dissertation defines as
// the image's ground footprint, IFOV ~ GSD x (M, N) (eq. 55). Scale filtering (§5.5.5,
// client/match/scale_filter.h) builds on these.
#pragma once

#include "common/camera.h"
#include "common/status.h"

namespace navmark::common {

using common::PinholeIntrinsics;

// Angle (rad) one pixel subtends at the principal point: atan(1 / f), f the geometric mean of
// fx and fy.
double PixelAngle(const PinholeIntrinsics& k);

// Nadir ground sample distance (m) from height above terrain (m): h tan(PixelAngle) = h / f.
// The one GSD function: scale windows, tracking and the search's nominal scale all use it.
common::StatusOr<double> NadirGsd(const PinholeIntrinsics& k, double height_above_terrain_m);

// Eq. 55: the IFOV, the ground footprint (m) of the whole image at nadir, GSD x (width, height).
struct Footprint {
  double gsd_m = 0;
  double width_m = 0, height_m = 0;
};
common::StatusOr<Footprint> NadirFootprint(const PinholeIntrinsics& k,
                                           double height_above_terrain_m);

}  // namespace navmark::common
