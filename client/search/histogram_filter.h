// The wide-area search's recursive Bayesian estimate over the grid cells (dissertation §4.3):
// a histogram filter. Predict carries the posterior along the INS delta position and blurs it
// with a Gaussian of the delta's covariance (§4.3.4); Update multiplies by the observation
// likelihood (eq. 84, with a floor for cells without matches) and normalises (eq. 82).
#pragma once

#include <vector>

#include "client/search/search_grid.h"
#include "common/status.h"

namespace navmark::client::search {

class HistogramFilter {
 public:
  // Starts uniform: at t0 every location is equally likely (§4.3.4).
  explicit HistogramFilter(const SearchGrid& grid);

  // Moves the estimate by the INS delta (north, east metres) and blurs it by the delta's
  // variances (m^2). Mass carried off the grid is dropped and the rest renormalised; cells that
  // come into view from outside start at `entering` times the uniform probability.
  common::Status Predict(double delta_n_m, double delta_e_m, double var_n_m2, double var_e_m2,
                         double entering = 1e-3);
  // p <- p * max(likelihood, floor), normalised. `likelihood` has one value per cell (eq. 84:
  // the sum of the binned weights); floor > 0 keeps cells without matches alive.
  common::Status Update(const std::vector<double>& likelihood, double floor);

  const std::vector<double>& posterior() const { return p_; }
  int Peak() const;
  double PeakMass() const { return p_[Peak()]; }
  const SearchGrid& grid() const { return grid_; }

 private:
  void Normalise();
  SearchGrid grid_;
  std::vector<double> p_;
};

}  // namespace navmark::client::search
