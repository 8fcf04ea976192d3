// Binary descriptors stored eight to a block, word-interleaved ("transposed"), so that one
// AVX-512 XOR + VPOPCNTQ + ADD per 64-bit word scores eight references at once, with no
// horizontal sum: about 3 instructions per descriptor pair instead of 8 for row-major codes.
// The layout under the wide-area search's index (client/search/binary_ivf.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "client/match/hamming_knn.h"

namespace navmark::client::match {

class HammingBlocks {
 public:
  HammingBlocks() = default;
  // `n` row-major descriptors of `bytes` bytes (a multiple of 8, at most 256).
  HammingBlocks(const uint8_t* rows, size_t n, int bytes);
  // Appends one row-major descriptor.
  void Append(const uint8_t* row);

  size_t size() const { return n_; }
  int words() const { return words_; }
  size_t memory_bytes() const { return data_.capacity() * sizeof(uint64_t); }
  // Row `i` back in row-major bytes.
  void Row(size_t i, uint8_t* out) const;

  // Updates `best` (indices are positions in this set plus `offset`) with the two nearest
  // of `query` (`words()` 64-bit words, aligned or not).
  void ScanTwoNearest(const uint64_t* query, TwoNearest* best, int32_t offset = 0,
                      PopcountKernel kernel = PopcountKernel::kBest) const;
  // Every distance from `query`: `out` has size() entries.
  void Distances(const uint64_t* query, uint32_t* out,
                 PopcountKernel kernel = PopcountKernel::kBest) const;

 private:
  int words_ = 0;
  size_t n_ = 0;
  std::vector<uint64_t> data_;  // block b, word w, lane l at (b * words_ + w) * 8 + l
};

}  // namespace navmark::client::match
