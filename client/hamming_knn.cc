#include "client/hamming_knn.h"

#include <bit>
#include <cstring>
#include <opencv2/core/utility.hpp>

namespace navmark::client {
namespace {

template <int kWords>
void Search(const uint8_t* q, size_t nq, const uint8_t* r, size_t nr, int words,
            std::vector<TwoNearest>* out) {
  cv::parallel_for_(cv::Range(0, int(nq)), [&](const cv::Range& range) {
    for (int i = range.start; i < range.end; ++i) {
      uint64_t qw[32];
      std::memcpy(qw, q + size_t(i) * words * 8, size_t(words) * 8);
      TwoNearest best;
      best.d0 = best.d1 = UINT32_MAX;
      for (size_t j = 0; j < nr; ++j) {
        const uint8_t* rp = r + j * size_t(words) * 8;
        uint32_t d = 0;
        if constexpr (kWords > 0) {
          uint64_t rw[kWords];
          std::memcpy(rw, rp, sizeof(rw));
          for (int k = 0; k < kWords; ++k) d += uint32_t(std::popcount(qw[k] ^ rw[k]));
        } else {
          for (int k = 0; k < words; ++k) {
            uint64_t w;
            std::memcpy(&w, rp + 8 * k, 8);
            d += uint32_t(std::popcount(qw[k] ^ w));
          }
        }
        if (d < best.d1) {
          if (d < best.d0) {
            best.second = best.first;
            best.d1 = best.d0;
            best.first = int32_t(j);
            best.d0 = d;
          } else {
            best.second = int32_t(j);
            best.d1 = d;
          }
        }
      }
      (*out)[i] = best;
    }
  });
}

}  // namespace

std::vector<TwoNearest> ExactTwoNearest(const uint8_t* q, size_t nq, const uint8_t* r, size_t nr,
                                        int bytes) {
  std::vector<TwoNearest> out(nq);
  if (bytes <= 0 || bytes % 8 != 0 || bytes > 256) return out;
  const int words = bytes / 8;
  // Fixed word counts let the compiler unroll the popcounts for BRISK and ORB.
  if (words == 8) {
    Search<8>(q, nq, r, nr, words, &out);
  } else if (words == 4) {
    Search<4>(q, nq, r, nr, words, &out);
  } else {
    Search<0>(q, nq, r, nr, words, &out);
  }
  return out;
}

std::vector<double> ObservationLikelihood(const std::vector<TwoNearest>& nn,
                                          const std::vector<int32_t>& ref_cell, int cells) {
  std::vector<double> l(size_t(std::max(0, cells)), 0.0);
  for (const TwoNearest& m : nn) {
    if (m.first < 0 || m.second < 0 || size_t(m.first) >= ref_cell.size()) continue;
    const int32_t cell = ref_cell[m.first];
    if (cell < 0 || cell >= cells || m.d1 == 0) continue;
    l[cell] += 1.0 - double(m.d0) / double(m.d1);  // eq. 83
  }
  return l;
}

}  // namespace navmark::client
