#include "client/match/scale_filter.h"

#include <algorithm>
#include <cmath>

namespace navmark::client::match {

common::StatusOr<ScaleWindow> ResolvableLandmarkScales(const common::PinholeIntrinsics& k, double h,
                                                       double min_keypoint_px) {
  if (!(min_keypoint_px > 0) || !std::isfinite(min_keypoint_px)) {
    return common::InvalidArgument(
        "the smallest keypoint size must be a positive number of pixels");
  }
  NAVMARK_ASSIGN_OR_RETURN(const auto f, common::NadirFootprint(k, h));
  return ScaleWindow{f.gsd_m * min_keypoint_px, std::min(f.width_m, f.height_m)};
}

std::vector<bool> KeypointsNotFinerThanDatabase(const std::vector<float>& sizes_px, double gsd_m,
                                                double database_min_scale_m) {
  std::vector<bool> keep(sizes_px.size());
  for (size_t i = 0; i < sizes_px.size(); ++i)
    keep[i] = sizes_px[i] * gsd_m >= database_min_scale_m;
  return keep;
}

}  // namespace navmark::client::match
