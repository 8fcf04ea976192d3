#include "client/match/hamming_blocks.h"

#include <bit>
#include <cstring>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace navmark::client::match {
namespace {

constexpr int kLanes = 8;

inline void Offer(uint32_t d, int32_t index, TwoNearest* best) {
  if (d >= best->d1) return;
  if (d < best->d0) {
    best->second = best->first;
    best->d1 = best->d0;
    best->first = index;
    best->d0 = d;
  } else {
    best->second = index;
    best->d1 = d;
  }
}

// The portable kernel: eight lanes in plain loops (the compiler vectorises what it can).
template <int kWords>
void BlockDistancesPortable(const uint64_t* q, const uint64_t* block, int words, uint32_t* d) {
  const int nw = kWords > 0 ? kWords : words;
  uint32_t acc[kLanes] = {};
  for (int w = 0; w < nw; ++w) {
    for (int l = 0; l < kLanes; ++l) acc[l] += uint32_t(std::popcount(q[w] ^ block[w * 8 + l]));
  }
  std::memcpy(d, acc, sizeof(acc));
}

#if defined(__x86_64__)
template <int kWords>
__attribute__((target("popcnt"))) void BlockDistancesPopcnt(const uint64_t* q,
                                                            const uint64_t* block, int words,
                                                            uint32_t* d) {
  BlockDistancesPortable<kWords>(q, block, words, d);
}

#define NAVMARK_AVX512 __attribute__((target("avx512f,avx512vl,avx512bw,avx512vpopcntdq")))
template <int kWords>
NAVMARK_AVX512 inline __m512i BlockAcc(const __m512i* qb, const uint64_t* block, int words) {
  const int nw = kWords > 0 ? kWords : words;
  __m512i acc = _mm512_setzero_si512();
  for (int w = 0; w < nw; ++w) {
    const __m512i x = _mm512_xor_si512(_mm512_loadu_si512(block + w * 8), qb[w]);
    acc = _mm512_add_epi64(acc, _mm512_popcnt_epi64(x));
  }
  return acc;
}
#endif

using ScanFn = void (*)(const uint64_t*, const uint64_t*, size_t, int, int32_t, TwoNearest*);
using DistFn = void (*)(const uint64_t*, const uint64_t*, size_t, int, uint32_t*);

template <int kWords, void (*Block)(const uint64_t*, const uint64_t*, int, uint32_t*)>
void ScanGeneric(const uint64_t* q, const uint64_t* data, size_t n, int words, int32_t offset,
                 TwoNearest* best) {
  const size_t blocks = (n + kLanes - 1) / kLanes;
  uint32_t d[kLanes];
  for (size_t b = 0; b < blocks; ++b) {
    Block(q, data + b * size_t(words) * kLanes, words, d);
    const int lanes = int(std::min<size_t>(kLanes, n - b * kLanes));
    for (int l = 0; l < lanes; ++l) Offer(d[l], offset + int32_t(b * kLanes + l), best);
  }
}

template <int kWords, void (*Block)(const uint64_t*, const uint64_t*, int, uint32_t*)>
void DistGeneric(const uint64_t* q, const uint64_t* data, size_t n, int words, uint32_t* out) {
  const size_t blocks = (n + kLanes - 1) / kLanes;
  uint32_t d[kLanes];
  for (size_t b = 0; b < blocks; ++b) {
    Block(q, data + b * size_t(words) * kLanes, words, d);
    const size_t lanes = std::min<size_t>(kLanes, n - b * kLanes);
    std::memcpy(out + b * kLanes, d, lanes * sizeof(uint32_t));
  }
}

#if defined(__x86_64__)
template <int kWords>
NAVMARK_AVX512 void ScanAvx512(const uint64_t* q, const uint64_t* data, size_t n, int words,
                               int32_t offset, TwoNearest* best) {
  __m512i qb[32];
  for (int w = 0; w < words; ++w) qb[w] = _mm512_set1_epi64(int64_t(q[w]));
  const size_t blocks = (n + kLanes - 1) / kLanes;
  for (size_t b = 0; b < blocks; ++b) {
    const __m512i acc = BlockAcc<kWords>(qb, data + b * size_t(words) * kLanes, words);
    // Most blocks hold no candidate: one compare against the current second distance.
    const int lanes = int(std::min<size_t>(kLanes, n - b * kLanes));
    __mmask8 m = _mm512_cmplt_epu64_mask(acc, _mm512_set1_epi64(int64_t(best->d1)));
    m &= __mmask8((1u << lanes) - 1u);
    if (!m) continue;
    alignas(64) uint64_t d[kLanes];
    _mm512_store_si512(d, acc);
    for (int l = 0; l < lanes; ++l) {
      if (m & (1u << l)) Offer(uint32_t(d[l]), offset + int32_t(b * kLanes + l), best);
    }
  }
}

template <int kWords>
NAVMARK_AVX512 void DistAvx512(const uint64_t* q, const uint64_t* data, size_t n, int words,
                               uint32_t* out) {
  __m512i qb[32];
  for (int w = 0; w < words; ++w) qb[w] = _mm512_set1_epi64(int64_t(q[w]));
  const size_t blocks = (n + kLanes - 1) / kLanes;
  for (size_t b = 0; b < blocks; ++b) {
    const __m512i acc = BlockAcc<kWords>(qb, data + b * size_t(words) * kLanes, words);
    const int lanes = int(std::min<size_t>(kLanes, n - b * kLanes));
    _mm512_mask_cvtepi64_storeu_epi32(out + b * kLanes, __mmask8((1u << lanes) - 1u), acc);
  }
}
#endif

// Each kernel for one word count, indexed by the resolved PopcountKernel (portable, POPCNT,
// AVX-512); where a kernel is not compiled, the portable one stands in.
template <int kWords>
struct Kernels {
#if defined(__x86_64__)
  static constexpr ScanFn scan[3] = {&ScanGeneric<kWords, BlockDistancesPortable<kWords>>,
                                     &ScanGeneric<kWords, BlockDistancesPopcnt<kWords>>,
                                     &ScanAvx512<kWords>};
  static constexpr DistFn dist[3] = {&DistGeneric<kWords, BlockDistancesPortable<kWords>>,
                                     &DistGeneric<kWords, BlockDistancesPopcnt<kWords>>,
                                     &DistAvx512<kWords>};
#else
  static constexpr ScanFn scan[3] = {&ScanGeneric<kWords, BlockDistancesPortable<kWords>>,
                                     &ScanGeneric<kWords, BlockDistancesPortable<kWords>>,
                                     &ScanGeneric<kWords, BlockDistancesPortable<kWords>>};
  static constexpr DistFn dist[3] = {&DistGeneric<kWords, BlockDistancesPortable<kWords>>,
                                     &DistGeneric<kWords, BlockDistancesPortable<kWords>>,
                                     &DistGeneric<kWords, BlockDistancesPortable<kWords>>};
#endif
};

int KernelIndex(PopcountKernel k) {
  switch (ResolvePopcountKernel(k)) {
    case PopcountKernel::kAvx512:
      return 2;
    case PopcountKernel::kPopcnt:
      return 1;
    default:
      return 0;
  }
}

// Fixed word counts let the compiler unroll: 8 words (BRISK, padded AKAZE), 4 (ORB), any.
ScanFn PickScan(int words, PopcountKernel k) {
  const int i = KernelIndex(k);
  return words == 8 ? Kernels<8>::scan[i] : words == 4 ? Kernels<4>::scan[i] : Kernels<0>::scan[i];
}
DistFn PickDist(int words, PopcountKernel k) {
  const int i = KernelIndex(k);
  return words == 8 ? Kernels<8>::dist[i] : words == 4 ? Kernels<4>::dist[i] : Kernels<0>::dist[i];
}

}  // namespace

HammingBlocks::HammingBlocks(const uint8_t* rows, size_t n, int bytes) : words_(bytes / 8) {
  if (bytes <= 0 || bytes % 8 != 0 || bytes > 256) {
    words_ = 0;
    return;
  }
  data_.reserve(((n + kLanes - 1) / kLanes) * size_t(words_) * kLanes);
  for (size_t i = 0; i < n; ++i) Append(rows + i * size_t(bytes));
}

void HammingBlocks::Append(const uint8_t* row) {
  if (words_ == 0) return;
  const size_t lane = n_ % kLanes;
  if (lane == 0) data_.resize(data_.size() + size_t(words_) * kLanes, 0);
  uint64_t* block = data_.data() + (n_ / kLanes) * size_t(words_) * kLanes;
  for (int w = 0; w < words_; ++w) std::memcpy(&block[w * kLanes + lane], row + 8 * w, 8);
  ++n_;
}

void HammingBlocks::Row(size_t i, uint8_t* out) const {
  const uint64_t* block = data_.data() + (i / kLanes) * size_t(words_) * kLanes;
  for (int w = 0; w < words_; ++w) std::memcpy(out + 8 * w, &block[w * kLanes + i % kLanes], 8);
}

void HammingBlocks::ScanTwoNearest(const uint64_t* query, TwoNearest* best, int32_t offset,
                                   PopcountKernel kernel) const {
  if (n_ == 0 || words_ == 0) return;
  uint64_t q[32];
  std::memcpy(q, query, size_t(words_) * 8);
  PickScan(words_, kernel)(q, data_.data(), n_, words_, offset, best);
}

void HammingBlocks::Distances(const uint64_t* query, uint32_t* out, PopcountKernel kernel) const {
  if (n_ == 0 || words_ == 0) return;
  uint64_t q[32];
  std::memcpy(q, query, size_t(words_) * 8);
  PickDist(words_, kernel)(q, data_.data(), n_, words_, out);
}

}  // namespace navmark::client::match
