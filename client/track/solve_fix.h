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

// Whether a fix's attitude is far enough from the prior's (TrackerOptions::
// rematch_attitude_deg) that the frame is matched again where the fix puts the landmarks.
bool WorthMatchingAgain(const PosePrior& prior, const TrackResult& fix, const TrackerOptions& o);

// Where the fix puts the camera, with the fix's uncertainty, to match the frame again with:
// its body and attitude, its covariance, its largest attitude sigma.
PosePrior PriorAtFix(const TrackResult& fix);

// The second pass's result in place of the first's, its times the two passes' (a second pass
// that does not fix leaves the first, which passed every gate).
void TakeSecondPass(TrackResult&& again, TrackResult* out);

}  // namespace navmark::client::track
