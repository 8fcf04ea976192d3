#include "support/plane_world.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace navmark::testing {

PlaneWorld::PlaneWorld(cv::Mat texture, const common::Geodetic& corner, double gsd_m)
    : texture_(std::move(texture)), corner_(corner), ned_(corner), gsd_m_(gsd_m) {}

common::Geodetic PlaneWorld::Ground(double u, double v) const {
  return ned_.FromNed({-v * gsd_m_, u * gsd_m_, 0});
}

common::Geodetic PlaneWorld::Above(double u, double v, double height_m) const {
  return ned_.FromNed({-v * gsd_m_, u * gsd_m_, -height_m});
}

std::optional<common::Geodetic> PlaneWorld::Intersect(const Eigen::Vector3d& origin_ecef,
                                                      const Eigen::Vector3d& direction_ecef) const {
  const Eigen::Vector3d c = ned_.ToNed(common::EcefToGeodetic(origin_ecef));
  const Eigen::Vector3d d = common::EcefToNedAt(corner_) * direction_ecef;
  if (!(d.z() * -c.z() > 0)) return std::nullopt;  // parallel, or pointing away
  return ned_.FromNed(c - c.z() / d.z() * d);
}

PlaneView PlaneWorld::Look(const common::PinholeIntrinsics& camera, double u, double v,
                           double height_m, const common::Attitude& attitude,
                           int supersample) const {
  PlaneView view;
  view.camera = camera;
  view.truth = common::LocalNed(Ground(u, v)).FromNed({0, 0, -height_m});
  view.attitude = attitude;
  view.image =
      Render(camera, common::CameraPoseFromBody(view.truth, attitude, view.mount), supersample);
  return view;
}

cv::Mat PlaneWorld::Render(const common::PinholeIntrinsics& camera_in,
                           const common::CameraPose& pose, int supersample) const {
  common::PinholeIntrinsics camera = camera_in;
  if (supersample > 1) {
    // Pixel (x, y) of the fine camera covers ((x + 0.5) / k - 0.5, ...) of the coarse one.
    const double k = supersample;
    camera.width *= supersample;
    camera.height *= supersample;
    camera.fx *= k;
    camera.fy *= k;
    camera.cx = (camera_in.cx + 0.5) * k - 0.5;
    camera.cy = (camera_in.cy + 0.5) * k - 0.5;
  }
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
  if (supersample > 1) {
    cv::resize(out, out, cv::Size(camera_in.width, camera_in.height), 0, 0, cv::INTER_AREA);
  }
  return out;
}

namespace {

// JPEG's loss without its codec (OpenCV's imgcodecs links GDAL, which the aircraft's build does
// not have): each 8 x 8 block's DCT quantised with the standard luminance table (ITU-T T.81
// Annex K) scaled to `quality` as libjpeg scales it, and transformed back.
cv::Mat JpegLike(const cv::Mat& grey, int quality) {
  static const int kTable[64] = {16,  11,  10,  16,  24, 40, 51,  61,  12,  12,  14,  19,  26,
                                 58,  60,  55,  14,  13, 16, 24,  40,  57,  69,  56,  14,  17,
                                 22,  29,  51,  87,  80, 62, 18,  22,  37,  56,  68,  109, 103,
                                 77,  24,  35,  55,  64, 81, 104, 113, 92,  49,  64,  78,  87,
                                 103, 121, 120, 101, 72, 92, 95,  98,  112, 100, 103, 99};
  const int scale = quality < 50 ? 5000 / quality : 200 - 2 * quality;
  cv::Mat q(8, 8, CV_32F);
  for (int i = 0; i < 64; ++i)
    q.at<float>(i / 8, i % 8) = float(std::max(1, (kTable[i] * scale + 50) / 100));
  cv::Mat f;
  grey.convertTo(f, CV_32F, 1, -128);
  for (int y = 0; y + 8 <= f.rows; y += 8) {
    for (int x = 0; x + 8 <= f.cols; x += 8) {
      cv::Mat block = f(cv::Rect(x, y, 8, 8)), d;
      cv::dct(block, d);
      for (int r = 0; r < 8; ++r)
        for (int c = 0; c < 8; ++c)
          d.at<float>(r, c) = std::round(d.at<float>(r, c) / q.at<float>(r, c)) * q.at<float>(r, c);
      cv::idct(d, block);
    }
  }
  cv::Mat out;
  f.convertTo(out, CV_8U, 1, 128);
  return out;
}

}  // namespace

cv::Mat PlaneWorld::Sensor(const cv::Mat& grey, double blur_px, double gain, double noise,
                           uint64_t seed, int jpeg_quality) {
  cv::Mat f;
  grey.convertTo(f, CV_32F, gain);
  if (blur_px > 0) cv::GaussianBlur(f, f, cv::Size(), blur_px);
  cv::Mat n(f.size(), CV_32F);
  cv::RNG rng(seed);
  rng.fill(n, cv::RNG::NORMAL, 0, noise);
  cv::Mat out;
  cv::Mat(f + n).convertTo(out, CV_8U);  // saturating
  if (jpeg_quality > 0) out = JpegLike(out, jpeg_quality);
  return out;
}

}  // namespace navmark::testing
