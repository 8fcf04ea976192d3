// Fine tracking of one frame (dissertation ch. V): the landmarks of the cache projected with
// the INS prior, each image keypoint matched to the landmarks that project near it (2-NN by
// Hamming distance with the ratio test), a robust pose (3-DoF with the INS attitude, or
// 6-DoF) in LO-RANSAC, Levenberg-Marquardt refinement with landmark uncertainty, and quality
// gates that decide whether the fix is reported; a fix that moves the attitude far from the
// INS's is matched again around its own projections (TrackerOptions::rematch_attitude_deg).
// A refused frame says why. The sets the flight recorder keeps (Q_t, I_t, O_t, eq. 75-79) come
// out with every frame.
#pragma once

#include "client/match/landmarks.h"
#include "client/track/track_types.h"
#include "common/camera.h"

namespace navmark::client::track {

TrackResult TrackFrame(const match::ImageKeypoints& keypoints, const match::Landmarks& landmarks,
                       const common::PinholeIntrinsics& camera, const common::CameraMount& mount,
                       const PosePrior& prior, const TrackerOptions& options = {});

}  // namespace navmark::client::track
