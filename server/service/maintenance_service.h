// navmark.v1.MaintenanceService: NavRank recompute (eq. 80) and position corrections
// (§3.6.1), operators only.
#pragma once

#include "navmark/v1/maintenance.grpc.pb.h"
#include "server/service/auth.h"
#include "server/service/connection_pool.h"
#include "server/service/read_replicas.h"
#include "server/service/service_config.h"

namespace navmark::server::service {

class MaintenanceServiceImpl final : public v1::MaintenanceService::Service {
 public:
  // `replicas` (may be null) learn of each write, so that reads after it see it.
  MaintenanceServiceImpl(ConnectionPool& pool, const TokenTable& tokens,
                         const ServiceConfig& config, ReadReplicas* replicas = nullptr)
      : pool_(pool), tokens_(tokens), config_(config), replicas_(replicas) {}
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
  ReadReplicas* replicas_;
};

}  // namespace navmark::server::service
