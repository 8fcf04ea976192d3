#include "server/service/server_builder.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/security/server_credentials.h>
#include <grpcpp/server_builder.h>

#include <fstream>
#include <sstream>

#include "common/log.h"
#include "server/store/server_secrets.h"

namespace navmark::server::service {
namespace {
// The smallest message limit a server takes: a correction's reply (origin at most 1000 bytes)
// and an upload's or recompute's are far below it.
constexpr int kMinMessageBytes = 64 << 10;

common::StatusOr<std::string> ReadFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return common::NotFound("cannot read '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

common::StatusOr<std::unique_ptr<NavmarkServer>> NavmarkServer::Start(ServerOptions options) {
  if (options.tokens.size() == 0) {
    return common::InvalidArgument("no tokens configured: every call needs a bearer token");
  }
  if (options.max_message_bytes < kMinMessageBytes) {
    return common::InvalidArgument(
        "--max-message-bytes " + std::to_string(options.max_message_bytes) + " is under " +
        std::to_string(kMinMessageBytes) +
        ": every reply but a tile's or a list page's must fit, and those are split to fit");
  }
  if (options.replica_sample_ms < 1 || options.replica_sample_ms > 60000) {
    return common::InvalidArgument("--replica-sample-ms " +
                                   std::to_string(options.replica_sample_ms) +
                                   " is outside 1..60000: it bounds how stale a replica's read may "
                                   "be after a write through another server");
  }
  std::unique_ptr<NavmarkServer> s(new NavmarkServer());
  s->options_ = std::move(options);
  s->options_.config.max_reply_bytes = s->options_.max_message_bytes;
  ConnectionPool::Options po;
  po.size = s->options_.pool_size;
  po.statement_timeout_ms = s->options_.statement_timeout_ms;
  NAVMARK_ASSIGN_OR_RETURN(s->pool_, ConnectionPool::Open(s->options_.db, po));
  const ServerOptions& o = s->options_;
  std::string resume_key;
  {
    NAVMARK_ASSIGN_OR_RETURN(auto lease, s->pool_->Acquire());
    NAVMARK_ASSIGN_OR_RETURN(resume_key, store::LoadResumeTokenKey(lease.conn()));
  }
  if (!o.db_replicas.empty()) {
    ReadReplicas::Options ro;
    ro.primary = o.db;
    ro.replicas = o.db_replicas;
    ro.pool_size = o.pool_size;
    ro.statement_timeout_ms = o.statement_timeout_ms;
    ro.sample_period = std::chrono::milliseconds(o.replica_sample_ms);
    NAVMARK_ASSIGN_OR_RETURN(s->replicas_, ReadReplicas::Open(std::move(ro)));
  }
  ReadReplicas* replicas = s->replicas_.get();
  s->tiles_ =
      std::make_unique<TileServiceImpl>(*s->pool_, o.tokens, o.config, resume_key, replicas);
  s->observations_ =
      std::make_unique<ObservationServiceImpl>(*s->pool_, o.tokens, o.config, replicas);
  s->maintenance_ =
      std::make_unique<MaintenanceServiceImpl>(*s->pool_, o.tokens, o.config, replicas);

  std::shared_ptr<grpc::ServerCredentials> creds;
  if (o.tls_cert.empty() != o.tls_key.empty()) {
    return common::InvalidArgument("TLS needs both --tls-cert and --tls-key");
  }
  if (!o.tls_cert.empty()) {
    NAVMARK_ASSIGN_OR_RETURN(auto cert, ReadFile(o.tls_cert));
    NAVMARK_ASSIGN_OR_RETURN(auto key, ReadFile(o.tls_key));
    grpc::SslServerCredentialsOptions ssl;
    ssl.pem_key_cert_pairs.push_back({key, cert});
    creds = grpc::SslServerCredentials(ssl);
  } else {
    creds = grpc::InsecureServerCredentials();
    if (o.listen.rfind("127.", 0) != 0 && o.listen.rfind("localhost", 0) != 0 &&
        o.listen.rfind("[::1]", 0) != 0 && o.listen.rfind("unix:", 0) != 0) {
      common::log::Warn("server.plaintext", {{"listen", o.listen},
                                             {"advice",
                                              "bearer tokens travel in clear text: "
                                              "give --tls-cert and --tls-key"}});
    }
  }
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder b;
  b.AddListeningPort(o.listen, creds, &s->port_);
  b.SetMaxReceiveMessageSize(o.max_message_bytes);
  b.SetMaxSendMessageSize(o.max_message_bytes);
  b.RegisterService(s->tiles_.get());
  b.RegisterService(s->observations_.get());
  b.RegisterService(s->maintenance_.get());
  s->server_ = b.BuildAndStart();
  if (!s->server_ || s->port_ == 0) {
    return common::Unavailable("cannot listen on " + o.listen +
                               " (in use, or not an address of this machine?)");
  }
  common::log::Info("server.started", {{"listen", o.listen}, {"port", std::to_string(s->port_)}});
  return s;
}

void NavmarkServer::Shutdown(std::chrono::milliseconds grace) {
  if (!server_) return;
  server_->GetHealthCheckService()->SetServingStatus(false);
  server_->Shutdown(std::chrono::system_clock::now() + grace);
}

NavmarkServer::~NavmarkServer() {
  if (server_) {
    server_->Shutdown(std::chrono::system_clock::now());
    server_->Wait();
  }
}

}  // namespace navmark::server::service
