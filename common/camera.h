// The camera model the simulator renders with and the onboard pipeline locates with: a pinhole
// (eq. 45) with optional radial distortion, and its mounting on the aircraft body. Pixel
// coordinates put the centre of the top-left pixel at (0, 0), x to the right, y down; the
// camera frame has z along the optical axis, x along image rows and y down the columns.
#pragma once

#include <Eigen/Core>
#include <optional>

#include "common/status.h"

namespace navmark::common {

struct PinholeIntrinsics {
  double fx = 0, fy = 0;  // focal length in pixels: f0 / pixel pitch (eq. 45)
  double cx = 0, cy = 0;  // principal point in pixels
  int width = 0, height = 0;
  // Radial distortion, x_d = x (1 + k1 r^2 + k2 r^4) on normalised coordinates (Brown 1966).
  double k1 = 0, k2 = 0;

  // Square pixels of focal length `focal_px`, the principal point at the image centre (the
  // middle of pixels (width - 1) / 2, (height - 1) / 2), no distortion.
  static PinholeIntrinsics Centred(int width, int height, double focal_px);
  // From the lens focal length (mm) and pixel pitch (um), principal point at the image centre.
  static PinholeIntrinsics FromFocalLength(double focal_mm, double pixel_pitch_um, int width,
                                           int height);
  common::Status Validate() const;
  bool HasDistortion() const { return k1 != 0 || k2 != 0; }

  // Camera-frame point -> pixel (eq. 46 plus distortion); nullopt behind the camera.
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& x_cam) const;
  // Pixel -> unit ray in the camera frame (eq. 49), undistorting by fixed-point iteration.
  Eigen::Vector3d Ray(const Eigen::Vector2d& pixel) const;
  // Full field of view across the image width (rad), ignoring distortion.
  double HorizontalFov() const;
};

// How the camera sits on the aircraft: x_body = R_cam_body x_cam + lever_arm_body.
struct CameraMount {
  Eigen::Matrix3d R_cam_body = Eigen::Matrix3d::Identity();
  Eigen::Vector3d lever_arm_body = Eigen::Vector3d::Zero();  // camera centre in body axes (m)

  // Looking down, image top towards the nose, tilted forward by `tilt` radians from nadir
  // (0 = nadir, pi/2 = looking ahead at the horizon).
  static CameraMount Downward(double tilt_forward_rad = 0);
};

}  // namespace navmark::common
