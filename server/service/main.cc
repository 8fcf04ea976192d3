// navmark-server: the NavMark ground service (gRPC over the PostGIS landmark store).
#include <signal.h>

#include <CLI/CLI.hpp>
#include <cstdio>

#include "common/log.h"
#include "server/service/heap_tuning.h"
#include "server/service/server_builder.h"
#include "server/store/migrations.h"

int main(int argc, char** argv) {
  using namespace navmark::server::service;
  CLI::App app{
      "navmark-server: serves tiles of landmarks, takes post-flight observation uploads and "
      "recomputes NavRank, over gRPC (health service and reflection included).\n\n"
      "Example:\n"
      "  navmark-server --db \"$(navmark db url)\" --tokens tokens.txt --listen 127.0.0.1:50051\n"
      "tokens.txt has one `TOKEN ROLE [NAME]` per line; roles planner, aircraft, operator.\n"
      "Every flag may also come from --config FILE (INI or TOML, `key = value`).",
      "navmark-server"};
  ServerOptions o;
  std::string tokens;
  bool verbose = false;
  app.set_config("--config", "", "read flags from this file");
  app.add_option("--db", o.db, "libpq connection string of the PostGIS store")->required();
  app.add_option("--tokens", tokens, "bearer tokens file")->required();
  app.add_option("--listen", o.listen, "address:port to listen on")->capture_default_str();
  app.add_option("--pool", o.pool_size, "database connections")->capture_default_str();
  app.add_option("--statement-timeout-ms", o.statement_timeout_ms,
                 "longest a call's database work may take (DEADLINE_EXCEEDED past it; 0 = none)")
      ->capture_default_str();
  app.add_option("--max-k", o.config.max_k, "most landmarks per tile reply")->capture_default_str();
  app.add_option("--max-batch", o.config.max_batch_landmarks, "most landmarks per upload batch")
      ->capture_default_str();
  app.add_option("--max-region-tiles", o.config.max_region_tiles, "most tiles per region stream")
      ->capture_default_str();
  app.add_option("--max-message-bytes", o.max_message_bytes, "gRPC message size limit")
      ->capture_default_str();
  int64_t tile_cache_mb = o.config.tile_cache_bytes >> 20;
  app.add_option("--tile-cache-mb", tile_cache_mb,
                 "memory for tile replies kept by etag (a tile's reply is computed once per "
                 "version); 0: none")
      ->capture_default_str()
      ->check(CLI::Range(int64_t{0}, int64_t{1} << 20));
  app.add_option("--tls-cert", o.tls_cert, "PEM certificate chain (with --tls-key: TLS)");
  app.add_option("--tls-key", o.tls_key, "PEM private key");
  app.add_option("--tau-r0", o.config.thresholds.tau_r0, "NavRank of outliers (eq. 80)")
      ->capture_default_str();
  app.add_option("--tau-r1", o.config.thresholds.tau_r1, "lowest NavRank of unclassified landmarks")
      ->capture_default_str();
  app.add_option("--tau-r2", o.config.thresholds.tau_r2, "lowest NavRank of inliers")
      ->capture_default_str();
  app.add_option("--tau-max", o.config.thresholds.tau_max, "highest NavRank")
      ->capture_default_str();
  app.add_flag("-v,--verbose", verbose, "log requests and lifecycle");
  CLI11_PARSE(app, argc, argv);
  o.config.tile_cache_bytes = tile_cache_mb << 20;
  if (verbose) navmark::common::log::SetLevel(navmark::common::log::Level::kInfo);

  auto st = o.config.thresholds.Validate();
  if (!st.ok()) return std::fprintf(stderr, "error: %s\n", st.message().c_str()), 1;
  auto table = TokenTable::LoadFile(tokens);
  if (!table.ok()) return std::fprintf(stderr, "error: %s\n", table.status().message().c_str()), 1;
  o.tokens = std::move(*table);
  {
    auto conn = navmark::server::store::Connection::Open(o.db);
    if (!conn.ok()) return std::fprintf(stderr, "error: %s\n", conn.status().message().c_str()), 1;
    auto mig =
        navmark::server::store::ApplyMigrations(*conn, navmark::server::store::BuiltinMigrations());
    if (!mig.ok()) return std::fprintf(stderr, "error: %s\n", mig.status().message().c_str()), 1;
  }
  navmark::server::service::KeepFreedHeapForReuse();
  // SIGTERM and SIGINT are taken by this thread only; gRPC's threads inherit the mask.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  auto server = NavmarkServer::Start(std::move(o));
  if (!server.ok())
    return std::fprintf(stderr, "error: %s\n", server.status().message().c_str()), 1;
  std::printf("navmark-server listening on port %d\n", (*server)->port());
  std::fflush(stdout);
  int sig = 0;
  sigwait(&signals, &sig);
  navmark::common::log::Info("server.stopping", {{"signal", std::to_string(sig)}});
  // In-flight calls finish (each is one transaction: nothing is left half-applied).
  (*server)->Shutdown(std::chrono::seconds(10));
  (*server)->Wait();
  std::printf("navmark-server stopped\n");
  return 0;
}
