// navmark.v1.TileService: the k best landmarks of a tile, with an etag.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "common/tiles.h"
#include "navmark/v1/tiles.grpc.pb.h"
#include "server/service/auth.h"
#include "server/service/connection_pool.h"
#include "server/service/resume_token.h"
#include "server/service/service_config.h"

namespace navmark::server::service {

class TileServiceImpl final : public v1::TileService::Service {
 public:
  // `resume_key`: the store's resume-token key (store::LoadResumeTokenKey).
  TileServiceImpl(ConnectionPool& pool, const TokenTable& tokens, const ServiceConfig& config,
                  std::string resume_key)
      : pool_(pool), tokens_(tokens), config_(config), resume_(std::move(resume_key)) {}
  grpc::Status GetTile(grpc::ServerContext* ctx, const v1::GetTileRequest* req,
                       v1::GetTileResponse* resp) override;
  grpc::Status StreamRegion(grpc::ServerContext* ctx, const v1::StreamRegionRequest* req,
                            grpc::ServerWriter<v1::RegionTile>* writer) override;

 private:
  // The region's tiles in stream order; stops (CANCELLED) when `cancelled` turns true.
  common::StatusOr<std::vector<common::TileId>> PlanRegion(const v1::StreamRegionRequest& req,
                                                           const std::function<bool()>& cancelled);
  common::Status Fetch(const v1::GetTileRequest& req, v1::GetTileResponse* resp);
  ConnectionPool& pool_;
  const TokenTable& tokens_;
  const ServiceConfig& config_;
  ResumeTokens resume_;
};

}  // namespace navmark::server::service
