// navmark.v1.MaintenanceService: NavRank recompute (eq. 80) and position corrections
// (§3.6.1), operators only.
#pragma once

#include "navmark/v1/maintenance.grpc.pb.h"
#include "server/service/auth.h"
#include "server/service/connection_pool.h"
#include "server/service/service_config.h"

namespace navmark::server::service {

class MaintenanceServiceImpl final : public v1::MaintenanceService::Service {
 public:
  MaintenanceServiceImpl(ConnectionPool& pool, const TokenTable& tokens,
                         const ServiceConfig& config)
      : pool_(pool), tokens_(tokens), config_(config) {}
  grpc::Status RecomputeNavRank(grpc::ServerContext* ctx, const v1::RecomputeNavRankRequest* req,
                                v1::RecomputeNavRankResponse* resp) override;
  grpc::Status ApplyCorrection(grpc::ServerContext* ctx, const v1::ApplyCorrectionRequest* req,
                               v1::Correction* resp) override;
  grpc::Status ListCorrections(grpc::ServerContext* ctx, const v1::ListCorrectionsRequest* req,
                               v1::ListCorrectionsResponse* resp) override;
  grpc::Status UndoCorrection(grpc::ServerContext* ctx, const v1::UndoCorrectionRequest* req,
                              v1::Correction* resp) override;

 private:
  ConnectionPool& pool_;
  const TokenTable& tokens_;
  const ServiceConfig& config_;
};

}  // namespace navmark::server::service
