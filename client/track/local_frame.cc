#include "client/track/local_frame.h"

#include "common/camera_pose.h"
#include "common/geodesy.h"

namespace navmark::client::track {

LocalFrame LocalFrameAtPrior(const PosePrior& prior, const common::CameraMount& mount) {
  const common::Geodetic origin_g{prior.body.lat, prior.body.lon, 0};
  LocalFrame f;
  f.origin = common::GeodeticToEcef(origin_g);
  f.R_ecef_ned = common::EcefToNedAt(origin_g);
  f.prior_pose = CameraPoseInFrame(f, prior.body, prior.attitude, mount);
  return f;
}

pose::Pose CameraPoseInFrame(const LocalFrame& frame, const common::Geodetic& body,
                             const common::Attitude& attitude, const common::CameraMount& mount) {
  const common::CameraPose cam = common::CameraPoseFromBody(body, attitude, mount);
  pose::Pose p;
  p.R_world_cam = cam.R_cam_ecef.transpose() * frame.R_ecef_ned.transpose();
  p.center = frame.R_ecef_ned * (cam.center_ecef - frame.origin);
  return p;
}

Projection ProjectLandmarks(const match::Landmarks& lm, const common::PinholeIntrinsics& k,
                            const LocalFrame& frame) {
  Projection out;
  out.local.resize(lm.size());
  for (size_t j = 0; j < lm.size(); ++j) {
    out.local[j] = frame.ToLocal(lm.ecef[j]);
    const Eigen::Vector3d x =
        frame.prior_pose.R_world_cam * (out.local[j] - frame.prior_pose.center);
    const auto p = k.Project(x);
    if (!p || p->x() < -0.5 || p->y() < -0.5 || p->x() > k.width - 0.5 || p->y() > k.height - 0.5) {
      continue;
    }
    out.visible.push_back(int32_t(j));
    out.pixel.push_back(*p);
    out.mean_depth += x.z();
  }
  if (!out.visible.empty()) out.mean_depth /= out.visible.size();
  return out;
}

bool ProjectQueried(const match::Landmarks& lm, const common::PinholeIntrinsics& k,
                    const LocalFrame& frame, Projection* proj, TrackResult* out) {
  *proj = ProjectLandmarks(lm, k, frame);
  for (int32_t j : proj->visible) out->queried.push_back(lm.id[size_t(j)]);
  if (proj->visible.empty()) {
    out->reason = "no landmark of the cache projects into the frame";
    return false;
  }
  return true;
}

}  // namespace navmark::client::track
