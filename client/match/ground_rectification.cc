#include "client/match/ground_rectification.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "common/number_text.h"

namespace navmark::client::match {

std::optional<Eigen::Vector2d> GroundRectification::PixelToGrid(
    const Eigen::Vector2d& pixel) const {
  const Eigen::Vector3d ray = g_.R_world_cam.transpose() * g_.camera.Ray(pixel);
  if (ray.z() <= 1e-6) return std::nullopt;
  const Eigen::Vector3d p = g_.center + ray * ((plane_down_ - g_.center.z()) / ray.z());
  return Eigen::Vector2d((p.y() - east0_) / gsd_, (north0_ - p.x()) / gsd_);
}

std::optional<Eigen::Vector2d> GroundRectification::GridToPixel(const Eigen::Vector2d& uv) const {
  return g_.camera.Project(g_.R_world_cam * (GridToLocal(uv) - g_.center));
}

common::StatusOr<GroundRectification> GroundRectification::Create(const cv::Mat& grey,
                                                                  const FrameGeometry& geo,
                                                                  double plane_down,
                                                                  const RectificationOptions& o) {
  NAVMARK_ASSIGN_OR_RETURN(GroundRectification r, Plan(geo, plane_down, o));
  NAVMARK_RETURN_IF_ERROR(r.Resample(grey, cv::Rect(cv::Point(0, 0), r.size_)));
  return r;
}

common::StatusOr<GroundRectification> GroundRectification::Plan(const FrameGeometry& geo,
                                                                double plane_down,
                                                                const RectificationOptions& o) {
  const double agl = plane_down - geo.center.z();
  if (!(agl > 1)) {
    return common::InvalidArgument("the camera is not above the ground plane (height " +
                                   common::ExactText(agl) + " m)");
  }
  if (!(o.gsd_m > 0)) return common::InvalidArgument("the grid's pixel size must be > 0");
  GroundRectification r;
  r.g_ = geo;
  r.gsd_ = o.gsd_m;
  r.plane_down_ = plane_down;
  r.frame_gsd_ = agl / std::sqrt(geo.camera.fx * geo.camera.fy);
  // The ground the frame sees: its border's rays on the plane, no farther than the off-nadir
  // limit (a grazing ray would make the grid endless).
  const double reach = agl * std::tan(o.max_off_nadir_deg * M_PI / 180);
  const Eigen::Matrix3d R_cam_world = geo.R_world_cam.transpose();
  double n_lo = 1e300, n_hi = -1e300, e_lo = 1e300, e_hi = -1e300;
  const int w = geo.camera.width, h = geo.camera.height;
  for (int i = 0; i <= 16; ++i) {
    const double t = i / 16.0;
    for (const Eigen::Vector2d& px :
         {Eigen::Vector2d(t * (w - 1), 0), Eigen::Vector2d(t * (w - 1), h - 1),
          Eigen::Vector2d(0, t * (h - 1)), Eigen::Vector2d(w - 1, t * (h - 1))}) {
      const Eigen::Vector3d ray = R_cam_world * geo.camera.Ray(px);
      Eigen::Vector2d ne;
      if (ray.z() > 1e-6) {
        ne = ray.head<2>() * (agl / ray.z());
        if (ne.norm() > reach) ne *= reach / ne.norm();
      } else {
        ne = ray.head<2>().normalized() * reach;
      }
      n_lo = std::min(n_lo, ne.x()), n_hi = std::max(n_hi, ne.x());
      e_lo = std::min(e_lo, ne.y()), e_hi = std::max(e_hi, ne.y());
    }
  }
  const int gw = std::clamp(int(std::ceil((e_hi - e_lo) / o.gsd_m)) + 1, 1, o.max_side_px);
  const int gh = std::clamp(int(std::ceil((n_hi - n_lo) / o.gsd_m)) + 1, 1, o.max_side_px);
  const Eigen::Vector2d mid((n_lo + n_hi) / 2, (e_lo + e_hi) / 2);
  r.north0_ = geo.center.x() + mid.x() + (gh - 1) / 2.0 * o.gsd_m;
  r.east0_ = geo.center.y() + mid.y() - (gw - 1) / 2.0 * o.gsd_m;

  r.size_ = cv::Size(gw, gh);
  return r;
}

common::Status GroundRectification::Resample(const cv::Mat& grey, cv::Rect roi) {
  if (grey.empty() || grey.type() != CV_8UC1) {
    return common::InvalidArgument("ground rectification needs an 8-bit grey frame");
  }
  roi_ = roi & cv::Rect(cv::Point(0, 0), size_);
  const FrameGeometry& geo = g_;
  const int gw = roi_.width, gh = roi_.height;
  if (gw <= 0 || gh <= 0) {
    image_ = valid_ = cv::Mat();
    return common::OkStatus();
  }
  // A frame much finer than the grid is first halved (anti-aliasing), as often as it takes.
  cv::Mat src = grey;
  double scale = 1;
  while (frame_gsd_ * scale * 2 <= gsd_ * 1.01 && src.cols > 64 && src.rows > 64) {
    cv::Mat half;
    cv::pyrDown(src, half);
    src = half;
    scale *= 2;
  }
  // Grid -> frame pixels: a homography onto normalised coordinates, then the lens.
  cv::Mat mapx(gh, gw, CV_32F), mapy(gh, gw, CV_32F);
  const Eigen::Vector3d a = geo.R_world_cam * Eigen::Vector3d(0, gsd_, 0);   // per u
  const Eigen::Vector3d b = geo.R_world_cam * Eigen::Vector3d(-gsd_, 0, 0);  // per v
  // The ROI's top-left grid pixel.
  const Eigen::Vector3d c =
      geo.R_world_cam * (GridToLocal(Eigen::Vector2d(roi_.x, roi_.y)) - geo.center);
  const common::PinholeIntrinsics& k = geo.camera;
  for (int v = 0; v < gh; ++v) {
    float* mx = mapx.ptr<float>(v);
    float* my = mapy.ptr<float>(v);
    for (int u = 0; u < gw; ++u) {
      const Eigen::Vector3d x = c + a * u + b * v;
      if (x.z() <= 1e-6) {
        mx[u] = my[u] = -1e6f;
        continue;
      }
      double xn = x.x() / x.z(), yn = x.y() / x.z();
      if (k.HasDistortion()) {
        const double r2 = xn * xn + yn * yn;
        const double d = 1 + k.k1 * r2 + k.k2 * r2 * r2;
        xn *= d, yn *= d;
      }
      mx[u] = float((k.fx * xn + k.cx + 0.5) / scale - 0.5);
      my[u] = float((k.fy * yn + k.cy + 0.5) / scale - 0.5);
    }
  }
  cv::remap(src, image_, mapx, mapy, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  const float xmax = float(src.cols - 1), ymax = float(src.rows - 1);
  valid_ = (mapx >= 0) & (mapx <= xmax) & (mapy >= 0) & (mapy <= ymax);
  return common::OkStatus();
}

}  // namespace navmark::client::match
