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

}  // namespace

PreloadReport PreloadRegion(const std::shared_ptr<grpc::Channel>& channel, const std::string& token,
                            TileCache& cache, v1::StreamRegionRequest request,
                            const StreamPreloadOptions& options) {
  PreloadReport rep;
  const common::Stopwatch t0;
  AddHeldTiles(cache, request);
  auto stub = v1::TileService::NewStub(channel);
  for (int attempt = 0;; ++attempt) {
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", "Bearer " + token);
    ctx.set_deadline(std::chrono::system_clock::now() + options.deadline);
    auto reader = stub->StreamRegion(&ctx, request);
    v1::RegionTile msg;
    int64_t in_stream = 0;
    bool cut = false;
    while (reader->Read(&msg)) {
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
      request.set_resume_token(msg.resume_token());
      if (options.progress) options.progress(msg.index() + 1, msg.total());
      if (options.cut_after && options.cut_after(++in_stream)) {
        ctx.TryCancel();
        cut = true;
        break;
      }
    }
    const grpc::Status st = reader->Finish();
    if (st.ok() && !cut) break;
    const bool link = cut || st.error_code() == grpc::StatusCode::UNAVAILABLE ||
                      st.error_code() == grpc::StatusCode::CANCELLED ||
                      st.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED;
    if (!link || attempt >= options.max_resumes) {
      ++rep.failed;
      rep.errors.push_back("region stream: " + st.error_message());
      break;
    }
    ++rep.resumes;
    std::this_thread::sleep_for(std::chrono::milliseconds(200 * (attempt + 1)));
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
  for (int attempt = 0;; ++attempt) {
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", "Bearer " + token);
    ctx.set_deadline(std::chrono::system_clock::now() + options.deadline);
    auto reader = stub->SurveyRegion(&ctx, request);
    v1::TileSurvey msg;
    while (reader->Read(&msg)) {
      // A resumed stream starts at the token's index: nothing is counted twice.
      if (msg.index() != rep.tiles.size()) {
        rep.error = "the survey stream skipped from tile " + std::to_string(rep.tiles.size()) +
                    " to " + std::to_string(msg.index());
        ctx.TryCancel();
        (void)reader->Finish();
        rep.seconds = t0.Seconds();
        return rep;
      }
      request.set_resume_token(msg.resume_token());
      const int64_t done = msg.index() + 1, total = msg.total();
      rep.tiles.push_back(std::move(msg));
      if (options.progress) options.progress(done, total);
    }
    const grpc::Status st = reader->Finish();
    if (st.ok()) break;
    const bool link = st.error_code() == grpc::StatusCode::UNAVAILABLE ||
                      st.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED;
    if (!link || attempt >= options.max_resumes) {
      rep.error = "region survey: " + st.error_message();
      break;
    }
    ++rep.resumes;
    std::this_thread::sleep_for(std::chrono::milliseconds(200 * (attempt + 1)));
  }
  rep.seconds = t0.Seconds();
  return rep;
}

}  // namespace navmark::client::cache
