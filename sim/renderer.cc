#include "sim/renderer.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <opencv2/core/utility.hpp>

namespace navmark::sim {
namespace {

constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();

bool Finite(const Eigen::Vector2d& p) { return std::isfinite(p.x()) && std::isfinite(p.y()); }

double CellScale(const Eigen::Vector2d& p00, const Eigen::Vector2d& p10, const Eigen::Vector2d& p01,
                 const Eigen::Vector2d& p11, int size) {
  // Orthoimage pixels per camera pixel along the longer cell edge: the footprint the pyramid
  // level is chosen for (the longer axis, so an oblique view blurs rather than aliases).
  double m = 0;
  if (Finite(p00) && Finite(p10)) m = std::max(m, (p10 - p00).norm());
  if (Finite(p01) && Finite(p11)) m = std::max(m, (p11 - p01).norm());
  if (Finite(p00) && Finite(p01)) m = std::max(m, (p01 - p00).norm());
  if (Finite(p10) && Finite(p11)) m = std::max(m, (p11 - p10).norm());
  return m > 0 ? m / size : 0;
}

}  // namespace

Renderer::Renderer(const Orthoimage& ortho, const Terrain& terrain,
                   common::PinholeIntrinsics camera, RenderOptions options)
    : ortho_(ortho), terrain_(terrain), camera_(camera), options_(options) {
  int s = 1;
  while (s < options_.grid_step) s <<= 1;
  options_.grid_step = std::max(2, s);
}

std::optional<common::Geodetic> Renderer::GroundPoint(const common::CameraPose& pose,
                                                      const Eigen::Vector2d& pixel) const {
  const Eigen::Vector3d dir = pose.R_cam_ecef * camera_.Ray(pixel);
  return terrain_.Intersect(pose.center_ecef, dir);
}

Eigen::Vector2d Renderer::OrthoPixel(const common::CameraPose& pose,
                                     const Eigen::Vector2d& pixel) const {
  const auto g = GroundPoint(pose, pixel);
  if (!g) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan};
  }
  return ortho_.PixelOf(common::RadToDeg(g->lat), common::RadToDeg(g->lon));
}

void Renderer::Fill(const common::CameraPose& pose, cv::Mat& out, int x0, int y0, int size,
                    const Eigen::Vector2d& p00, const Eigen::Vector2d& p10,
                    const Eigen::Vector2d& p01, const Eigen::Vector2d& p11, double scale,
                    int64_t* rays) const {
  if (x0 >= out.cols || y0 >= out.rows) return;
  const int x1 = std::min(x0 + size, out.cols), y1 = std::min(y0 + size, out.rows);
  const bool all = Finite(p00) && Finite(p10) && Finite(p01) && Finite(p11);
  const bool none = !Finite(p00) && !Finite(p10) && !Finite(p01) && !Finite(p11);
  const double cell_scale = CellScale(p00, p10, p01, p11, size);
  if (cell_scale > 0) scale = cell_scale;
  const MipImage& img = ortho_.image();
  if (size <= 2) {
    // Leaf: every pixel exactly.
    for (int y = y0; y < y1; ++y) {
      float* row = out.ptr<float>(y);
      for (int x = x0; x < x1; ++x) {
        const Eigen::Vector2d p = OrthoPixel(pose, {double(x), double(y)});
        ++*rays;
        row[x] = Finite(p) ? img.Sample(p.x(), p.y(), scale) : kNaNf;
      }
    }
    return;
  }
  const int h = size / 2;
  const Eigen::Vector2d pc = OrthoPixel(pose, {double(x0 + h), double(y0 + h)});
  ++*rays;
  if (all && Finite(pc)) {
    const Eigen::Vector2d interp = 0.25 * (p00 + p10 + p01 + p11);
    const double tol = options_.tolerance_px * std::max(1.0, scale);
    if ((interp - pc).norm() <= tol) {
      const double inv = 1.0 / size;
      for (int y = y0; y < y1; ++y) {
        float* row = out.ptr<float>(y);
        const double fy = (y - y0) * inv;
        const Eigen::Vector2d left = p00 + fy * (p01 - p00);
        const Eigen::Vector2d right = p10 + fy * (p11 - p10);
        const Eigen::Vector2d step = (right - left) * inv;
        Eigen::Vector2d p = left;
        for (int x = x0; x < x1; ++x, p += step) row[x] = img.Sample(p.x(), p.y(), scale);
      }
      return;
    }
  } else if (none && !Finite(pc)) {
    for (int y = y0; y < y1; ++y) std::fill(out.ptr<float>(y) + x0, out.ptr<float>(y) + x1, kNaNf);
    return;
  }
  const Eigen::Vector2d pt = OrthoPixel(pose, {double(x0 + h), double(y0)});
  const Eigen::Vector2d pb = OrthoPixel(pose, {double(x0 + h), double(y0 + size)});
  const Eigen::Vector2d pl = OrthoPixel(pose, {double(x0), double(y0 + h)});
  const Eigen::Vector2d pr = OrthoPixel(pose, {double(x0 + size), double(y0 + h)});
  *rays += 4;
  Fill(pose, out, x0, y0, h, p00, pt, pl, pc, scale, rays);
  Fill(pose, out, x0 + h, y0, h, pt, p10, pc, pr, scale, rays);
  Fill(pose, out, x0, y0 + h, h, pl, pc, p01, pb, scale, rays);
  Fill(pose, out, x0 + h, y0 + h, h, pc, pr, pb, p11, scale, rays);
}

cv::Mat Renderer::Render(const common::CameraPose& pose, RenderStats* stats) const {
  const int s = options_.grid_step;
  const int W = camera_.width, H = camera_.height;
  const int cells_x = (W + s - 1) / s, cells_y = (H + s - 1) / s;
  // Cell (i, j) covers pixels [i s, (i + 1) s) and has nodes at its four corners; nodes of the
  // last row and column may lie past the image edge (they are just rays).
  const int nx = cells_x + 1, ny = cells_y + 1;
  std::vector<Eigen::Vector2d> nodes(size_t(nx) * ny);
  std::atomic<int64_t> rays{0};
  cv::parallel_for_(cv::Range(0, ny), [&](const cv::Range& r) {
    for (int j = r.start; j < r.end; ++j) {
      for (int i = 0; i < nx; ++i) {
        nodes[size_t(j) * nx + i] = OrthoPixel(pose, {double(i * s), double(j * s)});
      }
    }
    rays += int64_t(r.end - r.start) * nx;
  });
  cv::Mat out(H, W, CV_32F);
  cv::parallel_for_(cv::Range(0, cells_y), [&](const cv::Range& r) {
    int64_t local = 0;
    for (int j = r.start; j < r.end; ++j) {
      for (int i = 0; i < cells_x; ++i) {
        const int i1 = i + 1, j1 = j + 1;
        Fill(pose, out, i * s, j * s, s, nodes[size_t(j) * nx + i], nodes[size_t(j) * nx + i1],
             nodes[size_t(j1) * nx + i], nodes[size_t(j1) * nx + i1], 1.0, &local);
      }
    }
    rays += local;
  });
  if (stats) {
    stats->rays = rays;
    int64_t seen = 0;
    for (int y = 0; y < H; ++y) {
      const float* row = out.ptr<float>(y);
      for (int x = 0; x < W; ++x) seen += !std::isnan(row[x]);
    }
    stats->coverage = double(seen) / (double(W) * H);
  }
  return out;
}

cv::Mat ToGrey8(const cv::Mat& rendered, uint8_t fill) {
  cv::Mat out(rendered.size(), CV_8U);
  for (int y = 0; y < rendered.rows; ++y) {
    const float* in = rendered.ptr<float>(y);
    uint8_t* o = out.ptr<uint8_t>(y);
    for (int x = 0; x < rendered.cols; ++x) {
      o[x] = std::isnan(in[x]) ? fill : cv::saturate_cast<uint8_t>(in[x]);
    }
  }
  return out;
}

}  // namespace navmark::sim
