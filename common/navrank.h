// NavRank (dissertation §3.5.3, eq. 80): the 0-255 usefulness score of a landmark.
//   outliers, never inliers      -> tau_r0
//   never classified             -> tau_r1 + (r / r_max) (tau_r2 - tau_r1)
//   inliers                      -> tau_r2 + (m(I) / m(Q)) (tau_max - tau_r2)
// Eq. 80's cases overlap for a landmark that was both an inlier and an outlier; we take the
// inlier branch, whose ratio m(I)/m(Q) already counts the outlier occurrences against it.
#pragma once

#include <cstdint>

#include "common/status.h"

namespace navmark::common {

struct NavRankThresholds {
  int tau_r0 = 0;
  int tau_r1 = 1;
  int tau_r2 = 127;
  int tau_max = 255;
  // Requires 0 <= tau_r0 <= tau_r1 <= tau_r2 <= tau_max <= 255.
  Status Validate() const;
};

// Middle branch of eq. 80. Response is clamped to [0, r_max]; r_max <= 0 gives tau_r1.
uint8_t NavRankFromResponse(double response, double r_max, const NavRankThresholds& t);

// Full eq. 80 from a landmark's multiplicities in Q (queried), I (inliers), O (outliers).
uint8_t NavRank(double response, double r_max, int64_t queried, int64_t inliers, int64_t outliers,
                const NavRankThresholds& t);

}  // namespace navmark::common
