#include "client/search/histogram_filter.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgproc.hpp>

namespace navmark::client::search {

HistogramFilter::HistogramFilter(const SearchGrid& grid)
    : grid_(grid), p_(size_t(grid.size()), 1.0 / grid.size()) {}

void HistogramFilter::Normalise() {
  const double s = std::accumulate(p_.begin(), p_.end(), 0.0);
  if (s > 0 && std::isfinite(s)) {
    for (double& v : p_) v /= s;
  } else {
    std::fill(p_.begin(), p_.end(), 1.0 / p_.size());  // total loss of mass: start over
  }
}

common::Status HistogramFilter::Predict(double dn, double de, double vn, double ve,
                                        double entering) {
  if (!std::isfinite(dn) || !std::isfinite(de) || !(vn >= 0) || !(ve >= 0) || !std::isfinite(vn) ||
      !std::isfinite(ve) || !(entering >= 0)) {
    return common::InvalidArgument("INS delta and its variances must be finite (variances >= 0)");
  }
  const int rows = grid_.rows(), cols = grid_.cols();
  // Rows count southwards, columns eastwards: a move north is a negative row shift. The
  // shifted grid is interpolated bilinearly at the original cell centres (§4.3.4), with exact
  // weights: OpenCV's warpAffine quantises sub-pixel shifts to 1/32 of a cell, so the INS
  // delta of one frame (often 1/50 of a cell) would never move the posterior at all.
  const double sx = de / grid_.cell_m(), sy = -dn / grid_.cell_m();
  const double fill = entering / p_.size();
  cv::Mat moved(rows, cols, CV_64F);
  const auto at = [&](int r, int c) {
    return r < 0 || r >= rows || c < 0 || c >= cols ? fill
                                                    : p_[size_t(r) * size_t(cols) + size_t(c)];
  };
  const double fx = std::floor(sx), fy = std::floor(sy);
  const double ax = sx - fx, ay = sy - fy;  // fractional parts in [0, 1)
  const int ix = int(fx), iy = int(fy);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      // The value at (r, c) comes from (r - sy, c - sx).
      const int r0 = r - iy - 1, c0 = c - ix - 1;
      moved.at<double>(r, c) = (1 - ay) * ((1 - ax) * at(r0 + 1, c0 + 1) + ax * at(r0 + 1, c0)) +
                               ay * ((1 - ax) * at(r0, c0 + 1) + ax * at(r0, c0));
    }
  }
  const double sn = std::sqrt(vn) / grid_.cell_m(), se = std::sqrt(ve) / grid_.cell_m();
  if (sn > 0.05 || se > 0.05) {
    // Kernel to 4 sigma; the border reflects so blurring alone does not leak mass.
    const int kx = 2 * int(std::ceil(4 * std::max(se, 0.05))) + 1;
    const int ky = 2 * int(std::ceil(4 * std::max(sn, 0.05))) + 1;
    cv::GaussianBlur(moved, moved, {kx, ky}, std::max(se, 1e-3), std::max(sn, 1e-3),
                     cv::BORDER_REFLECT);
  }
  std::copy(moved.begin<double>(), moved.end<double>(), p_.begin());
  Normalise();
  return common::OkStatus();
}

common::Status HistogramFilter::Update(const std::vector<double>& likelihood, double floor) {
  if (likelihood.size() != p_.size()) {
    return common::InvalidArgument("likelihood has " + std::to_string(likelihood.size()) +
                                   " cells, the grid " + std::to_string(p_.size()));
  }
  if (!(floor > 0) || !std::isfinite(floor)) {
    return common::InvalidArgument("likelihood floor must be a positive number");
  }
  for (double l : likelihood) {
    if (!(l >= 0) || !std::isfinite(l)) {
      return common::InvalidArgument("likelihood values must be finite and >= 0");
    }
  }
  for (size_t i = 0; i < p_.size(); ++i) p_[i] *= std::max(likelihood[i], floor);
  Normalise();
  return common::OkStatus();
}

int HistogramFilter::Peak() const {
  return int(std::max_element(p_.begin(), p_.end()) - p_.begin());
}

}  // namespace navmark::client::search
