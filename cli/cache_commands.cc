// navmark preload ... and navmark cache list | verify | clear
#include <grpcpp/create_channel.h>
#include <grpcpp/security/credentials.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "cli/commands.h"
#include "cli/link.h"
#include "client/cache/preload.h"
#include "common/descriptor_kind.h"
#include "common/progress.h"

namespace navmark::cli {
namespace {

struct CacheFlags {
  std::string dir = "navmark-cache";
  double budget_mb = 4096;
};

common::StatusOr<std::unique_ptr<client::cache::TileCache>> OpenCache(const CacheFlags& f) {
  return client::cache::TileCache::Open(f.dir, static_cast<int64_t>(f.budget_mb * 1e6));
}

common::StatusOr<std::vector<double>> Numbers(const std::string& text, size_t count,
                                              const char* what) {
  std::vector<double> v;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    try {
      v.push_back(std::stod(item));
    } catch (...) {
      return common::InvalidArgument(std::string(what) + ": '" + item + "' is not a number");
    }
  }
  if (count && v.size() != count) {
    return common::InvalidArgument(std::string(what) + " needs " + std::to_string(count) +
                                   " comma-separated numbers");
  }
  return v;
}

struct PreloadFlags {
  CacheFlags cache;
  std::string server = "127.0.0.1:50051", token_file, bbox, corridor, kind = "brisk", tls_ca;
  double width_m = 2000, min_scale = 0, max_scale = 0;
  int zoom = 15, k = 10000, min_navrank = 0;
};

// The region and query of a preload from its flags.
common::StatusOr<v1::StreamRegionRequest> RegionRequest(const PreloadFlags& f) {
  if (f.bbox.empty() == f.corridor.empty())
    return common::InvalidArgument("give --bbox or --corridor");
  NAVMARK_ASSIGN_OR_RETURN(const common::DescriptorKind kd, common::ParseDescriptorKind(f.kind));
  v1::StreamRegionRequest req;
  req.set_zoom(static_cast<uint32_t>(f.zoom));
  if (!f.bbox.empty()) {
    NAVMARK_ASSIGN_OR_RETURN(const auto v, Numbers(f.bbox, 4, "--bbox"));
    auto* bb = req.mutable_bbox();
    bb->set_west(v[0]), bb->set_south(v[1]), bb->set_east(v[2]), bb->set_north(v[3]);
  } else {
    std::stringstream ss(f.corridor);
    for (std::string pt; std::getline(ss, pt, ',');) {
      std::stringstream ps(pt);
      double lon, lat;
      if (!(ps >> lon >> lat)) {
        return common::InvalidArgument("--corridor point '" + pt + "' is not \"lon lat\"");
      }
      auto* p = req.mutable_corridor()->add_line();
      p->set_lon(lon), p->set_lat(lat);
    }
    req.mutable_corridor()->set_width_m(f.width_m);
  }
  v1::TileQuery& q = *req.mutable_query();
  q.set_kind(static_cast<v1::DescriptorKind>(kd));
  q.set_k(static_cast<uint32_t>(f.k));
  q.set_min_scale_m(static_cast<float>(f.min_scale));
  q.set_max_scale_m(static_cast<float>(f.max_scale));
  q.set_min_navrank(static_cast<uint32_t>(f.min_navrank));
  return req;
}

int Preload(const PreloadFlags& f) {
  auto req = RegionRequest(f);
  if (!req.ok()) return Fail(req.status().message());
  auto token = ReadToken(f.token_file);
  if (!token.ok()) return Fail(token.status().message());
  auto cache = OpenCache(f.cache);
  if (!cache.ok()) return Fail(cache.status().message());
  auto creds = ChannelCredentials(f.tls_ca);
  if (!creds.ok()) return Fail(creds.status().message());
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(256 << 20);
  std::unique_ptr<common::ProgressBar> bar;
  client::cache::StreamPreloadOptions opt;
  opt.progress = [&](int64_t done, int64_t total) {
    if (!bar) bar = std::make_unique<common::ProgressBar>("preload", total);
    bar->Update(done);
  };
  auto rep = client::cache::PreloadRegion(grpc::CreateCustomChannel(f.server, *creds, args), *token,
                                          **cache, *req, opt);
  if (bar) bar->Finish();
  std::printf("preloaded %lld tiles at zoom %d into %s in %.1f s\n",
              static_cast<long long>(rep.tiles), f.zoom, f.cache.dir.c_str(), rep.seconds);
  std::printf("  fetched %lld, unchanged %lld, failed %lld, stream resumed %lld time(s)\n",
              static_cast<long long>(rep.fetched), static_cast<long long>(rep.not_modified),
              static_cast<long long>(rep.failed), static_cast<long long>(rep.resumes));
  std::printf("  %lld landmarks, %.1f MB on the wire, cache now %.1f MB of %.0f MB\n",
              static_cast<long long>(rep.landmarks), rep.wire_bytes / 1e6, (*cache)->bytes() / 1e6,
              f.cache.budget_mb);
  for (const auto& e : rep.errors) std::printf("  error: %s\n", e.c_str());
  return rep.failed ? 1 : 0;
}

void RegisterPreload(CLI::App& app, Action& action) {
  static PreloadFlags f;
  CLI::App* pre = app.add_subcommand(
      "preload", "fetch the tiles of a region or corridor into the onboard cache");
  pre->footer(
      "Streams the region's tiles (TileService.StreamRegion). Tiles already cached are sent as\n"
      "held and come back not modified, without landmarks; a stream broken by the link resumes\n"
      "with its token, and a preload run again skips what is current.\n\n"
      "Examples:\n"
      "  navmark preload --token-file aircraft.token --bbox -97.70,47.37,-97.64,47.40\n"
      "  navmark preload --token-file aircraft.token --corridor \"-97.7 47.38, -97.5 47.40\" "
      "--width 2000");
  pre->add_option("--server", f.server, "navmark-server address")->capture_default_str();
  pre->add_option("--token-file", f.token_file, "file holding the bearer token")->required();
  pre->add_option("--tls-ca", f.tls_ca, "PEM of the CA that signed the server's certificate (TLS)");
  auto* b = pre->add_option("--bbox", f.bbox, "west,south,east,north in degrees");
  auto* c =
      pre->add_option("--corridor", f.corridor, "polyline \"lon lat, lon lat, ...\" in degrees");
  b->excludes(c);
  pre->add_option("--width", f.width_m, "corridor width (m)")->capture_default_str();
  pre->add_option("--zoom", f.zoom, "tile zoom")->capture_default_str();
  pre->add_option("--kind", f.kind, "descriptor kind")->capture_default_str();
  pre->add_option("-k", f.k, "landmarks per tile")->capture_default_str();
  pre->add_option("--min-scale", f.min_scale, "absolute-scale window, metres");
  pre->add_option("--max-scale", f.max_scale, "absolute-scale window, metres (0: none)");
  pre->add_option("--min-navrank", f.min_navrank, "NavRank floor");
  pre->add_option("--cache", f.cache.dir, "cache folder")->capture_default_str();
  pre->add_option("--budget-mb", f.cache.budget_mb, "cache size budget (MB)")
      ->capture_default_str();
  pre->callback([&] { action = [&] { return Preload(f); }; });
}

// cache list | verify | clear
void RegisterCacheMaintenance(CLI::App& app, Action& action) {
  static CacheFlags cf;
  CLI::App* cache = app.add_subcommand("cache", "the onboard tile cache: list, verify, clear");
  cache->require_subcommand(1);
  // `navmark cache list --cache DIR` and `navmark cache --cache DIR list` both work.
  cache->fallthrough();
  cache->add_option("--cache", cf.dir, "cache folder")->capture_default_str();
  cache->add_option("--budget-mb", cf.budget_mb, "cache size budget (MB)")->capture_default_str();
  cache->add_subcommand("list", "one line per cached tile: tile, landmarks, size, etag, age")
      ->callback([&] {
        action = [&] {
          auto c = OpenCache(cf);
          if (!c.ok()) return Fail(c.status().message());
          const int64_t now = std::chrono::duration_cast<std::chrono::seconds>(
                                  std::chrono::system_clock::now().time_since_epoch())
                                  .count();
          auto entries = (*c)->List();
          for (const auto& e : entries) {
            std::printf("%-18s query %s  %7lld landmarks  %8.1f kB  etag %s  age %lld s\n",
                        common::ToString(e.tile).c_str(), e.query_key.c_str(),
                        static_cast<long long>(e.landmarks), e.bytes / 1e3, e.etag.c_str(),
                        static_cast<long long>(now - e.fetched_unix));
          }
          std::printf("%zu tiles, %.1f MB of %.0f MB\n", entries.size(), (*c)->bytes() / 1e6,
                      cf.budget_mb);
          return 0;
        };
      });
  cache->add_subcommand("verify", "read every entry, check its checksum, drop corrupt ones")
      ->callback([&] {
        action = [&] {
          auto c = OpenCache(cf);
          if (!c.ok()) return Fail(c.status().message());
          auto r = (*c)->Verify();
          std::printf("%lld entries sound (%.1f MB), %lld corrupt dropped\n",
                      static_cast<long long>(r.entries), r.bytes / 1e6,
                      static_cast<long long>(r.corrupt_dropped));
          return r.corrupt_dropped ? 1 : 0;
        };
      });
  cache->add_subcommand("clear", "remove every cached tile")->callback([&] {
    action = [&] {
      auto c = OpenCache(cf);
      if (!c.ok()) return Fail(c.status().message());
      const auto n = (*c)->List().size();
      auto s = (*c)->Clear();
      if (!s.ok()) return Fail(s.message());
      std::printf("removed %zu tiles from %s\n", n, cf.dir.c_str());
      return 0;
    };
  });
}

}  // namespace

void RegisterCache(CLI::App& app, GlobalFlags&, Action& action) {
  RegisterPreload(app, action);
  RegisterCacheMaintenance(app, action);
}

}  // namespace navmark::cli
