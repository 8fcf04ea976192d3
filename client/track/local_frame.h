// A local NED frame at the prior's nadir point on the ellipsoid, in which fine tracking solves:
// ECEF coordinates are too large for well-conditioned minimal solvers.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "client/match/landmarks.h"
#include "client/pose/correspondence.h"
#include "client/track/track_types.h"
#include "common/camera.h"

namespace navmark::client::track {

struct LocalFrame {
  Eigen::Vector3d origin;  // ECEF
  Eigen::Matrix3d R_ecef_ned;
  pose::Pose prior_pose;  // the prior camera pose in the frame
  Eigen::Vector3d ToLocal(const Eigen::Vector3d& ecef) const {
    return R_ecef_ned * (ecef - origin);
  }
};

LocalFrame LocalFrameAtPrior(const PosePrior& prior, const common::CameraMount& mount);

// The camera pose of a body at `body` with `attitude` in `frame`'s coordinates.
pose::Pose CameraPoseInFrame(const LocalFrame& frame, const common::Geodetic& body,
                             const common::Attitude& attitude, const common::CameraMount& mount);

// Every landmark projected with the prior: those inside the image are Q_t, what the camera
// should see.
struct Projection {
  std::vector<Eigen::Vector3d> local;  // every landmark in the local frame
  std::vector<int32_t> visible;        // landmarks inside the image
  std::vector<Eigen::Vector2d> pixel;  // where each visible one projects
  double mean_depth = 0;               // of the visible ones (m)
};

Projection ProjectLandmarks(const match::Landmarks& landmarks,
                            const common::PinholeIntrinsics& camera, const LocalFrame& frame);

// ProjectLandmarks, with the ones the frame should see recorded as out->queried (Q_t); false,
// with out->reason, when none does.
bool ProjectQueried(const match::Landmarks& landmarks, const common::PinholeIntrinsics& camera,
                    const LocalFrame& frame, Projection* projection, TrackResult* out);

}  // namespace navmark::client::track
