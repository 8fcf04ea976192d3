// navmark.v1.ObservationService: post-flight multiplicities, each batch applied exactly once.
#pragma once

#include "navmark/v1/observations.grpc.pb.h"
#include "server/service/auth.h"
#include "server/service/connection_pool.h"
#include "server/service/service_config.h"

namespace navmark::server::service {

class ObservationServiceImpl final : public v1::ObservationService::Service {
 public:
  ObservationServiceImpl(ConnectionPool& pool, const TokenTable& tokens,
                         const ServiceConfig& config)
      : pool_(pool), tokens_(tokens), config_(config) {}
  grpc::Status UploadBatch(grpc::ServerContext* ctx, const v1::UploadBatchRequest* req,
                           v1::UploadBatchResponse* resp) override;

 private:
  common::Status Apply(const v1::UploadBatchRequest& req, v1::UploadBatchResponse* resp);
  ConnectionPool& pool_;
  const TokenTable& tokens_;
  const ServiceConfig& config_;
};

}  // namespace navmark::server::service
