// Service and cache benchmarks (issue: gRPC landmark service and onboard cache):
//  - C concurrent clients fetching distinct 10,000-landmark BRISK tiles over gRPC: tiles/s,
//    p50/p99 latency, beside the same fetches made directly against the store by C threads;
//    from a server without its tile reply cache, then from one with it: cold (first fetch of
//    each tile) and warm (the same tiles again, replies kept by etag), the warm passes with
//    glibc's default heap and then with the freed heap kept as navmark-server keeps it, then
//    with clients that count the reply's bytes without parsing them (an aircraft parses on its
//    own processor; here the clients share the server's cores), with the cache's bytes and the
//    process's RSS; and from a server reading a streaming hot standby
//    of the store (--db-replica), without the reply cache, beside the first (same machine: the
//    replica shares its cores, so this is the cost of the freshness checks, not a gain);
//  - bytes on the wire per landmark against the raw payload;
//  - cache-hit latency for a 10,000-landmark tile, beside a fetch of the same tile from the server;
//  - preload of a 20 km corridor into an empty cache: time and MB.
//   bench_service [--clients 16] [--rounds 9] [--warm-passes 5] [--tile-cache-mb 512]
#include <grpcpp/create_channel.h>
#include <grpcpp/generic/generic_stub.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <future>
#include <thread>

#include "bench_support.h"
#include "client/cache/preload.h"
#include "common/geodesy.h"
#include "common/stopwatch.h"
#include "server/service/heap_tuning.h"
#include "server/service/server_builder.h"

using namespace navmark;

namespace {

constexpr const char* kToken = "bench-aircraft-token";

// Distinct tiles for every client: a strip of nx x ny base tiles from `origin`.
struct Strip {
  common::TileId origin;
  int nx = 36, ny = 4, rounds = 9;  // 16 x 9 = 144: every cold fetch a distinct tile
  common::TileId TileOf(int client, int round) const {
    const int i = (client * rounds + round) % (nx * ny);
    return common::TileId{15, origin.x + static_cast<uint32_t>(i % nx),
                          origin.y + static_cast<uint32_t>(i / nx)};
  }
};

v1::GetTileRequest RequestFor(const common::TileId& t, const v1::TileQuery& q) {
  v1::GetTileRequest req;
  req.mutable_tile()->set_z(t.z), req.mutable_tile()->set_x(t.x), req.mutable_tile()->set_y(t.y);
  *req.mutable_query() = q;
  return req;
}

struct Fetches {
  std::vector<double> ms;  // every fetch, all clients
  double seconds = 0;      // wall time of the whole run
  int64_t wire = 0, landmarks = 0;
};

// `clients` threads run `fetch(client, round)` `rounds` times each, timing each call.
template <typename Fetch>
Fetches RunConcurrently(int clients, int rounds, Fetch&& make_fetcher) {
  std::vector<std::vector<double>> ms(clients);
  std::atomic<int64_t> wire{0}, landmarks{0};
  const common::Stopwatch t0;
  std::vector<std::thread> th;
  for (int c = 0; c < clients; ++c) {
    th.emplace_back([&, c] {
      auto fetch = make_fetcher();
      for (int r = 0; r < rounds; ++r) {
        const common::Stopwatch s;
        const auto [bytes, n] = fetch(c, r);
        ms[c].push_back(s.Ms());
        wire += bytes;
        landmarks += n;
      }
    });
  }
  for (auto& t : th) t.join();
  Fetches out;
  out.seconds = t0.Seconds();
  for (const auto& v : ms) out.ms.insert(out.ms.end(), v.begin(), v.end());
  out.wire = wire.load();
  out.landmarks = landmarks.load();
  return out;
}

// 1. Concurrent gRPC fetches of distinct tiles. With `decode` false the clients take the reply
// as bytes (a generic call) and only count them: the bench's clients share the server's two
// cores, and parsing a 1.1 MB reply is the aircraft's work, on its own processor.
Fetches GrpcFetches(const std::string& addr, const grpc::ChannelArguments& args, const Strip& strip,
                    const v1::TileQuery& q, int clients, bool decode = true) {
  static const std::string method =
      std::string("/") + v1::TileService::service_full_name() + "/GetTile";
  return RunConcurrently(clients, strip.rounds, [&] {
    auto channel = grpc::CreateCustomChannel(addr, grpc::InsecureChannelCredentials(), args);
    std::shared_ptr<v1::TileService::Stub> stub = v1::TileService::NewStub(channel);
    auto generic = std::make_shared<grpc::GenericStub>(channel);
    return [&, stub, generic](int c, int r) {
      const v1::GetTileRequest req = RequestFor(strip.TileOf(c, r), q);
      grpc::ClientContext ctx;
      ctx.AddMetadata("authorization", std::string("Bearer ") + kToken);
      if (!decode) {
        const std::string bytes = req.SerializeAsString();
        grpc::Slice slice(bytes);
        const grpc::ByteBuffer request(&slice, 1);
        grpc::ByteBuffer reply;
        std::promise<grpc::Status> done;
        generic->UnaryCall(&ctx, method, grpc::StubOptions(), &request, &reply,
                           [&done](grpc::Status st) { done.set_value(std::move(st)); });
        const grpc::Status st = done.get_future().get();
        if (!st.ok())
          std::fprintf(stderr, "GetTile: %s\n", st.error_message().c_str()), std::exit(1);
        return std::pair<int64_t, int64_t>(static_cast<int64_t>(reply.Length()), 0);
      }
      v1::GetTileResponse resp;
      const auto st = stub->GetTile(&ctx, req, &resp);
      if (!st.ok()) std::fprintf(stderr, "GetTile: %s\n", st.error_message().c_str()), std::exit(1);
      return std::pair<int64_t, int64_t>(static_cast<int64_t>(resp.ByteSizeLong()),
                                         resp.landmarks().id_size());
    };
  });
}

// The baseline: the same queries straight to the store.
Fetches StoreFetches(const std::string& db, const Strip& strip, int clients) {
  return RunConcurrently(clients, strip.rounds, [&] {
    auto opened = server::store::Connection::Open(db);
    bench::Check(opened.status(), "connect");
    auto cc = std::make_shared<server::store::Connection>(std::move(opened).value());
    auto st = server::store::LandmarkStore::Open(*cc);
    bench::Check(st.status(), "store");
    auto store = std::make_shared<server::store::LandmarkStore>(std::move(*st));
    return [&, cc, store](int c, int r) {
      server::store::LandmarkFilter f;
      f.limit = 10000;
      bench::Check(store->BestInTile(strip.TileOf(c, r), f).status(), "query");
      return std::pair<int64_t, int64_t>(0, 0);
    };
  });
}

// 2. Cache hit latency, against fetching the same tile from the server.
void CacheHitVsServer(const std::shared_ptr<grpc::Channel>& channel, const common::TileId& tile,
                      const v1::TileQuery& q, std::vector<double>* hit_ms,
                      std::vector<double>* net_ms) {
  bench::TempFolder cache_dir;
  auto cache = client::cache::TileCache::Open(cache_dir.path(), int64_t{4} << 30);
  bench::Check(cache.status(), "cache");
  client::cache::TileClient tc(channel, kToken, cache->get());
  bench::Check(tc.Get(tile, q, client::cache::FetchPolicy::kRevalidate).status(), "first fetch");
  auto stub = v1::TileService::NewStub(channel);
  for (int i = 0; i < 200; ++i) {
    common::Stopwatch s0;
    auto hit = tc.Get(tile, q, client::cache::FetchPolicy::kCacheFirst);
    hit_ms->push_back(s0.Ms());
    bench::Check(hit.status(), "cache hit");
    if (!hit->from_cache) std::fprintf(stderr, "expected a cache hit\n"), std::exit(1);
    if (i % 4 == 0) {
      const v1::GetTileRequest req = RequestFor(tile, q);
      grpc::ClientContext ctx;
      ctx.AddMetadata("authorization", std::string("Bearer ") + kToken);
      v1::GetTileResponse resp;
      s0.Restart();
      bench::Check(
          stub->GetTile(&ctx, req, &resp).ok() ? common::OkStatus() : common::Internal("fetch"),
          "fetch");
      net_ms->push_back(s0.Ms());
    }
  }
}

// 3. A 20 km corridor, 2 km wide, along the strip, into an empty cache.
void CorridorPreload(const std::shared_ptr<grpc::Channel>& channel, const Strip& strip,
                     const v1::TileQuery& q) {
  bench::TempFolder corridor_dir;
  auto ccache = client::cache::TileCache::Open(corridor_dir.path(), int64_t{4} << 30);
  bench::Check(ccache.status(), "cache");
  client::cache::TileClient ctc(channel, kToken, ccache->get());
  const auto b0 = common::TileBounds({15, strip.origin.x, strip.origin.y + 1});
  const double lat = b0.min_lat, lon0 = b0.min_lon + 0.001;
  const double lon1 = lon0 + 20000.0 / (common::kMetresPerDegree * std::cos(lat * M_PI / 180));
  auto tiles = common::TilesAlongCorridor({{lon0, lat}, {lon1, lat}}, 2000, 15);
  bench::Check(tiles.status(), "corridor");
  const auto pre = client::cache::Preload(ctc, *tiles, q);
  if (pre.failed) std::fprintf(stderr, "preload failed: %s\n", pre.errors[0].c_str()), std::exit(1);
  std::printf(
      "  preload 20 km x 2 km corridor            : %lld tiles, %lld landmarks, %.1f MB on the "
      "wire, %.1f MB cached, %.1f s\n",
      static_cast<long long>(pre.tiles), static_cast<long long>(pre.landmarks),
      pre.wire_bytes / 1e6, (*ccache)->bytes() / 1e6, pre.seconds);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"gRPC tile service, onboard cache and corridor preload benchmarks"};
  int clients = 16, per_tile = 10500;
  Strip strip;
  app.add_option("--clients", clients, "concurrent clients");
  app.add_option("--rounds", strip.rounds, "fetches per client");
  app.add_option("--per-tile", per_tile, "landmarks stored per tile");
  int warm_passes = 5;
  app.add_option("--warm-passes", warm_passes,
                 "warm passes each way (the median pass's tiles/s; latencies of all)");
  int64_t cache_mb = 512;
  app.add_option("--tile-cache-mb", cache_mb, "the second server's tile reply cache");
  CLI11_PARSE(app, argc, argv);

  bench::ThrowawayPostgis pg;
  const std::string db = pg.FreshDatabase("bench_service");
  auto conn = server::store::Connection::Open(db);
  bench::Check(conn.status(), "connect");
  // A strip 36 x 4 base tiles (about 29 x 3 km at 47 N): distinct tiles for every client and
  // a 20 km corridor along it.
  strip.origin = *common::TileForLonLat(-99.4, 47.2, 15);
  const auto w = bench::WriteSyntheticLandmarks(*conn, strip.origin, strip.nx, strip.ny, per_tile);
  bench::Check(conn->Execute("VACUUM ANALYZE landmarks"), "analyze");

  const std::string replica_db = pg.StartReplica("bench_service");
  auto start = [&](int64_t cache_bytes, std::vector<std::string> replicas = {}) {
    server::service::ServerOptions so;
    so.listen = "127.0.0.1:0";
    so.db = db;
    so.db_replicas = std::move(replicas);
    so.pool_size = 8;
    so.config.tile_cache_bytes = cache_bytes;
    so.tokens.Add(kToken, server::service::Role::kAircraft, "bench");
    auto s = server::service::NavmarkServer::Start(std::move(so));
    bench::Check(s.status(), "server");
    return std::move(*s);
  };
  auto plain = start(0);
  auto server = start(cache_mb << 20);
  const std::string plain_addr = "127.0.0.1:" + std::to_string(plain->port());
  const std::string addr = "127.0.0.1:" + std::to_string(server->port());
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(256 << 20);
  v1::TileQuery q;
  q.set_kind(v1::DESCRIPTOR_KIND_BRISK);
  q.set_k(10000);

  const Fetches g = GrpcFetches(plain_addr, args, strip, q, clients);
  const Fetches d = StoreFetches(db, strip, clients);
  // The same fetches from a server reading the replica (once it has replayed the writes).
  auto on_replica = start(0, {replica_db});
  const std::string replica_addr = "127.0.0.1:" + std::to_string(on_replica->port());
  for (int i = 0; i < 200 && on_replica->read_replica_stats().replica_reads == 0; ++i) {
    (void)GrpcFetches(replica_addr, args, Strip{strip.origin, 1, 1, 1}, q, 1);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  const auto r0 = on_replica->read_replica_stats();
  const Fetches rep = GrpcFetches(replica_addr, args, strip, q, clients);
  const auto r1 = on_replica->read_replica_stats();
  on_replica->Shutdown(std::chrono::seconds(1));
  const int64_t rss_before = bench::RssBytes();
  const Fetches cold = GrpcFetches(addr, args, strip, q, clients);
  // Everything above ran with glibc's default heap; navmark-server keeps freed heap for reuse
  // (server/service/heap_tuning.h). The warm pass runs both ways, in this order. In this
  // process the setting covers the bench's clients too.
  const double fetches = static_cast<double>(clients) * strip.rounds;
  // `warm_passes` passes: the median pass's tiles/s, the latencies of all of them.
  auto warm_passes_of = [&](bool decode) {
    Fetches all;
    std::vector<double> rates;
    for (int i = 0; i < std::max(1, warm_passes); ++i) {
      const Fetches one = GrpcFetches(addr, args, strip, q, clients, decode);
      rates.push_back(fetches / one.seconds);
      all.ms.insert(all.ms.end(), one.ms.begin(), one.ms.end());
    }
    all.seconds = fetches / bench::Percentile(rates, 50);
    return all;
  };
  const Fetches warm_default = warm_passes_of(true);
  const int64_t rss_default = bench::RssBytes();
  server::service::KeepFreedHeapForReuse();
  const Fetches warm = warm_passes_of(true);
  const Fetches warm_raw = warm_passes_of(false);
  const auto kept = server->tile_reply_cache_stats();
  const int64_t rss_after = bench::RssBytes();
  plain->Shutdown(std::chrono::seconds(1));
  // Raw payload per landmark: id 8, lat/lon/height 24, scale/orientation/response/sigmas 20,
  // NavRank 1, BRISK descriptor 64.
  const double raw = 8 + 24 + 20 + 1 + 64;
  const double per_landmark = static_cast<double>(g.wire) / static_cast<double>(g.landmarks);
  auto channel = grpc::CreateCustomChannel(addr, grpc::InsecureChannelCredentials(), args);
  std::vector<double> hit_ms, net_ms;
  CacheHitVsServer(channel, strip.origin, q, &hit_ms, &net_ms);

  std::printf(
      "bench_service: %lld BRISK landmarks in %d x %d base tiles, %d clients x %d fetches, k = "
      "10,000\n",
      static_cast<long long>(w.landmarks), strip.nx, strip.ny, clients, strip.rounds);
  std::printf("machine: %s\n", bench::MachineLine().c_str());
  std::printf(
      "  gRPC GetTile, %2d clients, no reply cache : %6.1f tiles/s   p50 %7.1f ms  p99 %7.1f ms\n",
      clients, fetches / g.seconds, bench::Percentile(g.ms, 50), bench::Percentile(g.ms, 99));
  std::printf(
      "  reads on a streaming replica, no cache    : %6.1f tiles/s   p50 %7.1f ms  p99 %7.1f ms"
      "  (%.2fx the tiles/s on the primary; of %.0f: %llu from the replica, on the primary %llu "
      "with its connections busy, %llu behind, %llu stale)\n",
      fetches / rep.seconds, bench::Percentile(rep.ms, 50), bench::Percentile(rep.ms, 99),
      g.seconds / rep.seconds, fetches,
      static_cast<unsigned long long>(r1.replica_reads - r0.replica_reads),
      static_cast<unsigned long long>(r1.busy - r0.busy),
      static_cast<unsigned long long>(r1.behind - r0.behind),
      static_cast<unsigned long long>(r1.position_stale - r0.position_stale));
  std::printf(
      "  with the reply cache, cold (first fetch)  : %6.1f tiles/s   p50 %7.1f ms  p99 %7.1f ms\n",
      fetches / cold.seconds, bench::Percentile(cold.ms, 50), bench::Percentile(cold.ms, 99));
  // A warm pass beside the server without the cache (g).
  const auto warm_row = [&](const char* label, const Fetches& w) {
    std::printf(
        "  %-41s : %6.1f tiles/s   p50 %7.1f ms  p99 %7.1f ms  (%.1fx the tiles/s without)\n",
        label, fetches / w.seconds, bench::Percentile(w.ms, 50), bench::Percentile(w.ms, 99),
        g.seconds / w.seconds);
  };
  warm_row("warm (same tiles), glibc's default heap", warm_default);
  warm_row("warm, freed heap kept (as navmark-server)", warm);
  warm_row("same, clients not decoding (raw bytes)", warm_raw);
  std::printf(
      "  reply cache: %lld replies, %.1f MB of a %lld MB budget, %lld hits, %lld misses; process "
      "RSS %.0f MB before, %.0f MB after the default heap's passes, %.0f MB after the kept "
      "heap's\n",
      static_cast<long long>(kept.entries), kept.bytes / 1e6, static_cast<long long>(cache_mb),
      static_cast<long long>(kept.hits), static_cast<long long>(kept.misses), rss_before / 1e6,
      rss_default / 1e6, rss_after / 1e6);
  std::printf(
      "  baseline: same queries straight to the store: %6.1f tiles/s   p50 %7.1f ms  p99 %7.1f "
      "ms\n",
      fetches / d.seconds, bench::Percentile(d.ms, 50), bench::Percentile(d.ms, 99));
  std::printf(
      "  wire bytes per landmark                  : %6.1f B against %.0f B raw payload = %.3fx\n",
      per_landmark, raw, per_landmark / raw);
  std::printf("  cache hit, 10,000-landmark tile          : p50 %6.2f ms  p99 %6.2f ms\n",
              bench::Percentile(hit_ms, 50), bench::Percentile(hit_ms, 99));
  std::printf("  baseline: same tile fetched from server   : p50 %6.2f ms\n",
              bench::Percentile(net_ms, 50));
  CorridorPreload(channel, strip, q);
  return 0;
}
