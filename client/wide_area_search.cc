#include "client/wide_area_search.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <numeric>

namespace navmark::client {

SearchReference BuildSearchReference(const SearchGrid& grid,
                                     const std::vector<const v1::LandmarkColumns*>& tiles,
                                     int64_t k, double min_scale, double max_scale) {
  SearchReference ref;
  const int64_t per_cell = std::max<int64_t>(1, k / std::max(1, grid.size()));
  for (int c = 0; c < grid.size() && c < int(tiles.size()); ++c) {
    const v1::LandmarkColumns* t = tiles[c];
    if (!t || t->id_size() == 0) continue;
    if (ref.descriptor_bytes == 0) ref.descriptor_bytes = int(t->descriptor_bytes());
    if (int(t->descriptor_bytes()) != ref.descriptor_bytes) continue;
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
      ref.descriptors.insert(ref.descriptors.end(),
                             t->descriptors().begin() + size_t(i) * ref.descriptor_bytes,
                             t->descriptors().begin() + size_t(i + 1) * ref.descriptor_bytes);
    }
  }
  return ref;
}

WideAreaSearch::WideAreaSearch(const SearchGrid& grid, SearchReference reference,
                               SearchOptions options)
    : filter_(grid), ref_(std::move(reference)), o_(options) {}

SearchStep WideAreaSearch::Step(const uint8_t* queries, size_t n, double dn, double de, double vn,
                                double ve) {
  SearchStep s;
  (void)filter_.Predict(dn, de, vn, ve);
  const auto t0 = std::chrono::steady_clock::now();
  const auto nn =
      ExactTwoNearest(queries, n, ref_.descriptors.data(), ref_.size(), ref_.descriptor_bytes);
  std::vector<double> l = ObservationLikelihood(nn, ref_.cell, filter_.grid().size());
  s.likelihood_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  double sum = 0;
  for (double v : l) {
    sum += v;
    s.votes += v > 0;
  }
  const double mean = sum / std::max<size_t>(1, l.size());
  if (sum > 0) (void)filter_.Update(l, std::max(1e-12, o_.floor_fraction * mean));
  s.peak = filter_.Peak();
  s.peak_mass = filter_.PeakMass();
  // Stability: the same cell or a neighbour of the previous peak.
  const int cols = filter_.grid().cols();
  const bool near = last_peak_ >= 0 && std::abs(s.peak % cols - last_peak_ % cols) <= 1 &&
                    std::abs(s.peak / cols - last_peak_ / cols) <= 1;
  stable_ = near ? stable_ + 1 : 1;
  last_peak_ = s.peak;
  s.confident = s.peak_mass >= o_.confident_mass && stable_ >= o_.stable_frames;
  return s;
}

}  // namespace navmark::client
