// Exact two-nearest-neighbour search by Hamming distance for binary descriptors (BRISK 64 B,
// ORB 32 B): the reference the approximate indexes of wide-area search are measured against
// (their recall is stated against this), and the matcher for small sets.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "features/descriptor_padding.h"

namespace navmark::client::match {

struct TwoNearest {
  int32_t first = -1, second = -1;  // reference indices, -1 when there are fewer references
  uint32_t d0 = 0, d1 = 0;          // their Hamming distances, d0 <= d1
};

// Which popcount the kernel uses: the best the CPU has, or a named one (for tests and
// benchmarks; a kernel the CPU lacks falls back to the best it has).
enum class PopcountKernel { kBest, kPortable, kPopcnt, kAvx512 };
PopcountKernel BestPopcountKernel();
// The kernel that runs for a request: the best for kBest or for one the CPU lacks.
PopcountKernel ResolvePopcountKernel(PopcountKernel k);

// For each of `n_queries` descriptors of `bytes` bytes (a multiple of 8, at most 256), its two
// nearest of the `n_refs` references. Both arrays are contiguous, row-major. Runs on all cores.
std::vector<TwoNearest> ExactTwoNearest(const uint8_t* queries, size_t n_queries,
                                        const uint8_t* refs, size_t n_refs, int bytes,
                                        PopcountKernel kernel = PopcountKernel::kBest);

// One query against `n_refs` contiguous references, on the calling thread (for guided
// matching, where each keypoint has its own short candidate list).
TwoNearest NearestTwo(const uint8_t* query, const uint8_t* refs, size_t n_refs, int bytes);

}  // namespace navmark::client::match
