#include "common/camera_footprint.h"

#include <cmath>

namespace navmark::common {

double PixelAngle(const PinholeIntrinsics& k) { return std::atan(1.0 / std::sqrt(k.fx * k.fy)); }

common::StatusOr<double> NadirGsd(const PinholeIntrinsics& k, double h) {
  NAVMARK_RETURN_IF_ERROR(k.Validate());
  if (!(h > 0) || !std::isfinite(h)) {
    return common::InvalidArgument("height above terrain must be a positive number of metres");
  }
  return h / std::sqrt(k.fx * k.fy);
}

common::StatusOr<Footprint> NadirFootprint(const PinholeIntrinsics& k, double h) {
  NAVMARK_ASSIGN_OR_RETURN(const double gsd, NadirGsd(k, h));
  return Footprint{gsd, gsd * k.width, gsd * k.height};
}

}  // namespace navmark::common
