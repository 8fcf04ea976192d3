// Post-flight upload cost in a partitioned store: the time to apply one batch of observation
// counts (ApplyObservationBatch, as UploadBatch runs it) and to recompute NavRank afterwards,
// in a store of all migrations (landmarks partitioned by tile range) beside the baseline of an
// unpartitioned one (migrations up to 0007), in one run. Lookups by landmark id cannot be pruned
// to one partition, so this is where partitioning costs most. The two stores hold the same
// synthetic landmarks (same ids), receive the same batches, and take turns, so a noisy machine
// slows both alike.
//   bench_uploads [--landmarks 1000000] [--batches 200] [--batch-size 400]
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <memory>
#include <random>
#include <unordered_set>
#include <vector>

#include "bench_support.h"
#include "common/stopwatch.h"
#include "server/store/navrank_update.h"
#include "server/store/observations.h"

using namespace navmark;

namespace {

// `n` distinct ids of 1..max_id with plausible counts: every landmark queried, some inliers,
// fewer outliers.
v1::LandmarkCounts RandomBatch(std::mt19937_64& rng, int64_t max_id, int n) {
  std::unordered_set<int64_t> ids;
  std::uniform_int_distribution<int64_t> id(1, max_id);
  while (static_cast<int>(ids.size()) < n) ids.insert(id(rng));
  v1::LandmarkCounts c;
  for (int64_t i : ids) {
    const uint32_t q = 1 + static_cast<uint32_t>(rng() % 50);
    const uint32_t in = static_cast<uint32_t>(rng() % (q + 1));
    c.add_landmark_id(i);
    c.add_queried(q);
    c.add_inliers(in);
    c.add_outliers(static_cast<uint32_t>(rng() % (q - in + 1)));
  }
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Upload batches and the NavRank recompute, partitioned store against unpartitioned"};
  int64_t total = 1000000;
  int batches = 200, batch_size = 400, side = 8;
  app.add_option("--landmarks", total, "synthetic BRISK landmarks in each store");
  app.add_option("--batches", batches, "upload batches applied to each store");
  app.add_option("--batch-size", batch_size, "landmarks per batch (the client sends 400)");
  CLI11_PARSE(app, argc, argv);
  if (total < batch_size || batches < 1 || batch_size < 1) {
    std::fprintf(stderr,
                 "bench_uploads: need --batches >= 1 and --landmarks >= --batch-size >= 1\n");
    return 2;
  }

  bench::ThrowawayPostgis pg;
  const common::TileId origin = *common::TileForLonLat(-99.4, 47.2, 15);
  struct Store {
    const char* label = "";
    int up_to = 0;
    std::unique_ptr<server::store::Connection> conn;
    std::vector<double> batch_ms;
    double recompute_s = 0;
    int64_t reranked = 0;
  };
  Store stores[2];
  stores[0].label = "partitioned (all migrations)";
  stores[0].up_to = bench::ThrowawayPostgis::kAllMigrations;
  stores[1].label = "unpartitioned (to 0007)     ";
  stores[1].up_to = 7;
  int64_t max_id = 0;
  for (auto& s : stores) {
    const std::string db =
        pg.FreshDatabase(s.up_to == 7 ? "bench_up_flat" : "bench_up_part", s.up_to);
    auto conn = server::store::Connection::Open(db);
    bench::Check(conn.status(), "connect");
    s.conn = std::make_unique<server::store::Connection>(std::move(*conn));
    bench::WriteSyntheticLandmarks(*s.conn, origin, side, side, total / (side * side));
    bench::Check(s.conn->Execute("VACUUM ANALYZE"), "analyze");
    auto ids = s.conn->Query("SELECT min(id), max(id) FROM landmarks");
    bench::Check(ids.status(), "ids");
    if (ids->Int(0, 0) != 1 || (max_id != 0 && ids->Int(0, 1) != max_id)) {
      bench::Check(common::Internal("the two stores do not hold the same ids"), "ids");
    }
    max_id = ids->Int(0, 1);
  }

  std::mt19937_64 rng(7);
  for (int b = 0; b < batches; ++b) {
    const v1::LandmarkCounts counts = RandomBatch(rng, max_id, batch_size);
    const std::string checksum = "bench-" + std::to_string(b);
    for (int turn = 0; turn < 2; ++turn) {
      Store& s = stores[(b + turn) % 2];  // each goes first every other batch
      const common::Stopwatch t;
      auto outcome = server::store::ApplyObservationBatch(
          *s.conn, "bench-flight", static_cast<uint32_t>(b), checksum, counts);
      bench::Check(outcome.status(), "upload batch");
      if (*outcome != server::store::BatchOutcome::kApplied) {
        bench::Check(common::Internal("a new batch was not applied"), "upload batch");
      }
      s.batch_ms.push_back(t.Ms());
    }
    if (b % 20 == 0) std::fprintf(stderr, "\r  batch %d of %d", b + 1, batches);
  }
  std::fprintf(stderr, "\n");
  for (auto& s : stores) {
    const common::Stopwatch t;
    auto n = server::store::RecomputeNavRank(*s.conn, false, common::NavRankThresholds{});
    bench::Check(n.status(), "NavRank recompute");
    s.recompute_s = t.Seconds();
    s.reranked = *n;
  }
  if (stores[0].reranked != stores[1].reranked) {
    bench::Check(common::Internal("the two stores re-ranked different counts"), "recompute");
  }

  std::printf("bench_uploads: %lld BRISK landmarks per store, %d batches of %d landmarks each\n",
              static_cast<long long>(max_id), batches, batch_size);
  std::printf("machine: %s\n", bench::MachineLine().c_str());
  for (const auto& s : stores) {
    std::printf("  %s: batch p50 %6.2f ms  p99 %6.2f ms; NavRank recompute %.2f s (%lld changed)\n",
                s.label, bench::Median(s.batch_ms), bench::Percentile(s.batch_ms, 99),
                s.recompute_s, static_cast<long long>(s.reranked));
  }
  std::printf("  ratio partitioned / unpartitioned: batch p50 %.2fx, recompute %.2fx\n",
              bench::Median(stores[0].batch_ms) / bench::Median(stores[1].batch_ms),
              stores[0].recompute_s / stores[1].recompute_s);
  return 0;
}
