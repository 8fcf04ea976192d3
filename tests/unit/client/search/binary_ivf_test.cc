// The blocked Hamming layout scores exactly what the row-major exact search scores, and the
// inverted-file index is exact when it probes every list and finds planted neighbours of
// clustered data when it probes a few.
#include "client/search/binary_ivf.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "client/match/hamming_blocks.h"

namespace navmark::client::search {
namespace {

cv::Mat Random(int rows, int bytes, uint64_t seed) {
  cv::Mat m(rows, bytes, CV_8U);
  cv::RNG rng(seed);
  rng.fill(m, cv::RNG::UNIFORM, 0, 256);
  return m;
}

// `row` with `bits` distinct random bits flipped.
void Flip(uint8_t* row, int bytes, int bits, cv::RNG& rng) {
  std::vector<int> idx(size_t(bytes) * 8);
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = int(i);
  for (int i = 0; i < bits; ++i) {
    std::swap(idx[size_t(i)], idx[size_t(i) + size_t(rng.uniform(0, int(idx.size()) - i))]);
    row[idx[size_t(i)] / 8] ^= uint8_t(1u << (idx[size_t(i)] % 8));
  }
}

class Blocks : public ::testing::TestWithParam<std::tuple<int, match::PopcountKernel>> {};

TEST_P(Blocks, ScoresWhatExactSearchScores) {
  const auto [bytes, kernel] = GetParam();
  // 1,003 references: the last block is partly empty, and empty lanes must never win.
  const cv::Mat r = Random(1003, bytes, 7), q = Random(200, bytes, 8);
  const match::HammingBlocks blocks(r.data, size_t(r.rows), bytes);
  ASSERT_EQ(blocks.size(), 1003u);
  std::vector<uint8_t> back(static_cast<size_t>(bytes), 0);
  blocks.Row(1002, back.data());
  EXPECT_EQ(0, std::memcmp(back.data(), r.ptr(1002), size_t(bytes)));
  const auto exact = match::ExactTwoNearest(q.data, size_t(q.rows), r.data, size_t(r.rows), bytes);
  std::vector<uint32_t> all(blocks.size());
  for (int i = 0; i < q.rows; ++i) {
    match::TwoNearest best;
    best.d0 = best.d1 = UINT32_MAX;
    blocks.ScanTwoNearest(reinterpret_cast<const uint64_t*>(q.ptr(i)), &best, 0, kernel);
    EXPECT_EQ(best.d0, exact[size_t(i)].d0) << i;
    EXPECT_EQ(best.d1, exact[size_t(i)].d1) << i;
    EXPECT_EQ(best.first, exact[size_t(i)].first) << i;
    blocks.Distances(reinterpret_cast<const uint64_t*>(q.ptr(i)), all.data(), kernel);
    EXPECT_EQ(*std::min_element(all.begin(), all.end()), exact[size_t(i)].d0);
    EXPECT_EQ(all[size_t(exact[size_t(i)].second)], exact[size_t(i)].d1);
  }
}

INSTANTIATE_TEST_SUITE_P(SizesAndKernels, Blocks,
                         ::testing::Combine(::testing::Values(64, 32, 24),
                                            ::testing::Values(match::PopcountKernel::kPortable,
                                                              match::PopcountKernel::kPopcnt,
                                                              match::PopcountKernel::kAvx512)));

TEST(BinaryIvf, ProbingEveryListIsExact) {
  const int bytes = 64;
  const cv::Mat r = Random(5000, bytes, 1), q = Random(300, bytes, 2);
  BinaryIvfOptions o;
  o.lists = 37;
  auto index = BinaryIvfIndex::Build(r.data, size_t(r.rows), bytes, o);
  ASSERT_TRUE(index.ok()) << index.status().message();
  EXPECT_EQ(index->lists(), 37);
  EXPECT_EQ(index->size(), 5000u);
  const auto exact = match::ExactTwoNearest(q.data, size_t(q.rows), r.data, size_t(r.rows), bytes);
  const auto ivf = index->Search(q.data, size_t(q.rows), 37);
  for (int i = 0; i < q.rows; ++i) {
    EXPECT_EQ(ivf[size_t(i)].d0, exact[size_t(i)].d0) << i;
    EXPECT_EQ(ivf[size_t(i)].d1, exact[size_t(i)].d1) << i;
    // Indices are the caller's: their distances are the reported ones.
    const auto one = match::ExactTwoNearest(q.ptr(i), 1, r.ptr(ivf[size_t(i)].first), 1, bytes);
    EXPECT_EQ(one[0].d0, ivf[size_t(i)].d0);
  }
}

// Clustered references, and queries that are noisy copies of some of them: the index probing
// 4 of 64 lists must find the planted nearest neighbour of almost every query.
TEST(BinaryIvf, FindsPlantedNeighboursOfClusteredData) {
  const int bytes = 64, clusters = 64, per = 250;
  cv::RNG rng(3);
  const cv::Mat centres = Random(clusters, bytes, 4);
  cv::Mat r(clusters * per, bytes, CV_8U);
  for (int i = 0; i < r.rows; ++i) {
    centres.row(i % clusters).copyTo(r.row(i));
    Flip(r.ptr(i), bytes, 100, rng);
  }
  cv::Mat q(1000, bytes, CV_8U);
  std::vector<int> planted(size_t(q.rows));
  for (int i = 0; i < q.rows; ++i) {
    planted[size_t(i)] = rng.uniform(0, r.rows);
    r.row(planted[size_t(i)]).copyTo(q.row(i));
    Flip(q.ptr(i), bytes, 30, rng);
  }
  BinaryIvfOptions o;
  o.lists = clusters;
  auto index = BinaryIvfIndex::Build(r.data, size_t(r.rows), bytes, o);
  ASSERT_TRUE(index.ok());
  EXPECT_LT(index->imbalance(), 4.0);  // 64 would be one list holding everything
  const auto ivf = index->Search(q.data, size_t(q.rows), 4);
  int found = 0;
  for (int i = 0; i < q.rows; ++i) found += ivf[size_t(i)].first == planted[size_t(i)];
  EXPECT_GE(found, 990) << "of 1000";
  // A random partition (no training) finds far fewer with the same probes: the clustering is
  // what makes 4 probes enough.
  BinaryIvfOptions untrained = o;
  untrained.iterations = 0;
  untrained.train_per_list = 1;
  auto rough = BinaryIvfIndex::Build(r.data, size_t(r.rows), bytes, untrained);
  ASSERT_TRUE(rough.ok());
  const auto rough_nn = rough->Search(q.data, size_t(q.rows), 1);
  int rough_found = 0;
  for (int i = 0; i < q.rows; ++i) rough_found += rough_nn[size_t(i)].first == planted[size_t(i)];
  EXPECT_LT(rough_found, found);
}

TEST(BinaryIvf, SameSeedSameIndex) {
  const cv::Mat r = Random(3000, 32, 5), q = Random(100, 32, 6);
  auto a = BinaryIvfIndex::Build(r.data, size_t(r.rows), 32);
  auto b = BinaryIvfIndex::Build(r.data, size_t(r.rows), 32);
  ASSERT_TRUE(a.ok() && b.ok());
  const auto na = a->Search(q.data, size_t(q.rows), 2), nb = b->Search(q.data, size_t(q.rows), 2);
  for (size_t i = 0; i < na.size(); ++i) {
    EXPECT_EQ(na[i].first, nb[i].first);
    EXPECT_EQ(na[i].d1, nb[i].d1);
  }
}

TEST(BinaryIvf, RefusesWhatItCannotIndex) {
  const cv::Mat r = Random(10, 64, 1);
  auto odd = BinaryIvfIndex::Build(r.data, 10, 20);
  ASSERT_FALSE(odd.ok());
  EXPECT_NE(odd.status().message().find("multiple of 8"), std::string::npos);
  auto none = BinaryIvfIndex::Build(r.data, 0, 64);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("no references"), std::string::npos);
  BinaryIvfOptions bad;
  bad.iterations = -1;
  EXPECT_FALSE(BinaryIvfIndex::Build(r.data, 10, 64, bad).ok());
  // More lists than references: one list per reference at most.
  BinaryIvfOptions many;
  many.lists = 100;
  auto capped = BinaryIvfIndex::Build(r.data, 10, 64, many);
  ASSERT_TRUE(capped.ok());
  EXPECT_EQ(capped->lists(), 10);
}

}  // namespace
}  // namespace navmark::client::search
