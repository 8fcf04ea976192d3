#include "server/service/server_flags.h"

namespace navmark::server::service {

void AddServerFlags(CLI::App& app, ServerFlags& f) {
  ServerOptions& o = f.options;
  app.set_config("--config", "", "read flags from this file");
  app.add_option("--db", o.db, "libpq connection string of the PostGIS store")->required();
  app.add_option("--tokens", f.tokens_file, "bearer tokens file")->required();
  app.add_option("--db-replica", o.db_replicas,
                 "libpq connection string of a hot standby of --db to read tiles from (repeat for "
                 "several; e.g. navmark db url --replica NAME). A read goes to the primary when no "
                 "replica is up and has replayed this server's writes and the primary's last "
                 "sampled position (--replica-sample-ms)");
  app.add_option("--replica-sample-ms", o.replica_sample_ms,
                 "how often the primary's WAL position is read: a write through another server "
                 "is seen by this server's replica reads within about this long")
      ->capture_default_str();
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
  app.add_option("--tile-cache-mb", f.tile_cache_mb,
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
  app.add_flag("-v,--verbose", f.verbose, "log requests and lifecycle");
}

common::Status FinishServerFlags(ServerFlags& f) {
  f.options.config.tile_cache_bytes = f.tile_cache_mb << 20;
  return f.options.config.thresholds.Validate();
}

}  // namespace navmark::server::service
