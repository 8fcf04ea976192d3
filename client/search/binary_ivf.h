// An inverted-file index for binary descriptors: the wide-area search's approximate 2-NN
// over up to millions of reference landmarks (dissertation §4.3 asks for "one nearest-neighbour
// index over them"; the seed used FLANN). The references are clustered by binary k-means
// (bitwise majority centroids); a query is compared with every centroid and then with every
// reference of its `nprobe` nearest clusters. With nprobe = lists it is exact.
//
// Recall against exact 2-NN, build time and memory are measured by bench/bench_search_index.
#pragma once

#include <cstdint>
#include <vector>

#include "client/match/hamming_blocks.h"
#include "client/match/hamming_knn.h"
#include "common/status.h"

namespace navmark::client::search {

struct BinaryIvfOptions {
  int lists = 0;            // clusters; 0: about n / 512 (at least 1, at most 65,536)
  int train_per_list = 48;  // k-means is trained on lists * this many references
  int iterations = 8;       // k-means iterations (the assignment moves little after ~6)
  uint64_t seed = 1;        // which references seed and train the clusters
  match::PopcountKernel kernel = match::PopcountKernel::kBest;
};

class BinaryIvfIndex {
 public:
  // `n` row-major descriptors of `bytes` bytes (a multiple of 8, at most 256). Runs on all cores.
  static common::StatusOr<BinaryIvfIndex> Build(const uint8_t* refs, size_t n, int bytes,
                                                const BinaryIvfOptions& options = {});

  // The two nearest references (indices into the rows given to Build) of each query among the
  // `nprobe` clusters whose centroids are nearest to it. Runs on all cores.
  std::vector<match::TwoNearest> Search(const uint8_t* queries, size_t n_queries, int nprobe) const;

  int lists() const { return int(centroids_.size()); }
  size_t size() const { return ids_.size(); }
  // Bytes held: the clustered codes, their ids and the centroids.
  size_t memory_bytes() const;
  // Largest cluster over the mean: how unbalanced the clusters are (search time follows it).
  double imbalance() const;

 private:
  int bytes_ = 0;
  match::PopcountKernel kernel_ = match::PopcountKernel::kBest;
  match::HammingBlocks centroid_blocks_;
  std::vector<std::vector<uint64_t>> centroids_;
  std::vector<match::HammingBlocks> codes_;  // per list
  std::vector<int32_t> ids_;                 // per list, concatenated: original index of each code
  std::vector<size_t> offsets_;              // list l's ids are ids_[offsets_[l] .. offsets_[l+1])
};

}  // namespace navmark::client::search
