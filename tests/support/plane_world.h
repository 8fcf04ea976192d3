// A textured plane seen by a pinhole camera at any pose: the renderer's core without GDAL, a
// DEM or the simulator, so that the onboard-only build tests fine tracking too. The texture
// lies on the local tangent plane at `corner` (north up, east right, `gsd` m per pixel), where
// the geometry is exact; each camera pixel's ray meets the plane and samples the texture
// bilinearly (the camera's pixel should be about the texture's, as the tests' are).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>

#include "common/camera.h"
#include "common/camera_pose.h"
#include "common/geodesy.h"

namespace navmark::testing {

// A camera at a pose above the plane and what it saw (the truth the tests compare with).
struct PlaneView {
  common::PinholeIntrinsics camera;
  common::CameraMount mount = common::CameraMount::Downward(0);
  common::Geodetic truth;  // the body (camera) position
  common::Attitude attitude;
  cv::Mat image;  // Render's frame, before any sensor
};

class PlaneWorld {
 public:
  PlaneWorld(cv::Mat texture, const common::Geodetic& corner, double gsd_m);

  // The ground at texture pixel (u, v) (OpenCV's convention: (0, 0) the first pixel's centre).
  common::Geodetic Ground(double u, double v) const;
  // The point `height_m` above the plane at texture pixel (u, v), along its normal.
  common::Geodetic Above(double u, double v, double height_m) const;
  // Where a ray (ECEF origin and direction) meets the plane; nullopt when it does not.
  std::optional<common::Geodetic> Intersect(const Eigen::Vector3d& origin_ecef,
                                            const Eigen::Vector3d& direction_ecef) const;
  // The 8-bit grey frame a camera at `pose` sees; off the texture, grey 0. With `supersample`
  // k > 1, rendered at k times the resolution and averaged down (a camera pixel coarser than
  // the texture's sees the mean of its footprint, not an aliased sample of it).
  cv::Mat Render(const common::PinholeIntrinsics& camera, const common::CameraPose& pose,
                 int supersample = 1) const;
  // A downward camera `height_m` above texture pixel (u, v) with `attitude`, and its frame.
  PlaneView Look(const common::PinholeIntrinsics& camera, double u, double v, double height_m,
                 const common::Attitude& attitude, int supersample = 1) const;
  // As a sensor gives it: Gaussian blur of `blur_px`, gain, read-out noise of `noise` grey
  // levels (seeded), rounded to 8 bits; with JPEG's loss at `jpeg_quality` (0: none).
  static cv::Mat Sensor(const cv::Mat& grey, double blur_px, double gain, double noise,
                        uint64_t seed, int jpeg_quality = 0);

  const cv::Mat& texture() const { return texture_; }
  double gsd_m() const { return gsd_m_; }

 private:
  cv::Mat texture_;
  common::Geodetic corner_;
  common::LocalNed ned_;
  double gsd_m_;
};

}  // namespace navmark::testing
