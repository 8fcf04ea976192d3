#include "common/navrank.h"

#include <algorithm>
#include <cmath>

namespace navmark::common {
namespace {
// floor(x + 0.5): the same rounding the SQL side uses, so both agree to the unit.
uint8_t RoundToRank(double v) {
  return static_cast<uint8_t>(std::clamp(std::floor(v + 0.5), 0.0, 255.0));
}
}  // namespace

Status NavRankThresholds::Validate() const {
  if (!(0 <= tau_r0 && tau_r0 <= tau_r1 && tau_r1 <= tau_r2 && tau_r2 <= tau_max &&
        tau_max <= 255)) {
    return InvalidArgument(
        "NavRank thresholds must satisfy 0 <= tau_r0 <= tau_r1 <= tau_r2 <= "
        "tau_max <= 255 (got " +
        std::to_string(tau_r0) + ", " + std::to_string(tau_r1) + ", " + std::to_string(tau_r2) +
        ", " + std::to_string(tau_max) + ")");
  }
  return OkStatus();
}

uint8_t NavRankFromResponse(double response, double r_max, const NavRankThresholds& t) {
  if (!(r_max > 0) || !std::isfinite(response)) return static_cast<uint8_t>(t.tau_r1);
  const double ratio = std::clamp(response / r_max, 0.0, 1.0);
  return RoundToRank(t.tau_r1 + ratio * (t.tau_r2 - t.tau_r1));
}

uint8_t NavRank(double response, double r_max, int64_t queried, int64_t inliers, int64_t outliers,
                const NavRankThresholds& t) {
  if (inliers > 0) {
    const double ratio = std::clamp(
        static_cast<double>(inliers) / static_cast<double>(std::max(queried, inliers)), 0.0, 1.0);
    return RoundToRank(t.tau_r2 + ratio * (t.tau_max - t.tau_r2));
  }
  if (outliers > 0) return static_cast<uint8_t>(t.tau_r0);
  return NavRankFromResponse(response, r_max, t);
}

}  // namespace navmark::common
