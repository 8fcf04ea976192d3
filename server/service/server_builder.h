// Assembles and starts the NavMark gRPC server: services, health, reflection, limits, TLS.
#pragma once

#include <grpcpp/server.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "server/service/auth.h"
#include "server/service/connection_pool.h"
#include "server/service/maintenance_service.h"
#include "server/service/observation_service.h"
#include "server/service/read_replicas.h"
#include "server/service/service_config.h"
#include "server/service/tile_service.h"

namespace navmark::server::service {

struct ServerOptions {
  std::string listen = "127.0.0.1:50051";  // host:port; port 0 picks a free one
  std::string db;                          // libpq connection string
  std::vector<std::string> db_replicas;    // hot standbys of `db` to read tiles from
  int replica_sample_ms = 50;  // how often the primary's WAL position is read (read_replicas.h)
  int pool_size = 8;
  int statement_timeout_ms = 30000;  // per database statement; 0 = none
  int max_message_bytes = 64 << 20;
  std::string tls_cert, tls_key;  // PEM files; both empty = plaintext
  ServiceConfig config;
  TokenTable tokens;
};

class NavmarkServer {
 public:
  static common::StatusOr<std::unique_ptr<NavmarkServer>> Start(ServerOptions options);
  ~NavmarkServer();
  int port() const { return port_; }
  TileReplyCache::Stats tile_reply_cache_stats() const { return tiles_->reply_cache_stats(); }
  // Zero without replicas.
  ReadReplicas::Stats read_replica_stats() const {
    return replicas_ ? replicas_->stats() : ReadReplicas::Stats{};
  }
  // Stops accepting calls, lets in-flight calls finish until `grace` has passed.
  void Shutdown(std::chrono::milliseconds grace);
  void Wait() { server_->Wait(); }

 private:
  NavmarkServer() = default;
  ServerOptions options_;
  std::unique_ptr<ConnectionPool> pool_;
  std::unique_ptr<ReadReplicas> replicas_;
  std::unique_ptr<TileServiceImpl> tiles_;
  std::unique_ptr<ObservationServiceImpl> observations_;
  std::unique_ptr<MaintenanceServiceImpl> maintenance_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
};

}  // namespace navmark::server::service
