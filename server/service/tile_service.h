// navmark.v1.TileService: the k best landmarks of a tile, with an etag.
#pragma once

#include <vector>

#include "common/tiles.h"
#include "navmark/v1/tiles.grpc.pb.h"
#include "server/service/auth.h"
#include "server/service/connection_pool.h"
#include "server/service/service_config.h"

namespace navmark::server::service {

class TileServiceImpl final : public v1::TileService::Service {
 public:
  TileServiceImpl(ConnectionPool& pool, const TokenTable& tokens, const ServiceConfig& config)
      : pool_(pool), tokens_(tokens), config_(config) {}
  grpc::Status GetTile(grpc::ServerContext* ctx, const v1::GetTileRequest* req,
                       v1::GetTileResponse* resp) override;
  grpc::Status StreamRegion(grpc::ServerContext* ctx, const v1::StreamRegionRequest* req,
                            grpc::ServerWriter<v1::RegionTile>* writer) override;

 private:
  common::StatusOr<std::vector<common::TileId>> PlanRegion(const v1::StreamRegionRequest& req);
  common::Status Fetch(const v1::GetTileRequest& req, v1::GetTileResponse* resp);
  ConnectionPool& pool_;
  const TokenTable& tokens_;
  const ServiceConfig& config_;
};

}  // namespace navmark::server::service
