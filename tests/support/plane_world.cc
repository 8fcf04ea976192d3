#include "support/plane_world.h"

#include <Eigen/Core>
#include <opencv2/imgproc.hpp>

namespace navmark::testing {

PlaneWorld::PlaneWorld(cv::Mat texture, const common::Geodetic& corner, double gsd_m)
    : texture_(std::move(texture)), corner_(corner), ned_(corner), gsd_m_(gsd_m) {}

common::Geodetic PlaneWorld::Ground(double u, double v) const {
  return ned_.FromNed({-v * gsd_m_, u * gsd_m_, 0});
}

cv::Mat PlaneWorld::Render(const common::PinholeIntrinsics& camera,
                           const common::CameraPose& pose) const {
  // In the plane's NED frame: the camera centre and each pixel's ray, to down = 0.
  const Eigen::Matrix3d R_ned_ecef = common::EcefToNedAt(corner_);
  const Eigen::Vector3d c = ned_.ToNed(common::EcefToGeodetic(pose.center_ecef));
  const Eigen::Matrix3d R = R_ned_ecef * pose.R_cam_ecef;  // camera -> NED
  cv::Mat map_u(camera.height, camera.width, CV_32F), map_v(camera.height, camera.width, CV_32F);
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const Eigen::Vector3d d = R * camera.Ray({x, y});
      float u = -1, v = -1;
      if (d.z() > 1e-9) {
        const double t = -c.z() / d.z();  // the plane is down = 0, the camera above it
        const Eigen::Vector3d g = c + t * d;
        u = float(g.y() / gsd_m_);
        v = float(-g.x() / gsd_m_);
      }
      map_u.at<float>(y, x) = u;
      map_v.at<float>(y, x) = v;
    }
  }
  cv::Mat out;
  cv::remap(texture_, out, map_u, map_v, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

cv::Mat PlaneWorld::Sensor(const cv::Mat& grey, double blur_px, double gain, double noise,
                           uint64_t seed) {
  cv::Mat f;
  grey.convertTo(f, CV_32F, gain);
  if (blur_px > 0) cv::GaussianBlur(f, f, cv::Size(), blur_px);
  cv::Mat n(f.size(), CV_32F);
  cv::RNG rng(seed);
  rng.fill(n, cv::RNG::NORMAL, 0, noise);
  cv::Mat out;
  cv::Mat(f + n).convertTo(out, CV_8U);  // saturating
  return out;
}

}  // namespace navmark::testing
