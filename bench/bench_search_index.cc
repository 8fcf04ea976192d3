// Two-nearest-neighbour search for the wide-area search (§4.3): k reference BRISK descriptors
// from an orthoimage, j query descriptors from a warped, blurred, noisy view of part of it.
// Compares, in one run: exact search (row-major, and blocked), OpenCV's brute force, FLANN
// (hierarchical clustering; LSH with --lsh), FAISS's binary IVF (when built with FAISS) and
// NavMark's binary IVF at several probe counts. Reports build time, search time (median),
// recall against exact 2-NN, the share of eq. 83's vote weight kept, and memory.
//
//   navmark world --out /tmp/world.tif        # a 40 x 40 km orthoimage, ~1.5 M BRISK
//   build/bin/bench_search_index --ortho /tmp/world.tif --k 1000000 --j 5000
#include <gdal_priv.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <flann/flann.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "bench_features.h"
#include "bench_support.h"
#include "client/match/hamming_blocks.h"
#include "client/match/hamming_knn.h"
#include "client/search/binary_ivf.h"
#include "common/stopwatch.h"
#include "geodata/image_source.h"
#ifdef NAVMARK_HAVE_FAISS
#include <faiss/IndexBinaryFlat.h>
#include <faiss/IndexBinaryIVF.h>
#endif

using namespace navmark;
using client::match::TwoNearest;

namespace {

struct Quality {
  double recall1 = 0;       // first neighbour at the exact first distance
  double recall2 = 0;       // both distances exact
  double weight_kept = 0;   // eq. 83 weight of queries whose nearest is the exact nearest
  double weight_error = 0;  // mean |w - w_exact|
};

double Weight(const TwoNearest& m) {
  return m.first < 0 || m.second < 0 || m.d1 == 0 ? 0.0 : 1.0 - double(m.d0) / double(m.d1);
}

Quality Compare(const std::vector<TwoNearest>& a, const std::vector<TwoNearest>& exact) {
  Quality q;
  double wsum = 0;
  for (size_t i = 0; i < exact.size(); ++i) {
    const bool one = a[i].d0 == exact[i].d0;
    q.recall1 += one;
    q.recall2 += one && a[i].d1 == exact[i].d1;
    const double we = Weight(exact[i]);
    wsum += we;
    if (one) q.weight_kept += we;
    q.weight_error += std::abs(Weight(a[i]) - we);
  }
  const double n = double(std::max<size_t>(1, exact.size()));
  q.recall1 /= n;
  q.recall2 /= n;
  q.weight_kept = wsum > 0 ? q.weight_kept / wsum : 0;
  q.weight_error /= n;
  return q;
}

void Row(const std::string& name, double build_s, double search_ms, const Quality& q, double mem_mb,
         double exact_ms) {
  std::printf("| %-34s | %8.2f | %10.1f | %7.1fx | %6.3f | %6.3f | %6.3f | %6.3f | %7.0f |\n",
              name.c_str(), build_s, search_ms, exact_ms / search_ms, q.recall1, q.recall2,
              q.weight_kept, q.weight_error, mem_mb);
  std::fflush(stdout);
}

template <typename F>
double MedianMs(int reps, F&& f) {
  std::vector<double> t;
  for (int r = 0; r < reps; ++r) {
    const common::Stopwatch t0;
    f();
    t.push_back(t0.Ms());
  }
  return bench::Median(t);
}

std::vector<TwoNearest> FromFlann(const flann::Matrix<size_t>& idx,
                                  const flann::Matrix<unsigned int>& dist, size_t n) {
  std::vector<TwoNearest> out(n);
  for (size_t i = 0; i < n; ++i) {
    out[i].first = int32_t(idx[i][0]);
    out[i].second = int32_t(idx[i][1]);
    out[i].d0 = dist[i][0];
    out[i].d1 = dist[i][1];
  }
  return out;
}

// What every measurement compares against: the references, one frame's queries and their
// exact two nearest neighbours.
struct Setup {
  const uint8_t* R = nullptr;  // k references, 64 B each
  const uint8_t* Q = nullptr;  // j queries
  size_t k = 0, j = 0;
  int reps = 3;
  std::vector<TwoNearest> exact;
  double exact_ms = 0;
};

// Queries: a 1500 px window rotated 8 deg, scaled 1.07, blurred and noisy (a frame's view).
cv::Mat FrameLikeView(const cv::Mat& grey, int* win_out) {
  std::mt19937 rng(7);
  const int win = std::min({1500, grey.cols, grey.rows});
  const int x0 = std::uniform_int_distribution<int>(0, grey.cols - win)(rng);
  const int y0 = std::uniform_int_distribution<int>(0, grey.rows - win)(rng);
  cv::Mat view;
  const cv::Mat rot = cv::getRotationMatrix2D(cv::Point2f(win / 2.f, win / 2.f), 8, 1.07);
  cv::warpAffine(grey(cv::Rect(x0, y0, win, win)), view, rot, cv::Size(win, win));
  cv::GaussianBlur(view, view, cv::Size(0, 0), 0.8);
  cv::Mat noise(view.size(), CV_16S);
  cv::randn(noise, 0, 3);
  view.convertTo(view, CV_16S);
  view += noise;
  view.convertTo(view, CV_8U);
  *win_out = win;
  return view;
}

void PrintHeader() {
  std::printf("| %-34s | %8s | %10s | %8s | %6s | %6s | %6s | %6s | %7s |\n", "method", "build s",
              "search ms", "speed-up", "rec@1", "2-NN", "w kept", "|dw|", "mem MB");
  std::printf("|%s|%s|%s|%s|%s|%s|%s|%s|%s|\n", std::string(36, '-').c_str(),
              std::string(10, '-').c_str(), std::string(12, '-').c_str(),
              std::string(10, '-').c_str(), std::string(8, '-').c_str(),
              std::string(8, '-').c_str(), std::string(8, '-').c_str(), std::string(8, '-').c_str(),
              std::string(9, '-').c_str());
}

// Exact search over the word-interleaved blocks the IVF lists use.
void MeasureBlocked(const Setup& su) {
  const auto [R, Q, k, j] = std::tuple(su.R, su.Q, su.k, su.j);
  common::Stopwatch t0;
  const client::match::HammingBlocks blocks(R, k, 64);
  const double build = t0.Ms() / 1000;
  std::vector<TwoNearest> nn(j);
  const double ms = MedianMs(1, [&] {
    cv::parallel_for_(cv::Range(0, int(j)), [&](const cv::Range& r) {
      for (int i = r.start; i < r.end; ++i) {
        TwoNearest b;
        b.d0 = b.d1 = UINT32_MAX;
        blocks.ScanTwoNearest(reinterpret_cast<const uint64_t*>(Q + size_t(i) * 64), &b);
        nn[size_t(i)] = b;
      }
    });
  });
  Row("exact, blocked (AVX-512 lanes)", build, ms, Compare(nn, su.exact),
      double(blocks.memory_bytes()) / 1e6, su.exact_ms);
}

// OpenCV brute force on 500 queries and at most 200,000 references (its matcher refuses more
// than 2^18 in one set), scaled to j x k pairs; recall against exact on that subset.
void MeasureOpenCv(const Setup& su, const bench::Features& ref, const bench::Features& qf) {
  const auto [R, Q, k, j] = std::tuple(su.R, su.Q, su.k, su.j);
  const size_t sub = std::min<size_t>(500, j), subr = std::min<size_t>(200000, k);
  cv::BFMatcher bf(cv::NORM_HAMMING);
  std::vector<std::vector<cv::DMatch>> m;
  const double ms = MedianMs(1, [&] {
    bf.knnMatch(qf.desc.rowRange(0, int(sub)), ref.desc.rowRange(0, int(subr)), m, 2);
  });
  std::vector<TwoNearest> nn(sub);
  for (size_t i = 0; i < sub; ++i) {
    nn[i] = {m[i][0].trainIdx, m[i][1].trainIdx, uint32_t(m[i][0].distance),
             uint32_t(m[i][1].distance)};
  }
  Row("OpenCV BFMatcher (subset, scaled)", 0, ms * double(j) * double(k) / double(sub * subr),
      Compare(nn, client::match::ExactTwoNearest(Q, sub, R, subr, 64)), double(k) * 64 / 1e6,
      su.exact_ms);
}

// FLANN's hierarchical clustering (and LSH with --lsh).
void MeasureFlann(const Setup& su, bool lsh) {
  const auto [R, Q, k, j] = std::tuple(su.R, su.Q, su.k, su.j);
  const int reps = su.reps;
  common::Stopwatch t0;
  flann::Matrix<unsigned char> fr(const_cast<uint8_t*>(R), k, 64);
  flann::Matrix<unsigned char> fq(const_cast<uint8_t*>(Q), j, 64);
  std::vector<size_t> fidx(j * 2);
  std::vector<unsigned int> fdist(j * 2);
  flann::Matrix<size_t> mi(fidx.data(), j, 2);
  flann::Matrix<unsigned int> md(fdist.data(), j, 2);
  for (int checks : {64, 256}) {
    t0.Restart();
    flann::Index<flann::Hamming<unsigned char>> index(
        fr, flann::HierarchicalClusteringIndexParams(32, flann::FLANN_CENTERS_RANDOM, 4, 100));
    index.buildIndex();
    const double build = t0.Ms() / 1000;
    flann::SearchParams sp(checks);
    sp.cores = 0;
    const double ms = MedianMs(reps, [&] { index.knnSearch(fq, mi, md, 2, sp); });
    Row("FLANN hierarchical 4 trees, checks " + std::to_string(checks), build, ms,
        Compare(FromFlann(mi, md, j), su.exact), double(index.usedMemory() + k * 64) / 1e6,
        su.exact_ms);
  }
  if (lsh) {
    t0.Restart();
    flann::Index<flann::Hamming<unsigned char>> index(fr, flann::LshIndexParams(12, 20, 2));
    index.buildIndex();
    const double build = t0.Ms() / 1000;
    flann::SearchParams sp(-1);
    sp.cores = 0;
    const double ms = MedianMs(reps, [&] { index.knnSearch(fq, mi, md, 2, sp); });
    Row("FLANN LSH 12 tables, key 20, probe 2", build, ms, Compare(FromFlann(mi, md, j), su.exact),
        double(index.usedMemory() + k * 64) / 1e6, su.exact_ms);
  }
}

#ifdef NAVMARK_HAVE_FAISS
// FAISS's binary IVF with as many lists and as much training as NavMark's.
void MeasureFaiss(const Setup& su) {
  const auto [R, Q, k, j] = std::tuple(su.R, su.Q, su.k, su.j);
  const int reps = su.reps;
  common::Stopwatch t0;
  const int nlist = int(std::max<size_t>(1, k / 512));
  t0.Restart();
  faiss::IndexBinaryFlat quantizer(512);
  faiss::IndexBinaryIVF ivf(&quantizer, 512, size_t(nlist));
  // FAISS trains on what it is given: the same 48 per list NavMark's IVF trains on.
  const size_t train = std::min(k, size_t(nlist) * 48);
  ivf.train(faiss::IndexBinary::idx_t(train), R);
  ivf.add(faiss::IndexBinary::idx_t(k), R);
  const double build = t0.Ms() / 1000;
  for (int np : {4, 16}) {
    ivf.nprobe = size_t(np);
    std::vector<int32_t> fd(j * 2);
    std::vector<faiss::IndexBinary::idx_t> fl(j * 2);
    const double ms = MedianMs(
        reps, [&] { ivf.search(faiss::IndexBinary::idx_t(j), Q, 2, fd.data(), fl.data()); });
    std::vector<TwoNearest> nn(j);
    for (size_t i = 0; i < j; ++i) {
      nn[i] = {int32_t(fl[2 * i]), int32_t(fl[2 * i + 1]), uint32_t(fd[2 * i]),
               uint32_t(fd[2 * i + 1])};
    }
    Row("FAISS IndexBinaryIVF " + std::to_string(nlist) + " lists, nprobe " + std::to_string(np),
        build, ms, Compare(nn, su.exact), double(k) * (64 + 8) / 1e6, su.exact_ms);
  }
}
#endif

// NavMark's binary IVF at each probe count.
void MeasureNavMarkIvf(const Setup& su, int lists, const std::vector<int>& probes) {
  const auto [R, Q, k, j] = std::tuple(su.R, su.Q, su.k, su.j);
  const int reps = su.reps;
  common::Stopwatch t0;
  client::search::BinaryIvfOptions o;
  o.lists = lists;
  auto ivf = client::search::BinaryIvfIndex::Build(R, k, 64, o);
  bench::Check(ivf.status(), "build the index");
  const double build = t0.Ms() / 1000;
  for (int np : probes) {
    std::vector<TwoNearest> nn;
    const double ms = MedianMs(reps, [&] { nn = ivf->Search(Q, j, np); });
    Row("NavMark IVF " + std::to_string(ivf->lists()) + " lists, nprobe " + std::to_string(np),
        build, ms, Compare(nn, su.exact), double(ivf->memory_bytes()) / 1e6, su.exact_ms);
  }
  std::printf(
      "\nNavMark IVF: largest list %.1fx the mean. rec@1: share of queries whose nearest "
      "distance is exact; 2-NN: both distances exact; w kept: share of eq. 83's vote "
      "weight on queries whose nearest is exact; |dw|: mean weight error.\n",
      ivf->imbalance());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"2-NN index benchmark for the wide-area search (exact, FLANN, FAISS, NavMark IVF)"};
  std::string ortho;
  size_t k = 1000000, j = 5000;
  int reps = 3, lists = 0;
  std::vector<int> probes = {4, 8, 16, 32};
  bool lsh = false, only_ivf = false;
  int threshold = 30;
  app.add_option("--ortho", ortho, "orthoimage the references and queries come from")->required();
  app.add_option("--k", k, "reference descriptors (strongest by response)");
  app.add_option("--j", j, "query descriptors per search (one frame)");
  app.add_option("--reps", reps, "repetitions of each timed search (median reported)");
  app.add_option("--lists", lists, "NavMark IVF clusters (0: about k / 512)");
  app.add_option("--nprobe", probes, "NavMark IVF probe counts to measure");
  app.add_option("--brisk-threshold", threshold,
                 "BRISK FAST threshold (30: OpenCV's and ingest's default; lower finds more)");
  app.add_flag("--only-ivf", only_ivf, "exact and NavMark's IVF only (for tuning)");
  app.add_flag("--lsh", lsh, "also FLANN's LSH (its build takes minutes for 1 M)");
  CLI11_PARSE(app, argc, argv);

  GDALAllRegister();
  GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(ortho.c_str(), GA_ReadOnly));
  if (!ds) {
    std::fprintf(stderr, "bench_search_index: cannot open %s\n", ortho.c_str());
    return 1;
  }
  auto src = geodata::ImageSource::Open(*ds, 0, ortho);
  bench::Check(src.status(), "open " + ortho);
  cv::Mat grey, mask;
  bench::Check(src->Read({0, 0, ds->GetRasterXSize(), ds->GetRasterYSize()}, &grey, &mask), "read");
  GDALClose(ds);
  const common::Stopwatch t0;
  const bench::Features ref = bench::DetectTiled(grey, k, threshold);
  std::printf("%s\nreferences: %zu BRISK (64 B) from %s (%dx%d), detected in %.1f s\n",
              bench::MachineLine().c_str(), ref.kp.size(), ortho.c_str(), grey.cols, grey.rows,
              t0.Ms() / 1000);
  int win = 0;
  const bench::Features qf = bench::DetectTiled(FrameLikeView(grey, &win), j, threshold);
  Setup su;
  su.R = ref.desc.data;
  su.Q = qf.desc.data;
  su.k = ref.kp.size();
  su.j = qf.kp.size();
  su.reps = reps;
  std::printf("queries: %zu BRISK from a warped %d px window; %zu x %zu = %.2g pairs\n\n", su.j,
              win, su.j, su.k, double(su.j) * double(su.k));
  PrintHeader();
  su.exact_ms =
      MedianMs(1, [&] { su.exact = client::match::ExactTwoNearest(su.Q, su.j, su.R, su.k, 64); });
  Row("exact, row-major (baseline)", 0, su.exact_ms, Compare(su.exact, su.exact),
      double(su.k) * 64 / 1e6, su.exact_ms);
  if (!only_ivf) {
    MeasureBlocked(su);
    MeasureOpenCv(su, ref, qf);
    MeasureFlann(su, lsh);
#ifdef NAVMARK_HAVE_FAISS
    MeasureFaiss(su);
#endif
  }
  MeasureNavMarkIvf(su, lists, probes);
  return 0;
}
