// Wide-area search (dissertation ch. IV): where over a search extent of thousands of km^2 is
// the camera looking? The reference set holds j = k / n landmarks per grid cell, the best by
// NavRank within the camera's scale window (§4.2); each frame's strongest keypoints find
// their two nearest references; eq. 83's weights are binned into the cells of the nearest
// (eq. 84); the histogram filter carries the posterior along the INS delta and multiplies it
// by that likelihood (eq. 82).
//
// Beyond the seed, each switchable:
//  * the 2-NN search runs on an inverted-file index (client/search/binary_ivf.h) instead of exact
//    search: ~100x faster for k = 1 M at a stated recall (bench/bench_search_index);
//  * a geometric check of the top cells: the matches that voted for a candidate cell (and its
//    8 neighbours) must agree on one 2-D similarity from ground to image (RANSAC), at the
//    camera's nominal scale. Random votes do not; a real view does. A passed check also tells
//    the cell under the image centre, which enters the posterior as a likelihood ratio.
//
// Handover rule, plain: a peak is confident when its cell holds at least `confident_mass` of
// the posterior and has been the peak, or next to the previous peak, for `stable_frames`
// frames in a row. With the geometric check: a candidate is confident when it passes the check
// in two consecutive frames at the same or a neighbouring cell, or passes it while the plain
// rule holds; fine tracking then starts at the position the similarity puts under the image
// centre. When tracking is lost, the search resumes from the current posterior.
#pragma once

#include <memory>
#include <vector>

#include "client/match/hamming_knn.h"
#include "client/search/binary_ivf.h"
#include "client/search/histogram_filter.h"
#include "client/search/likelihood.h"
#include "client/search/search_grid.h"
#include "navmark/v1/tiles.pb.h"

namespace navmark::client::search {

struct SearchReference {
  std::vector<int32_t> cell;  // grid cell of each reference landmark
  std::vector<int64_t> id;
  std::vector<double> lat_deg, lon_deg;
  int descriptor_bytes = 0;  // padded to whole 64-bit words (PaddedDescriptorBytes)
  std::vector<uint8_t> descriptors;
  size_t size() const { return cell.size(); }
};

// The reference set from the landmarks of the grid's cells (`tiles[c]`: cell c's tile at the
// grid's zoom, or null): the j = k / n best by NavRank per cell whose absolute scale lies in
// [min_scale_m, max_scale_m] (max 0: no upper bound).
SearchReference BuildSearchReference(const SearchGrid& grid,
                                     const std::vector<const v1::LandmarkColumns*>& tiles,
                                     int64_t k, double min_scale_m, double max_scale_m);

enum class SearchIndex { kExact, kIvf };

struct SearchOptions {
  double floor_fraction = 0.05;  // empty cells' likelihood, as a fraction of the mean
  double confident_mass = 0.5;
  int stable_frames = 3;
  SearchIndex index = SearchIndex::kIvf;
  int nprobe = 16;  // lists probed per query (bench_search_index: recall 0.92 at k = 1 M)
  BinaryIvfOptions ivf;
  // The geometric check (needs the queries' pixel positions in Step).
  bool check = true;
  int check_cells = 3;            // candidates checked per frame, best posterior first
  int check_min_inliers = 12;     // matches that must agree on the similarity
  double check_ratio = 0.9;       // only matches with d0 < ratio * d1 take part
  double check_threshold_px = 6;  // RANSAC reprojection threshold
  double nominal_gsd_m = 0;       // > 0: the similarity's scale must be within 35 % of it
  // A passed check multiplies its cell's posterior by min(inliers, check_max_ratio).
  bool check_feeds_posterior = true;
  double check_max_ratio = 1000;
};

struct SearchStep {
  int peak = -1;
  double peak_mass = 0;
  bool confident = false;
  double likelihood_ms = 0;  // 2-NN search and binning
  double check_ms = 0;
  int votes = 0;  // cells that received a vote
  // The geometric check's best candidate this frame (-1: none passed).
  int checked_cell = -1;
  int check_inliers = 0;
  double centre_lat_deg = 0, centre_lon_deg = 0;  // ground under the image centre
  // The cell confidence refers to (the checked cell with the check, else the peak).
  int handover_cell = -1;
};

class WideAreaSearch {
 public:
  // Builds the 2-NN index over the reference set.
  static common::StatusOr<std::unique_ptr<WideAreaSearch>> Create(const SearchGrid& grid,
                                                                  SearchReference reference,
                                                                  SearchOptions options = {});
  // One frame: the INS delta since the previous frame (north, east metres, and variances) and
  // the frame's query descriptors (`n` rows of the reference's descriptor size), with their
  // pixel positions (`n` points, or null: no geometric check).
  SearchStep Step(const uint8_t* queries, size_t n, double delta_n_m, double delta_e_m,
                  double var_n_m2, double var_e_m2, const float* xy = nullptr, int width = 0,
                  int height = 0);
  // Back to the start: a uniform posterior and no handover history (the index is kept).
  void Reset();
  const HistogramFilter& filter() const { return filter_; }
  const SearchReference& reference() const { return ref_; }
  double index_build_ms() const { return build_ms_; }
  size_t index_memory_bytes() const {
    return ivf_ ? ivf_->memory_bytes() : ref_.descriptors.size();
  }

 private:
  WideAreaSearch(const SearchGrid& grid, SearchReference reference, SearchOptions options);
  bool Near(int a, int b) const;
  HistogramFilter filter_;
  SearchReference ref_;
  SearchOptions o_;
  std::unique_ptr<BinaryIvfIndex> ivf_;
  double build_ms_ = 0;
  int last_peak_ = -1, stable_ = 0, last_checked_ = -1;
};

}  // namespace navmark::client::search
