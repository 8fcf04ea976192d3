// navmark.v1.ObservationService: post-flight multiplicities, each batch applied exactly once.
#pragma once

#include "navmark/v1/observations.grpc.pb.h"
#include "server/service/auth.h"
#include "server/service/connection_pool.h"
#include "server/service/read_replicas.h"
#include "server/service/service_config.h"

namespace navmark::server::service {

class ObservationServiceImpl final : public v1::ObservationService::Service {
 public:
  // `replicas` (may be null) learn of each write, so that reads after it see it.
  ObservationServiceImpl(ConnectionPool& pool, const TokenTable& tokens,
                         const ServiceConfig& config, ReadReplicas* replicas = nullptr)
      : pool_(pool), tokens_(tokens), config_(config), replicas_(replicas) {}
  grpc::Status UploadBatch(grpc::ServerContext* ctx, const v1::UploadBatchRequest* req,
                           v1::UploadBatchResponse* resp) override;

 private:
  common::Status Apply(const v1::UploadBatchRequest& req, v1::UploadBatchResponse* resp);
  ConnectionPool& pool_;
  const TokenTable& tokens_;
  const ServiceConfig& config_;
  ReadReplicas* replicas_;
};

}  // namespace navmark::server::service
