// navmark.v1.TileService: the k best landmarks of a tile, with an etag; regions streamed or
// surveyed (counted, not sent).
#pragma once

#include <grpcpp/support/byte_buffer.h>

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "common/tiles.h"
#include "navmark/v1/tiles.grpc.pb.h"
#include "server/service/auth.h"
#include "server/service/connection_pool.h"
#include "server/service/read_replicas.h"
#include "server/service/request_checks.h"
#include "server/service/resume_token.h"
#include "server/service/service_config.h"
#include "server/service/tile_reply_cache.h"

namespace navmark::server::service {

class TileServiceImpl final : public v1::TileService::Service {
 public:
  // `resume_key`: the store's resume-token key (store::LoadResumeTokenKey).
  // `replicas` (may be null): hot standbys GetTile and StreamRegion read from when fresh enough.
  TileServiceImpl(ConnectionPool& pool, const TokenTable& tokens, const ServiceConfig& config,
                  std::string resume_key, ReadReplicas* replicas = nullptr)
      : pool_(pool),
        replicas_(replicas),
        tokens_(tokens),
        config_(config),
        resume_(std::move(resume_key)),
        replies_(config.tile_cache_bytes) {
    // GetTile answers with bytes already serialised (a GetTileResponse's), sent by reference
    // from the reply cache. gRPC's "streamed unary" handler is its supported way for a sync
    // service to own a unary method's read and write; it is used here only so that the reply's
    // type can be a ByteBuffer. The wire and the client see a plain unary GetTile. Method 0 is
    // GetTile, the first in tiles.proto (the service tests fetch through it).
    MarkMethodStreamed(
        0, new grpc::internal::StreamedUnaryHandler<v1::GetTileRequest, grpc::ByteBuffer>(
               [this](grpc::ServerContext* ctx, TileReplyStream* stream) {
                 return GetTileBytes(ctx, stream);
               }));
    // StreamRegion likewise (gRPC's "split streaming"): each RegionTile is written as the kept
    // reply's bytes between a few bytes of its own (protobuf's wire format lets a message field
    // be sent as its bytes). Method 1 is StreamRegion.
    MarkMethodStreamed(
        1,
        new grpc::internal::SplitServerStreamingHandler<v1::StreamRegionRequest, grpc::ByteBuffer>(
            [this](grpc::ServerContext* ctx, RegionTileStream* stream) {
              return StreamRegionBytes(ctx, stream);
            }));
  }
  grpc::Status SurveyRegion(grpc::ServerContext* ctx, const v1::StreamRegionRequest* req,
                            grpc::ServerWriter<v1::TileSurvey>* writer) override;
  TileReplyCache::Stats reply_cache_stats() const { return replies_.stats(); }

 private:
  using TileReplyStream = grpc::ServerUnaryStreamer<v1::GetTileRequest, grpc::ByteBuffer>;
  using RegionTileStream = grpc::ServerSplitStreamer<v1::StreamRegionRequest, grpc::ByteBuffer>;
  grpc::Status GetTileBytes(grpc::ServerContext* ctx, TileReplyStream* stream);
  grpc::Status StreamRegionBytes(grpc::ServerContext* ctx, RegionTileStream* stream);
  // RESOURCE_EXHAUSTED, saying what to ask instead, if a reply of `bytes` exceeds the send limit.
  common::Status FitsReplyLimit(size_t bytes) const;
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
  // The reply to one GetTile, serialised: a 304, the reply kept under the current etag, or one
  // read from the store (and kept).
  // `deadline` is the caller's: the wait for a primary connection ends before it.
  common::StatusOr<grpc::Slice> Reply(const v1::GetTileRequest& req,
                                      std::chrono::system_clock::time_point deadline);
  // Reply on one connection. On a replica, none (ask the primary) when the client holds a state
  // of the tile other than the replica's.
  common::StatusOr<std::optional<grpc::Slice>> ReplyOn(ConnectionPool::Lease& lease,
                                                       const TileRequest& one,
                                                       const v1::GetTileRequest& req,
                                                       bool on_replica);
  // Reply on a fresh replica, trying up to `tries` of them; none: ask the primary.
  std::optional<grpc::Slice> ReplyOnReplica(const TileRequest& one, const v1::GetTileRequest& req,
                                            int tries);
  // A primary connection for a read, or UNAVAILABLE: none free before the caller's deadline
  // less a second, or (with replicas) the primary stopped answering meanwhile.
  common::StatusOr<ConnectionPool::Lease> AcquireForRead(
      std::chrono::system_clock::time_point deadline);
  common::StatusOr<grpc::Slice> ReplyOnPrimary(const TileRequest& one,
                                               const v1::GetTileRequest& req,
                                               std::chrono::system_clock::time_point deadline);
  common::Status Survey(const v1::GetTileRequest& req, v1::TileSurvey* out);
  ConnectionPool& pool_;
  ReadReplicas* replicas_;
  const TokenTable& tokens_;
  const ServiceConfig& config_;
  ResumeTokens resume_;
  TileReplyCache replies_;
};

}  // namespace navmark::server::service
