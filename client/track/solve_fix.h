// The pose stages of fine tracking (dissertation ch. V), shared by every kind of match: a
// robust pose from 2-D/3-D correspondences (3-DoF with the INS attitude, or 6-DoF) in
// LO-RANSAC, refinement with landmark uncertainty, the fix back to the body origin with its
// covariance, and the quality gates that decide whether it is reported.
#pragma once

#include <cstdint>
#include <vector>

#include "client/pose/correspondence.h"
#include "client/track/local_frame.h"
#include "client/track/track_types.h"

namespace navmark::client::track {

// `landmark_ids[i]` is correspondence i's landmark. Fills out->fix (or out->reason), the
// inlier and outlier ids, counts, residuals and timings; out->queried is the caller's.
// `mean_depth` (m) is the landmarks' mean depth in the prior camera.
void SolveFix(const std::vector<pose::Correspondence>& corr,
              const std::vector<int64_t>& landmark_ids, const LocalFrame& frame, double mean_depth,
              const common::PinholeIntrinsics& camera, const common::CameraMount& mount,
              const PosePrior& prior, const TrackerOptions& options, TrackResult* out);

}  // namespace navmark::client::track
