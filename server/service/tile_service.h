// navmark.v1.TileService: the k best landmarks of a tile, with an etag; regions streamed or
// surveyed (counted, not sent).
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
#include "server/service/tile_reply_cache.h"

namespace navmark::server::service {

class TileServiceImpl final : public v1::TileService::Service {
 public:
  // `resume_key`: the store's resume-token key (store::LoadResumeTokenKey).
  TileServiceImpl(ConnectionPool& pool, const TokenTable& tokens, const ServiceConfig& config,
                  std::string resume_key)
      : pool_(pool),
        tokens_(tokens),
        config_(config),
        resume_(std::move(resume_key)),
        replies_(config.tile_cache_bytes) {}
  grpc::Status GetTile(grpc::ServerContext* ctx, const v1::GetTileRequest* req,
                       v1::GetTileResponse* resp) override;
  grpc::Status StreamRegion(grpc::ServerContext* ctx, const v1::StreamRegionRequest* req,
                            grpc::ServerWriter<v1::RegionTile>* writer) override;
  grpc::Status SurveyRegion(grpc::ServerContext* ctx, const v1::StreamRegionRequest* req,
                            grpc::ServerWriter<v1::TileSurvey>* writer) override;
  TileReplyCache::Stats reply_cache_stats() const { return replies_.stats(); }

 private:
  struct TileRequest {
    common::TileId tile;
    store::LandmarkFilter filter;
  };
  // A GetTile request checked: the tile exists, the query is within this server's limits.
  common::StatusOr<TileRequest> Parse(const v1::GetTileRequest& req) const;
  // The tile's etag for `query` in the lease's current snapshot.
  static common::StatusOr<std::string> Etag(ConnectionPool::Lease& lease,
                                            const common::TileId& tile, const v1::TileQuery& query);
  // StreamRegion and SurveyRegion: authorises, plans the region, checks the resume token, and
  // calls `emit` per tile from where the token left off (kCancelled from emit: the client left).
  grpc::Status WalkRegion(
      grpc::ServerContext* ctx, const v1::StreamRegionRequest& req, const std::string& rpc,
      const std::function<common::Status(const v1::GetTileRequest&, uint32_t index, uint32_t total,
                                         const std::string& resume_token)>& emit);
  // The region's tiles in stream order; stops (CANCELLED) when `cancelled` turns true.
  common::StatusOr<std::vector<common::TileId>> PlanRegion(const v1::StreamRegionRequest& req,
                                                           const std::function<bool()>& cancelled);
  common::Status Fetch(const v1::GetTileRequest& req, v1::GetTileResponse* resp);
  common::Status Survey(const v1::GetTileRequest& req, v1::TileSurvey* out);
  ConnectionPool& pool_;
  const TokenTable& tokens_;
  const ServiceConfig& config_;
  ResumeTokens resume_;
  TileReplyCache replies_;
};

}  // namespace navmark::server::service
