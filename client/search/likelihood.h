// The wide-area search's observation likelihood (dissertation §4.3.3, eq. 83-84).
#pragma once

#include <cstdint>
#include <vector>

#include "client/match/hamming_knn.h"

namespace navmark::client::search {

// Eq. 83-84: each query votes w = 1 - d0 / d1 for the search cell of its nearest reference;
// a cell's likelihood is the sum of its votes. `ref_cell[i]` is reference i's cell (or -1 to
// ignore it). A query whose two distances are equal (or both zero) carries no information.
std::vector<double> ObservationLikelihood(const std::vector<match::TwoNearest>& nn,
                                          const std::vector<int32_t>& ref_cell, int cells);

}  // namespace navmark::client::search
