#include "client/search/binary_ivf.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <numeric>
#include <opencv2/core/utility.hpp>
#include <random>

namespace navmark::client::search {
namespace {

// Nearest centroid of each of `n` rows.
std::vector<int32_t> Assign(const match::HammingBlocks& centroids, const uint8_t* rows,
                            const std::vector<size_t>& which, int bytes,
                            match::PopcountKernel kernel) {
  std::vector<int32_t> out(which.size(), 0);
  cv::parallel_for_(cv::Range(0, int(which.size())), [&](const cv::Range& r) {
    uint64_t q[32];
    for (int i = r.start; i < r.end; ++i) {
      std::memcpy(q, rows + which[size_t(i)] * size_t(bytes), size_t(bytes));
      match::TwoNearest best;
      best.d0 = best.d1 = UINT32_MAX;
      centroids.ScanTwoNearest(q, &best, 0, kernel);
      out[size_t(i)] = best.first;
    }
  });
  return out;
}

// Bitwise majority of each cluster's members (binary k-means' centroid, "k-majority").
// Clusters are independent: counted in parallel, each in a 2 KB counter array that stays in
// the L1 cache, one 64-bit word at a time (a loop the compiler vectorises).
void Majority(const uint8_t* rows, const std::vector<size_t>& which,
              const std::vector<int32_t>& cluster, int bytes,
              std::vector<std::vector<uint64_t>>* centroids, std::vector<int>* members) {
  const int k = int(centroids->size()), words = bytes / 8;
  std::vector<size_t> start(size_t(k) + 1, 0);
  for (int32_t c : cluster) ++start[size_t(c) + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<size_t> order(which.size());
  {
    std::vector<size_t> fill(start.begin(), start.end() - 1);
    for (size_t i = 0; i < which.size(); ++i) order[fill[size_t(cluster[i])]++] = which[i];
  }
  members->assign(size_t(k), 0);
  cv::parallel_for_(cv::Range(0, k), [&](const cv::Range& r) {
    std::vector<uint32_t> ones(size_t(words) * 64);
    for (int c = r.start; c < r.end; ++c) {
      const size_t b = start[size_t(c)], e = start[size_t(c) + 1];
      (*members)[size_t(c)] = int(e - b);
      if (e == b) continue;
      std::fill(ones.begin(), ones.end(), 0u);
      for (size_t i = b; i < e; ++i) {
        const uint8_t* row = rows + order[i] * size_t(bytes);
        for (int w = 0; w < words; ++w) {
          uint64_t x;
          std::memcpy(&x, row + 8 * w, 8);
          uint32_t* o = &ones[size_t(w) * 64];
          for (int t = 0; t < 64; ++t) o[t] += uint32_t((x >> t) & 1u);
        }
      }
      const uint32_t m = uint32_t(e - b);
      for (int w = 0; w < words; ++w) {
        uint64_t x = 0;
        for (int t = 0; t < 64; ++t) x |= uint64_t(2 * ones[size_t(w) * 64 + size_t(t)] > m) << t;
        (*centroids)[size_t(c)][size_t(w)] = x;
      }
    }
  });
}

// k-means++ seeding (Arthur and Vassilvitskii 2007) on the training sample: each new seed is
// drawn with probability proportional to its squared distance to the nearest seed so far, so
// that two seeds rarely start in one true cluster (which plain random seeding does often, and
// Lloyd's iterations rarely undo: the cluster stays merged and its list is searched for every
// query that probes it).
void SeedPlusPlus(const uint8_t* refs, const std::vector<size_t>& sample, int bytes,
                  std::mt19937_64& rng, std::vector<std::vector<uint64_t>>* centroids,
                  match::PopcountKernel kernel) {
  const size_t s = sample.size(), k = centroids->size();
  std::vector<uint8_t> rows(s * size_t(bytes));
  for (size_t i = 0; i < s; ++i) {
    std::memcpy(&rows[i * size_t(bytes)], refs + sample[i] * size_t(bytes), size_t(bytes));
  }
  const match::HammingBlocks blocks(rows.data(), s, bytes);
  std::vector<uint32_t> nearest(s, UINT32_MAX), d(s);
  size_t pick = std::uniform_int_distribution<size_t>(0, s - 1)(rng);
  for (size_t c = 0; c < k; ++c) {
    std::memcpy((*centroids)[c].data(), &rows[pick * size_t(bytes)], size_t(bytes));
    if (c + 1 == k) break;
    blocks.Distances((*centroids)[c].data(), d.data(), kernel);
    double total = 0;
    for (size_t i = 0; i < s; ++i) {
      nearest[i] = std::min(nearest[i], d[i]);
      total += double(nearest[i]) * double(nearest[i]);
    }
    if (total <= 0) {
      pick = std::uniform_int_distribution<size_t>(0, s - 1)(rng);
      continue;
    }
    double u = std::uniform_real_distribution<double>(0, total)(rng);
    pick = s - 1;
    for (size_t i = 0; i < s; ++i) {
      u -= double(nearest[i]) * double(nearest[i]);
      if (u <= 0) {
        pick = i;
        break;
      }
    }
  }
}

match::HammingBlocks BlocksOf(const std::vector<std::vector<uint64_t>>& centroids, int bytes) {
  std::vector<uint8_t> rows(centroids.size() * size_t(bytes));
  for (size_t c = 0; c < centroids.size(); ++c) {
    std::memcpy(&rows[c * size_t(bytes)], centroids[c].data(), size_t(bytes));
  }
  return match::HammingBlocks(rows.data(), centroids.size(), bytes);
}

}  // namespace

common::StatusOr<BinaryIvfIndex> BinaryIvfIndex::Build(const uint8_t* refs, size_t n, int bytes,
                                                       const BinaryIvfOptions& o) {
  if (bytes <= 0 || bytes % 8 != 0 || bytes > 256) {
    return common::InvalidArgument("binary index: descriptors of " + std::to_string(bytes) +
                                   " bytes; need a multiple of 8 up to 256");
  }
  if (n == 0) return common::InvalidArgument("binary index: no references to index");
  if (n > size_t(INT32_MAX)) return common::InvalidArgument("binary index: too many references");
  if (o.lists < 0 || o.train_per_list < 1 || o.iterations < 0) {
    return common::InvalidArgument(
        "binary index: lists, train_per_list and iterations must be "
        "non-negative (train_per_list at least 1)");
  }
  const size_t lists =
      std::clamp<size_t>(o.lists > 0 ? size_t(o.lists) : n / 512, 1, std::min<size_t>(n, 65536));
  BinaryIvfIndex index;
  index.bytes_ = bytes;
  index.kernel_ = o.kernel;

  // Training sample and seeds: a seeded shuffle, so one seed gives one index.
  std::mt19937_64 rng(o.seed);
  std::vector<size_t> sample(n);
  std::iota(sample.begin(), sample.end(), size_t{0});
  const size_t train = std::min(n, lists * size_t(o.train_per_list));
  for (size_t i = 0; i < train; ++i) {
    std::swap(sample[i], sample[i + std::uniform_int_distribution<size_t>(0, n - 1 - i)(rng)]);
  }
  sample.resize(train);
  const int words = bytes / 8;
  index.centroids_.assign(lists, std::vector<uint64_t>(size_t(words), 0));
  SeedPlusPlus(refs, sample, bytes, rng, &index.centroids_, o.kernel);
  std::vector<int> members;
  for (int it = 0; it < o.iterations; ++it) {
    const match::HammingBlocks blocks = BlocksOf(index.centroids_, bytes);
    const std::vector<int32_t> cluster = Assign(blocks, refs, sample, bytes, o.kernel);
    Majority(refs, sample, cluster, bytes, &index.centroids_, &members);
    // An empty cluster restarts at a random training reference.
    for (size_t c = 0; c < lists; ++c) {
      if (members[c] == 0) {
        const size_t s = sample[std::uniform_int_distribution<size_t>(0, train - 1)(rng)];
        std::memcpy(index.centroids_[c].data(), refs + s * size_t(bytes), size_t(bytes));
      }
    }
  }
  index.centroid_blocks_ = BlocksOf(index.centroids_, bytes);

  // Every reference into its nearest cluster.
  std::vector<size_t> all(n);
  std::iota(all.begin(), all.end(), size_t{0});
  const std::vector<int32_t> cluster = Assign(index.centroid_blocks_, refs, all, bytes, o.kernel);
  index.offsets_.assign(lists + 1, 0);
  for (int32_t c : cluster) ++index.offsets_[size_t(c) + 1];
  std::partial_sum(index.offsets_.begin(), index.offsets_.end(), index.offsets_.begin());
  index.ids_.assign(n, 0);
  std::vector<size_t> fill(index.offsets_.begin(), index.offsets_.end() - 1);
  for (size_t i = 0; i < n; ++i) index.ids_[fill[size_t(cluster[i])]++] = int32_t(i);
  index.codes_.resize(lists);
  cv::parallel_for_(cv::Range(0, int(lists)), [&](const cv::Range& r) {
    std::vector<uint8_t> rows;
    for (int l = r.start; l < r.end; ++l) {
      const size_t b = index.offsets_[size_t(l)], e = index.offsets_[size_t(l) + 1];
      rows.resize((e - b) * size_t(bytes));
      for (size_t i = b; i < e; ++i) {
        std::memcpy(&rows[(i - b) * size_t(bytes)], refs + size_t(index.ids_[i]) * size_t(bytes),
                    size_t(bytes));
      }
      index.codes_[size_t(l)] = match::HammingBlocks(rows.data(), e - b, bytes);
    }
  });
  return index;
}

std::vector<match::TwoNearest> BinaryIvfIndex::Search(const uint8_t* queries, size_t nq,
                                                      int nprobe) const {
  std::vector<match::TwoNearest> out(nq);
  if (centroids_.empty() || nq == 0) return out;
  const size_t lists = centroids_.size();
  const size_t probe = std::clamp<size_t>(size_t(std::max(1, nprobe)), 1, lists);

  // 1. Each query's `probe` nearest lists.
  std::vector<int32_t> chosen(nq * probe);
  cv::parallel_for_(cv::Range(0, int(nq)), [&](const cv::Range& r) {
    std::vector<uint32_t> d(lists), hist(size_t(bytes_) * 8 + 1);
    uint64_t q[32];
    for (int i = r.start; i < r.end; ++i) {
      std::memcpy(q, queries + size_t(i) * size_t(bytes_), size_t(bytes_));
      centroid_blocks_.Distances(q, d.data(), kernel_);
      // The `probe` smallest of small integers: a histogram finds the cut distance in two
      // passes (a comparison sort or nth_element took longer than the scan itself).
      std::fill(hist.begin(), hist.end(), 0u);
      for (size_t l = 0; l < lists; ++l) ++hist[d[l]];
      uint32_t cut = 0;
      for (size_t below = 0; cut < hist.size(); ++cut) {
        if (below + hist[cut] >= probe) break;
        below += hist[cut];
      }
      int32_t* dst = &chosen[size_t(i) * probe];
      size_t n = 0;
      for (size_t l = 0; l < lists && n < probe; ++l) {
        if (d[l] < cut) dst[n++] = int32_t(l);
      }
      for (size_t l = 0; l < lists && n < probe; ++l) {
        if (d[l] == cut) dst[n++] = int32_t(l);
      }
    }
  });

  // 2. List-major scan: each list is read from memory once and scanned, while it sits in the
  // L1 cache, by every query that probes it (query-major scanning is bound by memory
  // bandwidth: each probe would stream its list from L3 again). Each (query, probe) slot has
  // its own partial result, so threads never share one.
  std::vector<size_t> start(lists + 1, 0);
  for (int32_t l : chosen) ++start[size_t(l) + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<uint32_t> slot_of(nq * probe);  // (query, probe) slots grouped by list
  {
    std::vector<size_t> fill(start.begin(), start.end() - 1);
    for (size_t s = 0; s < chosen.size(); ++s) slot_of[fill[size_t(chosen[s])]++] = uint32_t(s);
  }
  std::vector<match::TwoNearest> partial(nq * probe);
  cv::parallel_for_(
      cv::Range(0, int(lists)),
      [&](const cv::Range& r) {
        uint64_t q[32];
        for (int l = r.start; l < r.end; ++l) {
          for (size_t k = start[size_t(l)]; k < start[size_t(l) + 1]; ++k) {
            const uint32_t s = slot_of[k];
            std::memcpy(q, queries + size_t(s / probe) * size_t(bytes_), size_t(bytes_));
            match::TwoNearest best;
            best.d0 = best.d1 = UINT32_MAX;
            codes_[size_t(l)].ScanTwoNearest(q, &best, int32_t(offsets_[size_t(l)]), kernel_);
            partial[s] = best;
          }
        }
      },
      double(lists) / 8);

  // 3. Each query's two nearest over its probes, back in the caller's indices.
  for (size_t i = 0; i < nq; ++i) {
    match::TwoNearest best;
    best.d0 = best.d1 = UINT32_MAX;
    for (size_t p = 0; p < probe; ++p) {
      const match::TwoNearest& t = partial[i * probe + p];
      for (const auto& [idx, d] : {std::pair{t.first, t.d0}, std::pair{t.second, t.d1}}) {
        if (idx < 0 || d >= best.d1) continue;
        if (d < best.d0) {
          best.second = best.first;
          best.d1 = best.d0;
          best.first = idx;
          best.d0 = d;
        } else {
          best.second = idx;
          best.d1 = d;
        }
      }
    }
    if (best.first >= 0) best.first = ids_[size_t(best.first)];
    if (best.second >= 0) best.second = ids_[size_t(best.second)];
    out[i] = best;
  }
  return out;
}

size_t BinaryIvfIndex::memory_bytes() const {
  size_t m = centroid_blocks_.memory_bytes() + ids_.capacity() * sizeof(int32_t) +
             offsets_.capacity() * sizeof(size_t) + centroids_.size() * size_t(bytes_);
  for (const match::HammingBlocks& c : codes_) m += c.memory_bytes() + sizeof(match::HammingBlocks);
  return m;
}

double BinaryIvfIndex::imbalance() const {
  if (codes_.empty()) return 0;
  size_t largest = 0;
  for (const match::HammingBlocks& c : codes_) largest = std::max(largest, c.size());
  return double(largest) * double(codes_.size()) / double(std::max<size_t>(1, ids_.size()));
}

}  // namespace navmark::client::search
