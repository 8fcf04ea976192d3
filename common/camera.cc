#include "common/camera.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace navmark::common {

PinholeIntrinsics PinholeIntrinsics::Centred(int width, int height, double focal_px) {
  PinholeIntrinsics k;
  k.fx = k.fy = focal_px;
  k.width = width;
  k.height = height;
  k.cx = (width - 1) / 2.0;
  k.cy = (height - 1) / 2.0;
  return k;
}

PinholeIntrinsics PinholeIntrinsics::FromFocalLength(double focal_mm, double pixel_pitch_um,
                                                     int width, int height) {
  return Centred(width, height, focal_mm * 1000.0 / pixel_pitch_um);
}

common::Status PinholeIntrinsics::Validate() const {
  if (!(fx > 0) || !(fy > 0) || !std::isfinite(fx) || !std::isfinite(fy)) {
    return common::InvalidArgument("focal lengths must be positive pixel counts");
  }
  if (width <= 0 || height <= 0) return common::InvalidArgument("image size must be positive");
  if (!std::isfinite(cx) || !std::isfinite(cy)) {
    return common::InvalidArgument("principal point must be finite");
  }
  if (!std::isfinite(k1) || !std::isfinite(k2)) {
    return common::InvalidArgument("distortion coefficients must be finite");
  }
  // The distortion must stay monotonic out to the image corner, or Ray() has no unique answer.
  const double xc = std::max(cx, width - 1 - cx) / fx, yc = std::max(cy, height - 1 - cy) / fy;
  const double r2max = xc * xc + yc * yc;
  for (int i = 1; i <= 32; ++i) {
    const double r2 = r2max * i / 32.0;
    // d/dr [r (1 + k1 r^2 + k2 r^4)] = 1 + 3 k1 r^2 + 5 k2 r^4
    if (1 + 3 * k1 * r2 + 5 * k2 * r2 * r2 <= 0.05) {
      return common::InvalidArgument(
          "radial distortion folds back inside the image (k1, k2 too strong for this field of "
          "view)");
    }
  }
  return common::OkStatus();
}

std::optional<Eigen::Vector2d> PinholeIntrinsics::Project(const Eigen::Vector3d& x_cam) const {
  if (!(x_cam.z() > 0)) return std::nullopt;
  double x = x_cam.x() / x_cam.z(), y = x_cam.y() / x_cam.z();
  if (HasDistortion()) {
    const double r2 = x * x + y * y;
    // Past the radius where the model stops growing, points fold back into the image: they
    // are outside the lens's field. The slope 1 + 3 k1 s + 5 k2 s^2 (s = r^2) must stay
    // positive on [0, r2]; check r2 and the parabola's vertex.
    auto slope = [&](double s) { return 1 + 3 * k1 * s + 5 * k2 * s * s; };
    if (slope(r2) <= 0) return std::nullopt;
    if (k2 != 0) {
      const double vertex = -3 * k1 / (10 * k2);
      if (vertex > 0 && vertex < r2 && slope(vertex) <= 0) return std::nullopt;
    }
    const double s = 1 + k1 * r2 + k2 * r2 * r2;
    x *= s;
    y *= s;
  }
  return Eigen::Vector2d(fx * x + cx, fy * y + cy);
}

Eigen::Vector3d PinholeIntrinsics::Ray(const Eigen::Vector2d& pixel) const {
  const double xd = (pixel.x() - cx) / fx, yd = (pixel.y() - cy) / fy;
  double x = xd, y = yd;
  if (HasDistortion()) {
    // Newton on the radius: r_d = r (1 + k1 r^2 + k2 r^4); converges in a few steps while the
    // model is monotonic, which Validate() checks.
    const double rd = std::hypot(xd, yd);
    if (rd > 0) {
      double r = rd;
      for (int i = 0; i < 20; ++i) {
        const double r2 = r * r;
        const double f = r * (1 + k1 * r2 + k2 * r2 * r2) - rd;
        const double df = 1 + 3 * k1 * r2 + 5 * k2 * r2 * r2;
        const double step = f / df;
        r -= step;
        if (std::abs(step) < 1e-15) break;
      }
      x = xd * r / rd;
      y = yd * r / rd;
    }
  }
  return Eigen::Vector3d(x, y, 1.0).normalized();
}

double PinholeIntrinsics::HorizontalFov() const {
  return std::atan((cx + 0.5) / fx) + std::atan((width - 0.5 - cx) / fx);
}

CameraMount CameraMount::Downward(double tilt) {
  // Nadir: camera x = body y (right wing), camera y = -body x (image top to the nose),
  // camera z = body z (down). Tilting forward rotates the optical axis towards the nose about
  // the body y axis.
  Eigen::Matrix3d nadir;
  nadir << 0, -1, 0,  //
      1, 0, 0,        //
      0, 0, 1;
  CameraMount m;
  m.R_cam_body = Eigen::AngleAxisd(-tilt, Eigen::Vector3d::UnitY()).toRotationMatrix() * nadir;
  return m;
}

}  // namespace navmark::common
