// Service and cache benchmarks (issue: gRPC landmark service and onboard cache):
//  - C concurrent clients fetching distinct 10,000-landmark BRISK tiles over gRPC: tiles/s,
//    p50/p99 latency, beside the same fetches made directly against the store by C threads;
//  - bytes on the wire per landmark against the raw payload;
//  - cache-hit latency for a 10,000-landmark tile, beside a fetch of the same tile from the server;
//  - preload of a 20 km corridor into an empty cache: time and MB.
//   bench_service [--clients 16] [--rounds 10]
#include <grpcpp/create_channel.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include "bench_support.h"
#include "client/preload.h"
#include "server/service/server_builder.h"

using namespace navmark;
using Clock = std::chrono::steady_clock;
using bench::MsSince;

int main(int argc, char** argv) {
  CLI::App app{"gRPC tile service, onboard cache and corridor preload benchmarks"};
  int clients = 16, rounds = 10, per_tile = 10500;
  app.add_option("--clients", clients, "concurrent clients");
  app.add_option("--rounds", rounds, "fetches per client");
  app.add_option("--per-tile", per_tile, "landmarks stored per tile");
  CLI11_PARSE(app, argc, argv);

  bench::ThrowawayPostgis pg;
  const std::string db = pg.FreshDatabase("bench_service");
  auto conn = server::store::Connection::Open(db);
  bench::Check(conn.status(), "connect");
  // A strip 36 x 4 base tiles (about 29 x 3 km at 47 N): distinct tiles for every client and
  // a 20 km corridor along it.
  const common::TileId origin = *common::TileForLonLat(-99.4, 47.2, 15);
  const int nx = 36, ny = 4;
  const auto w = bench::WriteSyntheticLandmarks(*conn, origin, nx, ny, per_tile);
  bench::Check(conn->Execute("VACUUM ANALYZE landmarks"), "analyze");

  server::service::ServerOptions so;
  so.listen = "127.0.0.1:0";
  so.db = db;
  so.pool_size = 8;
  so.tokens.Add("bench-aircraft-token", server::service::Role::kAircraft, "bench");
  auto server = server::service::NavmarkServer::Start(std::move(so));
  bench::Check(server.status(), "server");
  const std::string addr = "127.0.0.1:" + std::to_string((*server)->port());
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(256 << 20);

  v1::TileQuery q;
  q.set_kind(v1::DESCRIPTOR_KIND_BRISK);
  q.set_k(10000);
  auto request_for = [&](const common::TileId& t) {
    v1::GetTileRequest req;
    req.mutable_tile()->set_z(t.z), req.mutable_tile()->set_x(t.x), req.mutable_tile()->set_y(t.y);
    *req.mutable_query() = q;
    return req;
  };
  auto tile_of = [&](int c, int r) {
    const int i = (c * rounds + r) % (nx * ny);
    return common::TileId{15, origin.x + static_cast<uint32_t>(i % nx),
                          origin.y + static_cast<uint32_t>(i / nx)};
  };

  // 1. Concurrent gRPC fetches, and the same through the store directly (baseline).
  std::vector<std::vector<double>> grpc_ms(clients), store_ms(clients);
  std::atomic<int64_t> wire{0}, landmarks{0};
  auto t0 = Clock::now();
  {
    std::vector<std::thread> th;
    for (int c = 0; c < clients; ++c) {
      th.emplace_back([&, c] {
        auto stub = v1::TileService::NewStub(
            grpc::CreateCustomChannel(addr, grpc::InsecureChannelCredentials(), args));
        for (int r = 0; r < rounds; ++r) {
          const auto t = tile_of(c, r);
          const v1::GetTileRequest req = request_for(t);
          grpc::ClientContext ctx;
          ctx.AddMetadata("authorization", "Bearer bench-aircraft-token");
          v1::GetTileResponse resp;
          const auto s = Clock::now();
          const auto st = stub->GetTile(&ctx, req, &resp);
          grpc_ms[c].push_back(MsSince(s));
          if (!st.ok())
            std::fprintf(stderr, "GetTile: %s\n", st.error_message().c_str()), std::exit(1);
          wire += static_cast<int64_t>(resp.ByteSizeLong());
          landmarks += resp.landmarks().id_size();
        }
      });
    }
    for (auto& t : th) t.join();
  }
  const double grpc_s = MsSince(t0) / 1000;
  t0 = Clock::now();
  {
    std::vector<std::thread> th;
    for (int c = 0; c < clients; ++c) {
      th.emplace_back([&, c] {
        auto cc = server::store::Connection::Open(db);
        bench::Check(cc.status(), "connect");
        auto st = server::store::LandmarkStore::Open(*cc);
        bench::Check(st.status(), "store");
        server::store::LandmarkFilter f;
        f.limit = 10000;
        for (int r = 0; r < rounds; ++r) {
          const auto s = Clock::now();
          bench::Check(st->BestInTile(tile_of(c, r), f).status(), "query");
          store_ms[c].push_back(MsSince(s));
        }
      });
    }
    for (auto& t : th) t.join();
  }
  const double store_s = MsSince(t0) / 1000;
  std::vector<double> g, d;
  for (int c = 0; c < clients; ++c)
    g.insert(g.end(), grpc_ms[c].begin(), grpc_ms[c].end()),
        d.insert(d.end(), store_ms[c].begin(), store_ms[c].end());
  const double fetches = static_cast<double>(clients) * rounds;
  // Raw payload per landmark: id 8, lat/lon/height 24, scale/orientation/response/sigmas 20,
  // NavRank 1, BRISK descriptor 64.
  const double raw = 8 + 24 + 20 + 1 + 64;
  const double per_landmark =
      static_cast<double>(wire.load()) / static_cast<double>(landmarks.load());

  // 2. Cache hit latency, against fetching the same tile from the server.
  bench::TempFolder cache_dir;
  auto cache = client::TileCache::Open(cache_dir.path(), int64_t{4} << 30);
  bench::Check(cache.status(), "cache");
  auto channel = grpc::CreateCustomChannel(addr, grpc::InsecureChannelCredentials(), args);
  client::TileClient tc(channel, "bench-aircraft-token", cache->get());
  bench::Check(tc.Get(origin, q, client::FetchPolicy::kRevalidate).status(), "first fetch");
  std::vector<double> hit_ms, net_ms;
  auto stub = v1::TileService::NewStub(channel);
  for (int i = 0; i < 200; ++i) {
    auto s0 = Clock::now();
    auto hit = tc.Get(origin, q, client::FetchPolicy::kCacheFirst);
    hit_ms.push_back(MsSince(s0));
    bench::Check(hit.status(), "cache hit");
    if (!hit->from_cache) std::fprintf(stderr, "expected a cache hit\n"), std::exit(1);
    if (i % 4 == 0) {
      const v1::GetTileRequest req = request_for(origin);
      grpc::ClientContext ctx;
      ctx.AddMetadata("authorization", "Bearer bench-aircraft-token");
      v1::GetTileResponse resp;
      s0 = Clock::now();
      bench::Check(
          stub->GetTile(&ctx, req, &resp).ok() ? common::OkStatus() : common::Internal("fetch"),
          "fetch");
      net_ms.push_back(MsSince(s0));
    }
  }

  // 3. A 20 km corridor, 2 km wide, along the strip, into an empty cache.
  bench::TempFolder corridor_dir;
  auto ccache = client::TileCache::Open(corridor_dir.path(), int64_t{4} << 30);
  bench::Check(ccache.status(), "cache");
  client::TileClient ctc(channel, "bench-aircraft-token", ccache->get());
  const auto b0 = common::TileBounds({15, origin.x, origin.y + 1});
  const double lat = b0.min_lat, lon0 = b0.min_lon + 0.001;
  const double lon1 = lon0 + 20000.0 / (111320.0 * std::cos(lat * M_PI / 180));
  auto tiles = client::TilesAlongCorridor({{lon0, lat}, {lon1, lat}}, 2000, 15);
  bench::Check(tiles.status(), "corridor");
  const auto pre = client::Preload(ctc, *tiles, q);
  if (pre.failed) std::fprintf(stderr, "preload failed: %s\n", pre.errors[0].c_str()), std::exit(1);

  std::printf(
      "bench_service: %lld BRISK landmarks in %d x %d base tiles, %d clients x %d fetches, k = "
      "10,000\n",
      static_cast<long long>(w.landmarks), nx, ny, clients, rounds);
  std::printf("machine: %s\n", bench::MachineLine().c_str());
  std::printf(
      "  gRPC GetTile, %2d concurrent clients      : %6.1f tiles/s   p50 %7.1f ms  p99 %7.1f ms\n",
      clients, fetches / grpc_s, bench::Percentile(g, 50), bench::Percentile(g, 99));
  std::printf(
      "  baseline: same queries straight to the store: %6.1f tiles/s   p50 %7.1f ms  p99 %7.1f "
      "ms\n",
      fetches / store_s, bench::Percentile(d, 50), bench::Percentile(d, 99));
  std::printf(
      "  wire bytes per landmark                  : %6.1f B against %.0f B raw payload = %.3fx\n",
      per_landmark, raw, per_landmark / raw);
  std::printf("  cache hit, 10,000-landmark tile          : p50 %6.2f ms  p99 %6.2f ms\n",
              bench::Percentile(hit_ms, 50), bench::Percentile(hit_ms, 99));
  std::printf("  baseline: same tile fetched from server   : p50 %6.2f ms\n",
              bench::Percentile(net_ms, 50));
  std::printf(
      "  preload 20 km x 2 km corridor            : %lld tiles, %lld landmarks, %.1f MB on the "
      "wire, "
      "%.1f MB cached, %.1f s\n",
      static_cast<long long>(pre.tiles), static_cast<long long>(pre.landmarks),
      pre.wire_bytes / 1e6, (*ccache)->bytes() / 1e6, pre.seconds);
  return 0;
}
