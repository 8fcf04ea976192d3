// Exact two-nearest-neighbour search by Hamming distance for binary descriptors (BRISK 64 B,
// ORB 32 B): the reference the approximate indexes of wide-area search are measured against
// (their recall is stated against this), and the matcher for small sets.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace navmark::client {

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

// The Hamming kernels work on whole 64-bit words: a descriptor whose size is not a multiple of
// 8 bytes (AKAZE's 486-bit MLDB is 61 bytes) is zero-padded on both sides, which leaves every
// distance unchanged.
inline int PaddedDescriptorBytes(int bytes) { return (bytes + 7) / 8 * 8; }
// Appends `n` descriptors of `bytes` bytes to `out`, each padded to PaddedDescriptorBytes.
void AppendPadded(const uint8_t* rows, size_t n, int bytes, std::vector<uint8_t>* out);

// Eq. 83-84: each query votes w = 1 - d0 / d1 for the search cell of its nearest reference;
// a cell's likelihood is the sum of its votes. `ref_cell[i]` is reference i's cell (or -1 to
// ignore it). A query whose two distances are equal (or both zero) carries no information.
std::vector<double> ObservationLikelihood(const std::vector<TwoNearest>& nn,
                                          const std::vector<int32_t>& ref_cell, int cells);

}  // namespace navmark::client
