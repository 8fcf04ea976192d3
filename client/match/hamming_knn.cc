#include "client/match/hamming_knn.h"

#include <bit>
#include <cstring>
#include <opencv2/core/utility.hpp>

namespace navmark::client::match {
namespace {

// One query against all references. std::popcount is a software routine on baseline x86-64
// (16 ns per 64-byte pair here), one instruction with POPCNT (4.2 ns) and a vector
// instruction with AVX-512 VPOPCNTDQ (1.3 ns): each kernel is compiled for each, and the one
// the CPU supports is chosen once at run time.
template <int kWords>
inline void Scan(const uint64_t* qw, const uint8_t* r, size_t nr, int words, TwoNearest* best) {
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
    if (d < best->d1) {
      if (d < best->d0) {
        best->second = best->first;
        best->d1 = best->d0;
        best->first = int32_t(j);
        best->d0 = d;
      } else {
        best->second = int32_t(j);
        best->d1 = d;
      }
    }
  }
}

using ScanFn = void (*)(const uint64_t*, const uint8_t*, size_t, int, TwoNearest*);

template <int kWords>
void ScanPortable(const uint64_t* q, const uint8_t* r, size_t n, int w, TwoNearest* b) {
  Scan<kWords>(q, r, n, w, b);
}
#if defined(__x86_64__)
template <int kWords>
__attribute__((target("popcnt"))) void ScanPopcnt(const uint64_t* q, const uint8_t* r, size_t n,
                                                  int w, TwoNearest* b) {
  Scan<kWords>(q, r, n, w, b);
}
template <int kWords>
__attribute__((target("avx512f,avx512vl,avx512bw,avx512vpopcntdq,popcnt"))) void ScanAvx512(
    const uint64_t* q, const uint8_t* r, size_t n, int w, TwoNearest* b) {
  Scan<kWords>(q, r, n, w, b);
}
#endif

bool Supported(PopcountKernel k) {
#if defined(__x86_64__)
  __builtin_cpu_init();
  if (k == PopcountKernel::kAvx512) {
    return __builtin_cpu_supports("avx512vpopcntdq") && __builtin_cpu_supports("avx512bw") &&
           __builtin_cpu_supports("avx512vl");
  }
  if (k == PopcountKernel::kPopcnt) return __builtin_cpu_supports("popcnt");
#endif
  return k == PopcountKernel::kPortable;
}

template <int kWords>
ScanFn Kernel(PopcountKernel k) {
  k = ResolvePopcountKernel(k);
#if defined(__x86_64__)
  if (k == PopcountKernel::kAvx512) return &ScanAvx512<kWords>;
  if (k == PopcountKernel::kPopcnt) return &ScanPopcnt<kWords>;
#endif
  return &ScanPortable<kWords>;
}

}  // namespace

PopcountKernel BestPopcountKernel() {
  static const PopcountKernel best = Supported(PopcountKernel::kAvx512) ? PopcountKernel::kAvx512
                                     : Supported(PopcountKernel::kPopcnt)
                                         ? PopcountKernel::kPopcnt
                                         : PopcountKernel::kPortable;
  return best;
}

PopcountKernel ResolvePopcountKernel(PopcountKernel k) {
  return k == PopcountKernel::kBest || !Supported(k) ? BestPopcountKernel() : k;
}

std::vector<TwoNearest> ExactTwoNearest(const uint8_t* q, size_t nq, const uint8_t* r, size_t nr,
                                        int bytes, PopcountKernel kernel) {
  std::vector<TwoNearest> out(nq);
  if (bytes <= 0 || bytes % 8 != 0 || bytes > 256) return out;
  const int words = bytes / 8;
  // Fixed word counts let the compiler unroll (and vectorise) the popcounts for BRISK and ORB.
  const ScanFn scan = words == 8   ? Kernel<8>(kernel)
                      : words == 4 ? Kernel<4>(kernel)
                                   : Kernel<0>(kernel);
  cv::parallel_for_(cv::Range(0, int(nq)), [&](const cv::Range& range) {
    for (int i = range.start; i < range.end; ++i) {
      uint64_t qw[32];
      std::memcpy(qw, q + size_t(i) * bytes, size_t(bytes));
      TwoNearest best;
      best.d0 = best.d1 = UINT32_MAX;
      scan(qw, r, nr, words, &best);
      out[i] = best;
    }
  });
  return out;
}

TwoNearest NearestTwo(const uint8_t* query, const uint8_t* refs, size_t n, int bytes) {
  TwoNearest best;
  if (bytes <= 0 || bytes % 8 != 0 || bytes > 256) return best;
  static const ScanFn scan8 = Kernel<8>(PopcountKernel::kBest),
                      scan4 = Kernel<4>(PopcountKernel::kBest),
                      scan_n = Kernel<0>(PopcountKernel::kBest);
  const int words = bytes / 8;
  uint64_t qw[32];
  std::memcpy(qw, query, size_t(bytes));
  best.d0 = best.d1 = UINT32_MAX;
  (words == 8 ? scan8 : words == 4 ? scan4 : scan_n)(qw, refs, n, words, &best);
  return best;
}

}  // namespace navmark::client::match
