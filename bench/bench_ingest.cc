// Ingest throughput: landmarks/s for feature extraction and for the database write, measured
// separately (medians over repeats), beside a baseline writer in the same run: one prepared
// INSERT per landmark in one transaction, the obvious implementation COPY replaces.
//   bench_ingest RASTER [--dem DEM] [--detector brisk] [--repeat 3]
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>

#include "bench_support.h"
#include "common/stopwatch.h"
#include "server/ingest/ingest.h"

using namespace navmark;

int main(int argc, char** argv) {
  CLI::App app{
      "Ingest throughput (extraction and database write) against a per-row INSERT baseline"};
  server::ingest::IngestOptions o;
  std::string detector = "brisk";
  int repeat = 3;
  app.add_option("raster", o.raster, "orthoimage")->required();
  app.add_option("--dem", o.dem, "DEM");
  app.add_option("--detector", detector, "brisk, orb, akaze, sift");
  app.add_option("--band", o.band, "band (default automatic)");
  app.add_option("--repeat", repeat, "repeats (median reported)");
  CLI11_PARSE(app, argc, argv);
  auto kind = common::ParseDescriptorKind(detector);
  bench::Check(kind.status(), "detector");
  o.kind = *kind;

  bench::ThrowawayPostgis pg;
  std::vector<double> extract_rate, write_rate, total;
  int64_t n = 0;
  std::string last_db;
  for (int r = 0; r < repeat; ++r) {
    last_db = pg.FreshDatabase("bench_ingest");
    auto conn = server::store::Connection::Open(last_db);
    bench::Check(conn.status(), "connect");
    auto rep = server::ingest::Ingest(*conn, o);
    bench::Check(rep.status(), "ingest");
    n = rep->landmarks;
    extract_rate.push_back(n / rep->extract_seconds);
    write_rate.push_back(n / rep->write_seconds);
    total.push_back(rep->total_seconds);
  }

  // Baseline: the same rows, one prepared INSERT each, text parameters, one transaction.
  auto src = server::store::Connection::Open(last_db);
  bench::Check(src.status(), "connect");
  const int64_t limit = std::min<int64_t>(n, 50000);
  auto rows = src->Query(
      "SELECT ST_X(position), ST_Y(position), ST_Z(position), sigma_h_m, sigma_v_m, base_tile, "
      "abs_scale_m, orientation_deg, response, navrank, descriptor FROM landmarks LIMIT " +
      std::to_string(limit));
  bench::Check(rows.status(), "read back");
  const std::string base_db = pg.FreshDatabase("bench_baseline");
  auto dst = server::store::Connection::Open(base_db);
  bench::Check(dst.status(), "connect");
  bench::InsertSyntheticSource(*dst, 1);
  bench::Check(dst->Prepare("ins",
                            "INSERT INTO landmarks (source_id, descriptor_kind, position, "
                            "sigma_h_m, sigma_v_m, base_tile, abs_scale_m, orientation_deg, "
                            "response, navrank, descriptor) VALUES (1, $1, "
                            "ST_SetSRID(ST_MakePoint($2, $3, $4), 4326), $5, $6, $7, $8, "
                            "$9, $10, $11, $12)"),
               "prepare");
  const common::Stopwatch t0;
  bench::Check(dst->Execute("BEGIN"), "begin");
  const std::string kind_id = std::to_string(static_cast<int>(o.kind));
  for (int i = 0; i < rows->rows(); ++i) {
    server::store::Params p{kind_id};
    for (int c = 0; c < 11; ++c) p.emplace_back(std::string(rows->Text(i, c)));
    bench::Check(dst->QueryPrepared("ins", p).status(), "insert");
  }
  bench::Check(dst->Execute("COMMIT"), "commit");
  const double base_rate = rows->rows() / t0.Seconds();

  std::printf("bench_ingest %s (%s, %lld landmarks, %d repeats)\n", o.raster.c_str(),
              detector.c_str(), static_cast<long long>(n), repeat);
  std::printf("machine: %s\n", bench::MachineLine().c_str());
  std::printf(
      "  feature extraction (read, detect, describe, geodesy): %10.0f landmarks/s (median)\n",
      bench::Median(extract_rate));
  std::printf(
      "  database write, COPY binary + sorted insert          : %10.0f landmarks/s (median)\n",
      bench::Median(write_rate));
  std::printf(
      "  baseline: one prepared INSERT per landmark           : %10.0f landmarks/s (%d rows)\n",
      base_rate, rows->rows());
  std::printf("  write speed-up over the baseline                     : %10.1fx\n",
              bench::Median(write_rate) / base_rate);
  std::printf("  whole ingest                                         : %10.2f s (median)\n",
              bench::Median(total));
  return 0;
}
