#include "support/calibration_flight.h"

#include <cmath>
#include <random>

#include "common/attitude.h"
#include "common/camera_pose.h"
#include "common/geodesy.h"

namespace navmark::testing {
namespace {
constexpr double kDeg = M_PI / 180;
}  // namespace

common::PinholeIntrinsics NominalCamera() {
  common::PinholeIntrinsics k;
  k.width = 1024, k.height = 768;
  k.fx = k.fy = 512 / std::tan(20 * kDeg);
  k.cx = 511.5, k.cy = 383.5;
  return k;
}

CalibrationTruth SeedTruth() {
  CalibrationTruth t;
  t.camera.fx *= 1.02, t.camera.fy *= 1.02;
  t.camera.cx += 10, t.camera.cy -= 10;
  t.camera.k1 = -0.05;
  t.mount.R_cam_body = common::BodyToNed({1.5 * kDeg, 1.5 * kDeg, 1.5 * kDeg}) * t.mount.R_cam_body;
  t.bias[1] = {6, -8, 5};
  t.bias[2] = {-3, 2, -4};
  return t;
}

CalibrationFlight FlyCalibration(const CalibrationTruth& t, CalibrationPath path, int n_frames,
                                 double noise_px, unsigned seed, int per_frame) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, 1);
  std::uniform_real_distribution<double> u(0, 1);
  const common::LocalNed ned(common::Geodetic{40 * kDeg, -99 * kDeg, 0});
  CalibrationFlight f;
  for (int i = 0; i < n_frames; ++i) {
    calib::ReferenceFrame fr;
    fr.frame = i;
    const double a = 2 * M_PI * i / n_frames;
    Eigen::Vector3d p;
    if (path == CalibrationPath::kTurnsAndClimbs) {
      const double agl = 1000 + 300 * std::sin(2 * a);
      p = {2500 * std::cos(a), 2500 * std::sin(a), -(480 + agl)};
      fr.attitude = {20 * kDeg, 3 * kDeg * std::cos(2 * a), common::WrapPi(a + M_PI / 2)};
    } else {
      p = {-3000 + 6000.0 * i / n_frames, 0, -1480};
      fr.attitude = {0, 0, 0};
    }
    fr.body = ned.FromNed(p);
    f.frames.push_back(fr);
    const common::CameraPose cam = common::CameraPoseFromBody(fr.body, fr.attitude, t.mount);
    const Eigen::Vector3d c_ned = ned.ToNed(common::EcefToGeodetic(cam.center_ecef));
    int added = 0;
    for (int tries = 0; added < per_frame && tries < 100 * per_frame; ++tries) {
      // A pixel, its ray to the ground (480-510 m; NED: up is negative), the point there; the
      // database stores it moved by its source's bias (source 1 west, source 2 east).
      const Eigen::Vector2d px(u(rng) * (t.camera.width - 1), u(rng) * (t.camera.height - 1));
      const Eigen::Vector3d ray = ned.RotationEcefToNed() * cam.R_cam_ecef * t.camera.Ray(px);
      const double ground_z = -480 - 30 * u(rng);
      if (!(ray.z() > 0.1)) continue;
      const Eigen::Vector3d g_ned = c_ned + ray * ((ground_z - c_ned.z()) / ray.z());
      const common::Geodetic g = ned.FromNed(g_ned);
      const int src = g_ned.y() < 0 ? 1 : 2;
      auto seen = common::ProjectEcef(cam, t.camera, common::GeodeticToEcef(g));
      if (!seen) continue;
      calib::Observation ob;
      ob.frame = i;
      ob.pixel = *seen + noise_px * Eigen::Vector2d(noise(rng), noise(rng));
      ob.landmark_ecef = common::GeodeticToEcef(common::LocalNed(g).FromNed(t.bias.at(src)));
      ob.source_id = src;
      ob.landmark_id = int64_t(f.obs.size());
      f.obs.push_back(ob);
      ++added;
    }
  }
  return f;
}

}  // namespace navmark::testing
