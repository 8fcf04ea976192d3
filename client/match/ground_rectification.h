// A frame resampled onto the ground, north up, at a map's pixel size: the first step of the
// Mars 2020 Lander Vision System (Johnson et al., AIAA SciTech 2022), which projects each
// descent image onto the ground with the onboard attitude and altitude before it correlates it
// with map templates. Rectified, a banked or tilted frame looks like the orthoimage the
// templates were cut from, so correlation needs neither rotation nor scale invariance.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>

#include "common/camera.h"
#include "common/status.h"

namespace navmark::client::match {

// The camera of a frame in a local NED frame: x_cam = R_world_cam (x - center).
struct FrameGeometry {
  common::PinholeIntrinsics camera;
  Eigen::Matrix3d R_world_cam = Eigen::Matrix3d::Identity();
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
};

struct RectificationOptions {
  double gsd_m = 4;               // grid pixel size
  double max_off_nadir_deg = 60;  // ground farther out than this from nadir is not resampled
  int max_side_px = 1500;         // the grid is clipped to this many pixels per side
};

// Grid pixel (u, v) (centres at integers) is the ground point north = north0 - v gsd,
// east = east0 + u gsd on the plane down = plane_down of the local frame.
class GroundRectification {
 public:
  // The grid over the ground the frame sees, on the plane `plane_down` metres below the
  // frame's origin (NED down), not yet resampled.
  static common::StatusOr<GroundRectification> Plan(const FrameGeometry& geometry,
                                                    double plane_down,
                                                    const RectificationOptions& options);
  // Plan, then Resample the whole grid from the 8-bit frame `grey`.
  static common::StatusOr<GroundRectification> Create(const cv::Mat& grey,
                                                      const FrameGeometry& geometry,
                                                      double plane_down,
                                                      const RectificationOptions& options);
  // Resamples the part `roi` of the grid (clipped to it) from the 8-bit frame `grey`.
  common::Status Resample(const cv::Mat& grey, cv::Rect roi);

  cv::Size size() const { return size_; }          // of the whole grid
  cv::Rect roi() const { return roi_; }            // the part resampled
  const cv::Mat& image() const { return image_; }  // CV_8U, roi() of the grid
  const cv::Mat& valid() const { return valid_; }  // CV_8U, 255 where the frame saw the ground
  double gsd_m() const { return gsd_; }
  double frame_gsd_m() const { return frame_gsd_; }  // the frame's own pixel size at nadir

  Eigen::Vector3d GridToLocal(const Eigen::Vector2d& uv) const {
    return {north0_ - uv.y() * gsd_, east0_ + uv.x() * gsd_, plane_down_};
  }
  // Where a frame pixel's ray meets the plane, in grid pixels; empty above the horizon.
  std::optional<Eigen::Vector2d> PixelToGrid(const Eigen::Vector2d& pixel) const;
  // The frame pixel that sees grid point `uv`; empty behind the camera.
  std::optional<Eigen::Vector2d> GridToPixel(const Eigen::Vector2d& uv) const;

 private:
  FrameGeometry g_;
  double gsd_ = 0, frame_gsd_ = 0, plane_down_ = 0, north0_ = 0, east0_ = 0;
  cv::Size size_;
  cv::Rect roi_;
  cv::Mat image_, valid_;
};

}  // namespace navmark::client::match
