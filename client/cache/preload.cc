#include "client/cache/preload.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>
#include <thread>

#include "common/stopwatch.h"

namespace navmark::client::cache {

PreloadReport Preload(TileClient& client, const std::vector<common::TileId>& tiles,
                      const v1::TileQuery& query,
                      const std::function<void(int64_t, int64_t)>& progress) {
  PreloadReport rep;
  const common::Stopwatch t0;
  rep.tiles = static_cast<int64_t>(tiles.size());
  for (size_t i = 0; i < tiles.size(); ++i) {
    auto r = client.Get(tiles[i], query, FetchPolicy::kRevalidate);
    if (!r.ok()) {
      ++rep.failed;
      if (rep.errors.size() < 5) rep.errors.push_back(r.status().message());
    } else {
      if (r->not_modified) {
        ++rep.not_modified;
      } else if (r->from_cache) {
        ++rep.from_cache;
      } else {
        ++rep.fetched;
      }
      rep.landmarks += r->tile.landmarks().id_size();
      rep.wire_bytes += r->wire_bytes;
    }
    if (progress) progress(static_cast<int64_t>(i + 1), rep.tiles);
  }
  rep.seconds = t0.Seconds();
  return rep;
}

namespace {
int64_t NowUnix() {
  return std::chrono::duration_cast<std::chrono::seconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Held tiles: plan the region locally (a polygon by its bounding box) and offer what is cached.
void AddHeldTiles(TileCache& cache, v1::StreamRegionRequest& request) {
  common::StatusOr<std::vector<common::TileId>> plan = common::InvalidArgument("no region");
  const int z = static_cast<int>(request.zoom());
  if (request.has_bbox()) {
    const auto& b = request.bbox();
    plan = common::TilesInBox({b.west(), b.south(), b.east(), b.north()}, z);
  } else if (request.has_corridor()) {
    std::vector<common::LonLat> line;
    for (const auto& p : request.corridor().line()) line.emplace_back(p.lon(), p.lat());
    plan = common::TilesAlongCorridor(line, request.corridor().width_m(), z);
  } else if (request.has_polygon()) {
    common::LonLatBox box{180, 90, -180, -90};
    for (const auto& p : request.polygon().ring()) {
      box.min_lon = std::min(box.min_lon, p.lon()), box.max_lon = std::max(box.max_lon, p.lon());
      box.min_lat = std::min(box.min_lat, p.lat()), box.max_lat = std::max(box.max_lat, p.lat());
    }
    plan = common::TilesInBox(box, z);
  }
  if (plan.ok()) {
    for (const auto& t : *plan) {
      auto cached = cache.Get(t, request.query());
      if (!cached.ok()) continue;
      auto* h = request.add_held();
      h->mutable_tile()->set_z(t.z), h->mutable_tile()->set_x(t.x), h->mutable_tile()->set_y(t.y);
      h->set_etag(cached->response.etag());
    }
  }
}

// What a region stream's handler of one message asks for next.
enum class Next { kRead, kResume, kStop };

// A server-streaming region call (StreamRegion, SurveyRegion) that resumes from the last
// message's token when the link fails or the handler asks: the server continues after the
// last tile received, so a handler sees each tile once. Returns the stream's final error, or
// "" when it ended, or when the handler stopped it (the handler then says why).
template <typename Message, typename Call, typename Handler>
std::string ResumingRegionStream(const Call& call, const std::string& token,
                                 v1::StreamRegionRequest& request,
                                 const StreamPreloadOptions& options, const Handler& handle,
                                 int64_t* resumes) {
  for (int attempt = 0;; ++attempt) {
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", "Bearer " + token);
    ctx.set_deadline(std::chrono::system_clock::now() + options.deadline);
    auto reader = call(&ctx, request);
    Message msg;
    Next next = Next::kRead;
    while (next == Next::kRead && reader->Read(&msg)) {
      request.set_resume_token(msg.resume_token());
      next = handle(msg);
    }
    if (next != Next::kRead) ctx.TryCancel();
    const grpc::Status st = reader->Finish();
    if (next == Next::kStop || (st.ok() && next == Next::kRead)) return "";
    const bool link = next == Next::kResume || st.error_code() == grpc::StatusCode::UNAVAILABLE ||
                      st.error_code() == grpc::StatusCode::CANCELLED ||
                      st.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED;
    if (!link || attempt >= options.max_resumes) {
      return st.ok() ? std::string("cut too often") : st.error_message();
    }
    ++*resumes;
    std::this_thread::sleep_for(std::chrono::milliseconds(200 * (attempt + 1)));
  }
}

}  // namespace

PreloadReport PreloadRegion(const std::shared_ptr<grpc::Channel>& channel, const std::string& token,
                            TileCache& cache, v1::StreamRegionRequest request,
                            const StreamPreloadOptions& options) {
  PreloadReport rep;
  const common::Stopwatch t0;
  AddHeldTiles(cache, request);
  auto stub = v1::TileService::NewStub(channel);
  int64_t in_stream = 0;
  const std::string error = ResumingRegionStream<v1::RegionTile>(
      [&](grpc::ClientContext* ctx, const v1::StreamRegionRequest& req) {
        in_stream = 0;
        return stub->StreamRegion(ctx, req);
      },
      token, request, options,
      [&](const v1::RegionTile& msg) {
        rep.tiles = msg.total();
        const auto& r = msg.tile();
        const common::TileId t{static_cast<int>(r.tile().z()), r.tile().x(), r.tile().y()};
        common::Status s = r.not_modified() ? cache.Touch(t, request.query(), NowUnix())
                                            : cache.Put(r, request.query(), NowUnix());
        if (!s.ok()) {
          ++rep.failed;
          if (rep.errors.size() < 5) rep.errors.push_back(s.message());
        } else if (r.not_modified()) {
          ++rep.not_modified;
        } else {
          ++rep.fetched;
          rep.landmarks += r.landmarks().id_size();
        }
        rep.wire_bytes += static_cast<int64_t>(msg.ByteSizeLong());
        if (options.progress) options.progress(msg.index() + 1, msg.total());
        return options.cut_after && options.cut_after(++in_stream) ? Next::kResume : Next::kRead;
      },
      &rep.resumes);
  if (!error.empty()) {
    ++rep.failed;
    rep.errors.push_back("region stream: " + error);
  }
  rep.seconds = t0.Seconds();
  rep.cache_bytes = cache.bytes();
  return rep;
}

SurveyReport SurveyRegion(const std::shared_ptr<grpc::Channel>& channel, const std::string& token,
                          TileCache* cache, v1::StreamRegionRequest request,
                          const StreamPreloadOptions& options) {
  SurveyReport rep;
  const common::Stopwatch t0;
  if (cache) AddHeldTiles(*cache, request);
  auto stub = v1::TileService::NewStub(channel);
  const std::string error = ResumingRegionStream<v1::TileSurvey>(
      [&](grpc::ClientContext* ctx, const v1::StreamRegionRequest& req) {
        return stub->SurveyRegion(ctx, req);
      },
      token, request, options,
      [&](const v1::TileSurvey& msg) {
        // A resumed stream starts at the token's index: nothing is counted twice.
        if (msg.index() != rep.tiles.size()) {
          rep.error = "the survey stream skipped from tile " + std::to_string(rep.tiles.size()) +
                      " to " + std::to_string(msg.index());
          return Next::kStop;
        }
        rep.tiles.push_back(msg);
        if (options.progress) options.progress(msg.index() + 1, msg.total());
        return Next::kRead;
      },
      &rep.resumes);
  if (!error.empty()) rep.error = "region survey: " + error;
  rep.seconds = t0.Seconds();
  return rep;
}

}  // namespace navmark::client::cache
