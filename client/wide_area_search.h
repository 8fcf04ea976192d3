// Wide-area search (dissertation ch. IV): where over a search extent of thousands of km^2 is
// the camera looking? The reference set holds j = k / n landmarks per grid cell, the best by
// NavRank within the camera's scale window (§4.2); each frame's strongest keypoints find
// their two nearest references; eq. 83's weights are binned into the cells of the nearest
// (eq. 84); the histogram filter carries the posterior along the INS delta and multiplies it
// by that likelihood (eq. 82).
//
// Handover rule: a peak is confident when its cell holds at least `confident_mass` of the
// posterior and has been the peak, or next to the previous peak, for `stable_frames` frames
// in a row. Fine tracking then starts with that cell as its prior; when tracking is lost,
// the search resumes from the current posterior.
#pragma once

#include <vector>

#include "client/hamming_knn.h"
#include "client/histogram_filter.h"
#include "client/search_grid.h"
#include "navmark/v1/tiles.pb.h"

namespace navmark::client {

struct SearchReference {
  std::vector<int32_t> cell;  // grid cell of each reference landmark
  std::vector<int64_t> id;
  int descriptor_bytes = 0;
  std::vector<uint8_t> descriptors;
  size_t size() const { return cell.size(); }
};

// The reference set from the landmarks of the grid's cells (`tiles[c]`: cell c's tile at the
// grid's zoom, or null): the j = k / n best by NavRank per cell whose absolute scale lies in
// [min_scale_m, max_scale_m] (max 0: no upper bound).
SearchReference BuildSearchReference(const SearchGrid& grid,
                                     const std::vector<const v1::LandmarkColumns*>& tiles,
                                     int64_t k, double min_scale_m, double max_scale_m);

struct SearchOptions {
  double floor_fraction = 0.05;  // empty cells' likelihood, as a fraction of the mean
  double confident_mass = 0.5;
  int stable_frames = 3;
};

struct SearchStep {
  int peak = -1;
  double peak_mass = 0;
  bool confident = false;
  double likelihood_ms = 0;
  int votes = 0;  // queries whose weight went to a cell
};

class WideAreaSearch {
 public:
  WideAreaSearch(const SearchGrid& grid, SearchReference reference, SearchOptions options = {});
  // One frame: the INS delta since the previous frame (north, east metres, and variances) and
  // the frame's query descriptors (`n` rows of the reference's descriptor size).
  SearchStep Step(const uint8_t* queries, size_t n, double delta_n_m, double delta_e_m,
                  double var_n_m2, double var_e_m2);
  const HistogramFilter& filter() const { return filter_; }
  const SearchReference& reference() const { return ref_; }

 private:
  HistogramFilter filter_;
  SearchReference ref_;
  SearchOptions o_;
  int last_peak_ = -1, stable_ = 0;
};

}  // namespace navmark::client
