#include "client/search/wide_area_search.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numeric>
#include <opencv2/calib3d.hpp>

#include "common/stopwatch.h"

namespace navmark::client::search {
namespace {

constexpr double kEarthRadius = 6378137.0;
constexpr double kDeg = M_PI / 180;

struct CheckResult {
  int inliers = 0;
  double lat = 0, lon = 0;
};

// The geometric check of one candidate: RANSAC a 2-D similarity from the voting landmarks'
// ground positions (east, south metres about the cell centre: image-like axes, so a nadir
// view is a rotation, not a reflection) to their keypoints' pixels.
CheckResult Check(const std::vector<cv::Point2f>& ground, const std::vector<cv::Point2f>& px,
                  double lat0, double lon0, const SearchOptions& o, int width, int height) {
  CheckResult r;
  if (int(ground.size()) < o.check_min_inliers) return r;
  std::vector<uchar> in;
  const cv::Mat a =
      cv::estimateAffinePartial2D(ground, px, in, cv::RANSAC, o.check_threshold_px, 500, 0.99, 10);
  if (a.empty()) return r;
  const double s = std::hypot(a.at<double>(0, 0), a.at<double>(1, 0));  // px per metre
  if (!(s > 0)) return r;
  if (o.nominal_gsd_m > 0 && std::abs(1 / s / o.nominal_gsd_m - 1) > 0.35) return r;
  r.inliers = int(std::count(in.begin(), in.end(), uchar(1)));
  // Ground under the image centre: invert px = s R g + t.
  const cv::Matx22d m(a.at<double>(0, 0), a.at<double>(0, 1), a.at<double>(1, 0),
                      a.at<double>(1, 1));
  const cv::Vec2d c((width - 1) / 2.0 - a.at<double>(0, 2),
                    (height - 1) / 2.0 - a.at<double>(1, 2));
  const cv::Vec2d g = m.inv() * c;
  r.lat = lat0 - g[1] / kEarthRadius / kDeg;
  r.lon = lon0 + g[0] / (kEarthRadius * std::cos(lat0 * kDeg)) / kDeg;
  return r;
}

}  // namespace

SearchReference BuildSearchReference(const SearchGrid& grid,
                                     const std::vector<const v1::LandmarkColumns*>& tiles,
                                     int64_t k, double min_scale, double max_scale) {
  SearchReference ref;
  const int64_t per_cell = std::max<int64_t>(1, k / std::max(1, grid.size()));
  for (int c = 0; c < grid.size() && c < int(tiles.size()); ++c) {
    const v1::LandmarkColumns* t = tiles[c];
    if (!t || t->id_size() == 0) continue;
    const int padded = features::PaddedDescriptorBytes(int(t->descriptor_bytes()));
    if (ref.descriptor_bytes == 0) ref.descriptor_bytes = padded;
    if (padded != ref.descriptor_bytes) continue;
    std::vector<int> idx;
    for (int i = 0; i < t->id_size(); ++i) {
      const double s = t->abs_scale_m(i);
      if (s < min_scale || (max_scale > 0 && s > max_scale)) continue;
      idx.push_back(i);
    }
    const size_t keep = size_t(std::min<int64_t>(per_cell, int64_t(idx.size())));
    std::partial_sort(idx.begin(), idx.begin() + keep, idx.end(), [&](int a, int b) {
      const uint8_t ra = uint8_t(t->navrank()[a]), rb = uint8_t(t->navrank()[b]);
      return ra != rb ? ra > rb : t->response(a) > t->response(b);
    });
    for (size_t n = 0; n < keep; ++n) {
      const int i = idx[n];
      ref.cell.push_back(c);
      ref.id.push_back(t->id(i));
      ref.lat_deg.push_back(t->lat_deg(i));
      ref.lon_deg.push_back(t->lon_deg(i));
      features::AppendPadded(reinterpret_cast<const uint8_t*>(t->descriptors().data()) +
                                 size_t(i) * t->descriptor_bytes(),
                             1, int(t->descriptor_bytes()), &ref.descriptors);
    }
  }
  return ref;
}

WideAreaSearch::WideAreaSearch(const SearchGrid& grid, SearchReference reference,
                               SearchOptions options)
    : filter_(grid), ref_(std::move(reference)), o_(options) {}

common::StatusOr<std::unique_ptr<WideAreaSearch>> WideAreaSearch::Create(const SearchGrid& grid,
                                                                         SearchReference reference,
                                                                         SearchOptions options) {
  if (reference.size() == 0) {
    return common::FailedPrecondition("wide-area search: the reference set is empty");
  }
  if (options.nprobe < 1) return common::InvalidArgument("wide-area search: nprobe must be >= 1");
  std::unique_ptr<WideAreaSearch> s(new WideAreaSearch(grid, std::move(reference), options));
  if (options.index == SearchIndex::kIvf) {
    const common::Stopwatch t0;
    auto built = BinaryIvfIndex::Build(s->ref_.descriptors.data(), s->ref_.size(),
                                       s->ref_.descriptor_bytes, options.ivf);
    if (!built.ok()) return built.status();
    s->ivf_ = std::make_unique<BinaryIvfIndex>(std::move(*built));
    s->build_ms_ = t0.Ms();
    // The index holds its own (clustered) copy of the codes.
    s->ref_.descriptors.clear();
    s->ref_.descriptors.shrink_to_fit();
  }
  return s;
}

void WideAreaSearch::Reset() {
  filter_ = HistogramFilter(filter_.grid());
  last_peak_ = last_checked_ = -1;
  stable_ = 0;
}

bool WideAreaSearch::Near(int a, int b) const {
  const int cols = filter_.grid().cols();
  return a >= 0 && b >= 0 && std::abs(a % cols - b % cols) <= 1 &&
         std::abs(a / cols - b / cols) <= 1;
}

SearchStep WideAreaSearch::Step(const uint8_t* queries, size_t n, double dn, double de, double vn,
                                double ve, const float* xy, int width, int height) {
  SearchStep s;
  (void)filter_.Predict(dn, de, vn, ve);
  const common::Stopwatch t0;
  const auto nn = ivf_ ? ivf_->Search(queries, n, o_.nprobe)
                       : match::ExactTwoNearest(queries, n, ref_.descriptors.data(), ref_.size(),
                                                ref_.descriptor_bytes);
  std::vector<double> l = ObservationLikelihood(nn, ref_.cell, filter_.grid().size());
  s.likelihood_ms = t0.Ms();
  double sum = 0;
  for (double v : l) {
    sum += v;
    s.votes += v > 0;
  }
  const double mean = sum / std::max<size_t>(1, l.size());
  if (sum > 0) (void)filter_.Update(l, std::max(1e-12, o_.floor_fraction * mean));
  const bool checking = o_.check && xy;
  if (checking) {
    // The geometric check of the best few candidates (distinct neighbourhoods).
    const common::Stopwatch t1;
    const std::vector<double>& post = filter_.posterior();
    std::vector<int> order(post.size());
    std::iota(order.begin(), order.end(), 0);
    const size_t top = std::min<size_t>(order.size(), size_t(8 * std::max(1, o_.check_cells)));
    std::partial_sort(order.begin(), order.begin() + ptrdiff_t(top), order.end(),
                      [&](int a, int b) { return post[size_t(a)] > post[size_t(b)]; });
    std::vector<int> candidates;
    for (size_t i = 0; i < top && int(candidates.size()) < o_.check_cells; ++i) {
      if (std::none_of(candidates.begin(), candidates.end(),
                       [&](int c) { return Near(c, order[i]); })) {
        candidates.push_back(order[i]);
      }
    }
    for (int c : candidates) {
      const auto b = filter_.grid().Bounds(c);
      const double lat0 = (b.min_lat + b.max_lat) / 2, lon0 = (b.min_lon + b.max_lon) / 2;
      const double mx = kEarthRadius * std::cos(lat0 * kDeg) * kDeg, my = kEarthRadius * kDeg;
      std::vector<cv::Point2f> ground, px;
      for (size_t i = 0; i < nn.size(); ++i) {
        const match::TwoNearest& m = nn[i];
        if (m.first < 0 || m.second < 0 || double(m.d0) >= o_.check_ratio * double(m.d1)) continue;
        if (!Near(ref_.cell[size_t(m.first)], c)) continue;
        ground.emplace_back(float((ref_.lon_deg[size_t(m.first)] - lon0) * mx),
                            float(-(ref_.lat_deg[size_t(m.first)] - lat0) * my));
        px.emplace_back(xy[2 * i], xy[2 * i + 1]);
      }
      const CheckResult r = Check(ground, px, lat0, lon0, o_, width, height);
      if (r.inliers >= o_.check_min_inliers && r.inliers > s.check_inliers) {
        s.check_inliers = r.inliers;
        s.centre_lat_deg = r.lat;
        s.centre_lon_deg = r.lon;
        s.checked_cell = filter_.grid().CellOf(r.lat, r.lon);
        if (s.checked_cell < 0) s.checked_cell = c;
      }
    }
    // A passed check says which cell the image centre lies in, to a few tens of metres: that
    // evidence enters the posterior too (a likelihood ratio of `inliers`, capped), so that the
    // peak crosses a cell boundary with the aircraft instead of lagging while the footprint's
    // votes are split between the two cells.
    if (s.checked_cell >= 0 && o_.check_feeds_posterior) {
      std::vector<double> geo(size_t(filter_.grid().size()), 1.0);
      geo[size_t(s.checked_cell)] = std::min(o_.check_max_ratio, double(s.check_inliers));
      (void)filter_.Update(geo, 1.0);
    }
    s.check_ms = t1.Ms();
  }
  s.peak = filter_.Peak();
  s.peak_mass = filter_.PeakMass();
  // Stability: the same cell or a neighbour of the previous peak.
  stable_ = Near(s.peak, last_peak_) ? stable_ + 1 : 1;
  last_peak_ = s.peak;
  const bool plain = s.peak_mass >= o_.confident_mass && stable_ >= o_.stable_frames;
  if (!checking) {
    s.confident = plain;
    s.handover_cell = s.peak;
    return s;
  }
  if (s.checked_cell >= 0) {
    s.confident = Near(s.checked_cell, last_checked_) || (plain && Near(s.checked_cell, s.peak));
    s.handover_cell = s.checked_cell;
  }
  last_checked_ = s.checked_cell;
  return s;
}

}  // namespace navmark::client::search
