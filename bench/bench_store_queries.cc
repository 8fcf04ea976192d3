// Store query latency with >= 1M landmarks: "the k = 10,000 best of a tile" (p50, p99) and a
// 4-tile bounding box, beside a baseline in the same run: the same k-best answer through the
// spatial (GiST) index and a sort, as a store without the (kind, tile, NavRank) index would.
// Also the bulk write rate of LandmarkWriter for the whole synthetic set.
// With --scale-to N, the store then grows to N landmarks (more tiles of the same density, in
// the same zoom-2 partition: the worst case for partitioning) and the same tiles are queried
// again, so the two sizes are compared in one run.
// With --compare-partitions, only the bulk write is timed, into stores of all migrations, of
// those up to 0008 and up to 0007 (unpartitioned) in turn, three times each; and into a store
// of all migrations with the sort left to the server (the writer before it sorted on the
// client), the baseline of the ratios.
//   bench_store_queries [--landmarks 1000000] [--tiles-side 8] [--queries 200] [--scale-to N]
//                       [--compare-partitions]
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "bench_support.h"
#include "common/stopwatch.h"
#include "common/tiles.h"
#include "server/store/landmark_store.h"
#include "server/store/landmark_writer.h"

using namespace navmark;

namespace {

// Per-query times of each method, over the same tiles.
struct Times {
  std::vector<double> tile_ms, gist_ms, box_ms, raw_ms;
  size_t returned = 0;
};

// The k best of each tile three ways (the tile index through LandmarkStore, the same statement
// without decoding, and the baseline GiST box + sort), in a rotating order so none always goes
// first on a tile; and a 2 x 2 tile box.
Times MeasureQueries(server::store::Connection* conn, server::store::LandmarkStore* store,
                     const std::vector<common::TileId>& tiles, const common::TileId& origin,
                     int side, int k) {
  server::store::LandmarkFilter f;
  f.limit = k;
  Times tm;
  auto& [tile_ms, gist_ms, box_ms, raw_ms, returned] = tm;
  for (size_t qi = 0; qi < tiles.size(); ++qi) {
    const auto& t = tiles[qi];
    const auto b = common::TileBounds(t);
    char buf[4][32];
    std::snprintf(buf[0], 32, "%.12f", b.min_lon);
    std::snprintf(buf[1], 32, "%.12f", b.min_lat);
    std::snprintf(buf[2], 32, "%.12f", b.max_lon);
    std::snprintf(buf[3], 32, "%.12f", b.max_lat);
    // The three k-best variants run in a rotating order, so none always goes first on a tile.
    for (int m = 0; m < 3; ++m) {
      const int method = (m + static_cast<int>(qi)) % 3;
      common::Stopwatch t0;
      if (method == 0) {
        auto r = store->BestInTile(t, f);
        tile_ms.push_back(t0.Ms());
        bench::Check(r.status(), "tile query");
        returned += r->size();
      } else if (method == 1) {
        auto raw = conn->QueryPrepared(
            "lm_tile",
            {"1", "0", "0", "Infinity", std::to_string(k), std::to_string(common::PackTileId(t))},
            true);
        raw_ms.push_back(t0.Ms());
        bench::Check(raw.status(), "raw tile query");
      } else {
        auto g = conn->QueryPrepared("gist_kbest",
                                     {buf[0], buf[1], buf[2], buf[3], std::to_string(k)}, true);
        gist_ms.push_back(t0.Ms());
        bench::Check(g.status(), "gist query");
      }
    }
    // 2 x 2 tiles box (all landmarks in it, up to 100,000).
    const auto b2 =
        common::TileBounds({15, std::min<uint32_t>(t.x + 1, origin.x + side - 1), t.y + 0});
    const auto b3 = common::TileBounds({15, t.x, std::min<uint32_t>(t.y + 1, origin.y + side - 1)});
    server::store::LandmarkFilter all;
    all.limit = 100000;
    common::Stopwatch t0;
    auto bx = store->InBox({b.min_lon, b3.min_lat, b2.max_lon, b.max_lat}, all);
    box_ms.push_back(t0.Ms());
    bench::Check(bx.status(), "box query");
  }
  return tm;
}

// EXPLAIN ANALYZE of the tile statement as executed and of the baseline.
void PrintPlans(server::store::Connection* conn, server::store::LandmarkStore* store,
                const std::vector<common::TileId>& tiles, int k) {
  server::store::LandmarkFilter f;
  f.limit = k;
  auto plan = store->ExplainBestInTile(tiles[0], f);
  bench::Check(plan.status(), "explain");
  std::printf("tile index plan:\n%s\n", plan->c_str());
  const auto b = common::TileBounds(tiles[0]);
  auto g = conn->Query(
      "EXPLAIN (ANALYZE, BUFFERS) SELECT id FROM landmarks WHERE descriptor_kind = 1 "
      "AND position && ST_MakeEnvelope(" +
      std::to_string(b.min_lon) + "," + std::to_string(b.min_lat) + "," +
      std::to_string(b.max_lon) + "," + std::to_string(b.max_lat) +
      ", 4326) ORDER BY navrank DESC, id LIMIT " + std::to_string(k));
  bench::Check(g.status(), "explain gist");
  auto e =
      conn->Query("EXPLAIN (ANALYZE, BUFFERS) EXECUTE lm_tile(1, 0, 0, 'Infinity', " +
                  std::to_string(k) + ", " + std::to_string(common::PackTileId(tiles[0])) + ")");
  bench::Check(e.status(), "explain execute");
  std::printf("prepared tile statement, as executed:\n");
  for (int i = 0; i < e->rows(); ++i) std::printf("%s\n", std::string(e->Text(i, 0)).c_str());
  std::printf("baseline plan:\n");
  for (int i = 0; i < g->rows(); ++i) std::printf("%s\n", std::string(g->Text(i, 0)).c_str());
}

// The bulk write of the same synthetic set into four stores, in turn, three times each: all
// migrations with the sort left to the server (the baseline of the ratios); all migrations;
// up to 0008 (partitioned, with the abs_scale_m index 0009 dropped); up to 0007
// (unpartitioned).
int ComparePartitionedWrites(int64_t total, int side, bool incremental) {
  bench::ThrowawayPostgis pg;
  const common::TileId origin = *common::TileForLonLat(-99.4, 47.2, 15);
  server::store::WriterOptions wopt;
  if (incremental) wopt.rebuild_indexes_from = INT64_MAX;
  struct Schema {
    const char* label;
    int up_to;
    bool server_sorts;
  };
  constexpr int kAll = bench::ThrowawayPostgis::kAllMigrations;
  const Schema schemas[] = {{"all migrations, server sorts", kAll, true},
                            {"all migrations              ", kAll, false},
                            {"to 0008 (with scale index)  ", 8, false},
                            {"to 0007 (unpartitioned)     ", 7, false}};
  constexpr int kSchemas = 4;
  // Where the time goes, per schema: the client's sort, COPY, the insert, the index builds, and
  // the rest (generating the synthetic rows on the client, staging them, r_max).
  std::vector<double> rate[kSchemas], copy_s[kSchemas], insert_s[kSchemas], index_s[kSchemas],
      total_s[kSchemas], sort_s[kSchemas];
  for (int round = 0; round < 3; ++round) {
    for (int i = 0; i < kSchemas; ++i) {
      const std::string db = pg.FreshDatabase("bench_write", schemas[i].up_to);
      auto conn = server::store::Connection::Open(db);
      bench::Check(conn.status(), "connect");
      server::store::WriterOptions o = wopt;
      if (schemas[i].server_sorts) o.sort_buffer_bytes = 0;
      const common::Stopwatch t;
      const auto rep =
          bench::WriteSyntheticLandmarks(*conn, origin, side, side, total / (side * side), o);
      rate[i].push_back(rep.landmarks / (t.Ms() / 1000));
      total_s[i].push_back(t.Ms() / 1000);
      copy_s[i].push_back(rep.copy_seconds);
      sort_s[i].push_back(rep.sort_seconds);
      insert_s[i].push_back(rep.insert_seconds);
      index_s[i].push_back(rep.index_seconds);
      std::fprintf(stderr, "\r  round %d of 3", round + 1);
    }
  }
  std::fprintf(stderr, "\n");
  std::printf("bench_store_queries --compare-partitions: %lld BRISK landmarks, %s, 3 writes each\n",
              static_cast<long long>(total),
              incremental ? "indexes maintained" : "indexes built after (first load)");
  std::printf("machine: %s\n", bench::MachineLine().c_str());
  for (int i = 0; i < kSchemas; ++i) {
    const double all = bench::Median(total_s[i]), copy = bench::Median(copy_s[i]),
                 insert = bench::Median(insert_s[i]), index = bench::Median(index_s[i]),
                 sort = bench::Median(sort_s[i]);
    std::printf(
        "  %s: median %6.0f landmarks/s, %.2fx (%.2f s: client sort %.2f, COPY %.2f, insert "
        "%.2f, indexes %.2f, rest %.2f)\n",
        schemas[i].label, bench::Median(rate[i]), bench::Median(rate[i]) / bench::Median(rate[0]),
        all, sort, copy, insert, index, all - sort - copy - insert - index);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Landmark store query latency (k best of a tile, bounding box) with a baseline"};
  int64_t total = 1000000;
  int side = 8, queries = 200, k = 10000;
  app.add_option("--landmarks", total, "synthetic BRISK landmarks to store");
  app.add_option("--tiles-side", side, "landmarks spread over side x side base tiles");
  app.add_option("--queries", queries, "queries per measurement");
  app.add_option("-k", k, "landmarks per tile query");
  bool explain = false, incremental = false;
  app.add_flag(
      "--incremental", incremental,
      "maintain indexes row by row during the bulk write (the path for a non-empty store)");
  app.add_flag("--explain", explain, "print the query plans");
  int64_t scale_to = 0;
  app.add_option("--scale-to", scale_to,
                 "then grow the store to this many landmarks and time the same tile queries")
      ->check(CLI::PositiveNumber);
  bool compare_partitions = false;
  app.add_flag(
      "--compare-partitions", compare_partitions,
      "time the bulk write into stores of all migrations, up to 0008 and up to 0007, and stop");
  CLI11_PARSE(app, argc, argv);
  if (compare_partitions) return ComparePartitionedWrites(total, side, incremental);
  if (scale_to != 0 && scale_to <= total) {
    std::fprintf(stderr, "bench_store_queries: --scale-to must exceed --landmarks (%lld)\n",
                 static_cast<long long>(total));
    return 2;
  }

  bench::ThrowawayPostgis pg;
  const std::string db = pg.FreshDatabase("bench_store");
  auto conn = server::store::Connection::Open(db);
  bench::Check(conn.status(), "connect");
  // The baseline of MeasureQueries, prepared once: a growing run measures twice.
  bench::Check(
      conn->Prepare("gist_kbest",
                    "SELECT id, source_id, position, "
                    "sigma_h_m, sigma_v_m, base_tile, abs_scale_m, orientation_deg, "
                    "response, navrank, descriptor FROM landmarks WHERE descriptor_kind = 1 "
                    "AND position && ST_MakeEnvelope($1, $2, $3, $4, 4326) "
                    "ORDER BY navrank DESC, id LIMIT $5"),
      "prepare");
  const common::TileId origin = *common::TileForLonLat(-99.4, 47.2, 15);
  std::mt19937_64 rng(2);
  server::store::WriterOptions wopt;
  if (incremental) wopt.rebuild_indexes_from = INT64_MAX;
  const common::Stopwatch t_write;
  const auto wrep =
      bench::WriteSyntheticLandmarks(*conn, origin, side, side, total / (side * side), wopt);
  const double write_s = t_write.Ms() / 1000;
  total = wrep.landmarks;
  bench::Check(conn->Execute("VACUUM ANALYZE landmarks"), "analyze");

  auto store = server::store::LandmarkStore::Open(*conn);
  bench::Check(store.status(), "store");
  server::store::LandmarkFilter f;
  f.limit = k;
  std::vector<common::TileId> tiles;
  for (int q = 0; q < queries; ++q) {
    tiles.push_back({15, origin.x + static_cast<uint32_t>(rng() % side),
                     origin.y + static_cast<uint32_t>(rng() % side)});
  }
  for (int w = 0; w < 5; ++w) bench::Check(store->BestInTile(tiles[w], f).status(), "warm");
  const Times tm = MeasureQueries(&*conn, &*store, tiles, origin, side, k);
  const auto& [tile_ms, gist_ms, box_ms, raw_ms, returned] = tm;
  if (explain) PrintPlans(&*conn, &*store, tiles, k);
  auto size = conn->Query(
      "SELECT sum(pg_total_relation_size(relid)), sum(pg_relation_size(relid)) "
      "FROM pg_partition_tree('landmarks')");
  bench::Check(size.status(), "size");

  std::printf(
      "bench_store_queries: %lld BRISK landmarks over %d x %d base tiles (zoom 15), %d queries\n",
      static_cast<long long>(total), side, side, queries);
  std::printf("machine: %s\n", bench::MachineLine().c_str());
  std::printf(
      "  bulk write (LandmarkWriter, COPY binary + sorted insert, %s): %.0f landmarks/s "
      "(%.1f s, of which COPY %.1f s)\n",
      wrep.rebuilt_indexes ? "indexes built after" : "indexes maintained", total / write_s, write_s,
      wrep.copy_seconds);
  std::printf("  store size: %.1f MB total, %.0f bytes per landmark (heap %.0f)\n",
              size->Double(0, 0) / 1e6, size->Double(0, 0) / total, size->Double(0, 1) / total);
  std::printf(
      "  k = %d best of a tile (tile index)   : p50 %7.2f ms  p99 %7.2f ms  (%zu "
      "landmarks/query)\n",
      k, bench::Percentile(tile_ms, 50), bench::Percentile(tile_ms, 99), returned / tiles.size());
  std::printf("  same, rows not decoded into LandmarkSet : p50 %7.2f ms\n",
              bench::Percentile(raw_ms, 50));
  std::printf("  baseline: GiST box + sort, same k      : p50 %7.2f ms  p99 %7.2f ms\n",
              bench::Percentile(gist_ms, 50), bench::Percentile(gist_ms, 99));
  std::printf("  speed-up of the tile index (p50)       : %.1fx\n",
              bench::Percentile(gist_ms, 50) / bench::Percentile(tile_ms, 50));
  std::printf("  bounding box of 4 tiles (all in it)    : p50 %7.2f ms  p99 %7.2f ms\n",
              bench::Percentile(box_ms, 50), bench::Percentile(box_ms, 99));
  if (scale_to == 0) return 0;

  // The same density over more tiles: blocks of side x side east of the first, each its own
  // source, written into the non-empty store (indexes maintained row by row).
  const int64_t per_tile = total / (side * side);
  const common::Stopwatch t_grow;
  int64_t grown = total;
  const int64_t blocks = std::max<int64_t>(1, std::llround(double(scale_to - total) / total));
  for (int block = 1; block <= blocks; ++block) {
    const common::TileId o{15, origin.x + static_cast<uint32_t>(block * side), origin.y};
    grown +=
        bench::WriteSyntheticLandmarks(*conn, o, side, side, per_tile, {}, 1 + block).landmarks;
    std::fprintf(stderr, "\r  growing the store: %lld of about %lld landmarks",
                 static_cast<long long>(grown), static_cast<long long>(scale_to));
  }
  std::fprintf(stderr, "\n");
  const double grow_s = t_grow.Ms() / 1000;
  bench::Check(conn->Execute("VACUUM ANALYZE landmarks"), "analyze");
  for (int w = 0; w < 5; ++w) bench::Check(store->BestInTile(tiles[w], f).status(), "warm");
  const Times big = MeasureQueries(&*conn, &*store, tiles, origin, side, k);
  if (explain) PrintPlans(&*conn, &*store, tiles, k);
  std::printf(
      "grown to %lld landmarks (%.0f landmarks/s into the non-empty store), same %d tiles:\n",
      static_cast<long long>(grown), (grown - total) / grow_s, queries);
  std::printf("  k = %d best of a tile (tile index)   : p50 %7.2f ms  p99 %7.2f ms\n", k,
              bench::Percentile(big.tile_ms, 50), bench::Percentile(big.tile_ms, 99));
  std::printf("  p50 at %lld / p50 at %lld           : %.2fx (goal: within 1.5x)\n",
              static_cast<long long>(grown), static_cast<long long>(total),
              bench::Percentile(big.tile_ms, 50) / bench::Percentile(tile_ms, 50));
  std::printf("  baseline GiST + sort at %lld: p50 %7.2f ms (%.2fx of its p50 at %lld)\n",
              static_cast<long long>(grown), bench::Percentile(big.gist_ms, 50),
              bench::Percentile(big.gist_ms, 50) / bench::Percentile(gist_ms, 50),
              static_cast<long long>(total));
  return 0;
}
