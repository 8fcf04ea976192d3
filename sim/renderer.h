// Renders the frame a camera takes of an orthoimage draped on terrain (§2.4.2-2.4.3): each
// pixel's ray (eq. 49-50) is cast onto the terrain (eq. 52-54, generalised to a DEM) and the
// orthoimage is sampled there, with a pyramid level matched to the pixel's ground footprint so
// a camera coarser than the image does not alias.
//
// Rays are cast exactly on a grid of nodes every `grid_step` pixels. Inside a cell the
// orthoimage position is interpolated bilinearly when the exact position at the cell centre
// agrees to `tolerance_px`; otherwise the cell is split, down to single pixels (edges of the
// terrain or image, steep relief). Only the centre is checked, so a cell can hide a larger
// error elsewhere: bench_render measures the grey-level difference against casting every
// pixel's ray (mean 0.01-0.1 grey levels on a plane and on the Olinda DEM).
#pragma once

#include <opencv2/core.hpp>
#include <optional>

#include "common/camera.h"
#include "common/camera_pose.h"
#include "sim/orthoimage.h"
#include "sim/terrain.h"

namespace navmark::sim {

struct RenderOptions {
  int grid_step = 16;          // power of two
  double tolerance_px = 0.05;  // in orthoimage pixels, or camera pixels if those are coarser
};

struct RenderStats {
  double coverage = 0;  // fraction of pixels that see the orthoimage
  int64_t rays = 0;     // exact rays cast
};

class Renderer {
 public:
  Renderer(const Orthoimage& ortho, const Terrain& terrain, common::PinholeIntrinsics camera,
           RenderOptions options = {});

  // CV_32F image of grey values 0-255; NaN where the pixel sees no orthoimage data.
  cv::Mat Render(const common::CameraPose& pose, RenderStats* stats = nullptr) const;

  // The exact ground point a pixel sees, or nullopt.
  std::optional<common::Geodetic> GroundPoint(const common::CameraPose& pose,
                                              const Eigen::Vector2d& pixel) const;
  // Its orthoimage pixel coordinates (NaN when none).
  Eigen::Vector2d OrthoPixel(const common::CameraPose& pose, const Eigen::Vector2d& pixel) const;

  const common::PinholeIntrinsics& camera() const { return camera_; }

 private:
  void Fill(const common::CameraPose& pose, cv::Mat& out, int x0, int y0, int size,
            const Eigen::Vector2d& p00, const Eigen::Vector2d& p10, const Eigen::Vector2d& p01,
            const Eigen::Vector2d& p11, double scale, int64_t* rays) const;
  const Orthoimage& ortho_;
  const Terrain& terrain_;
  common::PinholeIntrinsics camera_;
  RenderOptions options_;
};

// Converts a rendered CV_32F frame to 8 bits, NaN as `fill`.
cv::Mat ToGrey8(const cv::Mat& rendered, uint8_t fill = 0);

}  // namespace navmark::sim
