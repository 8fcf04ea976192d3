#include "client/search/likelihood.h"

#include <algorithm>

namespace navmark::client::search {

std::vector<double> ObservationLikelihood(const std::vector<match::TwoNearest>& nn,
                                          const std::vector<int32_t>& ref_cell, int cells) {
  std::vector<double> l(size_t(std::max(0, cells)), 0.0);
  for (const match::TwoNearest& m : nn) {
    if (m.first < 0 || m.second < 0 || size_t(m.first) >= ref_cell.size()) continue;
    const int32_t cell = ref_cell[m.first];
    if (cell < 0 || cell >= cells || m.d1 == 0) continue;
    l[cell] += 1.0 - double(m.d0) / double(m.d1);  // eq. 83
  }
  return l;
}

}  // namespace navmark::client::search
