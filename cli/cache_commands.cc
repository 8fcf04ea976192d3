// navmark preload ... and navmark cache list | verify | clear
#include <grpcpp/create_channel.h>
#include <grpcpp/security/credentials.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "cli/commands.h"
#include "cli/link.h"
#include "cli/region_flags.h"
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

struct PreloadFlags {
  CacheFlags cache;
  RegionFlags region;
  std::string server = "127.0.0.1:50051", token_file, kind = "brisk", tls_ca;
  double min_scale = 0, max_scale = 0;
  int k = 10000, min_navrank = 0;
  bool dry_run = false;
};

// The region and query of a preload from its flags.
common::StatusOr<v1::StreamRegionRequest> RegionRequest(const PreloadFlags& f) {
  NAVMARK_ASSIGN_OR_RETURN(const common::DescriptorKind kd, common::ParseDescriptorKind(f.kind));
  v1::TileQuery q;
  q.set_kind(static_cast<v1::DescriptorKind>(kd));
  q.set_k(static_cast<uint32_t>(f.k));
  q.set_min_scale_m(static_cast<float>(f.min_scale));
  q.set_max_scale_m(static_cast<float>(f.max_scale));
  q.set_min_navrank(static_cast<uint32_t>(f.min_navrank));
  return RegionRequestFrom(f.region, q);
}

// preload --dry-run: what the preload would fetch, from TileService.SurveyRegion, and what the
// cache already holds current. Writes nothing (a cache folder that does not exist is not made).
common::Status PreloadPlan(const PreloadFlags& f, const v1::StreamRegionRequest& req,
                           const std::string& token,
                           const std::shared_ptr<grpc::ChannelCredentials>& creds) {
  std::unique_ptr<client::cache::TileCache> cache;
  if (std::filesystem::is_directory(f.cache.dir)) {
    auto c = OpenCache(f.cache);
    if (!c.ok()) return c.status();
    cache = std::move(*c);
  }
  auto channel = ServerChannel(f.server, creds);
  if (!channel.ok()) return channel.status();
  common::LazyProgressBar bar("survey");
  client::cache::StreamPreloadOptions opt;
  opt.progress = bar.Callback();
  auto rep = client::cache::SurveyRegion(*channel, token, cache.get(), req, opt);
  bar.Finish();
  if (!rep.error.empty()) return Failure(rep.error);
  int64_t fetch = 0, current = 0, stale = 0, empty = 0, landmarks = 0, bytes = 0;
  for (const auto& t : rep.tiles) {
    if (t.held_current()) {
      ++current;
      continue;
    }
    const common::TileId id{static_cast<int>(t.tile().z()), t.tile().x(), t.tile().y()};
    if (cache && cache->Get(id, req.query()).ok()) ++stale;
    ++fetch;
    empty += t.landmarks() == 0;
    landmarks += t.landmarks();
    bytes += static_cast<int64_t>(t.reply_bytes());
  }
  std::printf("preload plan: %s tiles at zoom %d (dry run: nothing fetched or written)\n",
              Thousands(static_cast<int64_t>(rep.tiles.size())).c_str(), f.region.zoom);
  std::printf("  would fetch : %s tiles, %s landmarks, about %.2f MB\n", Thousands(fetch).c_str(),
              Thousands(landmarks).c_str(), bytes / 1e6);
  std::printf("                of which %s cached with an older etag, %s without landmarks\n",
              Thousands(stale).c_str(), Thousands(empty).c_str());
  std::printf("  current     : %s tiles already in %s, not fetched again\n",
              Thousands(current).c_str(), cache ? f.cache.dir.c_str() : "(no cache folder yet)");
  const double now_mb = cache ? cache->bytes() / 1e6 : 0;
  std::printf(
      "  cache       : %.1f MB now, about %.1f MB after, of a %.0f MB budget%s\n", now_mb,
      now_mb + bytes / 1e6, f.cache.budget_mb,
      now_mb + bytes / 1e6 > f.cache.budget_mb ? ": over budget, older tiles would go" : "");
  return common::OkStatus();
}

common::Status Preload(const PreloadFlags& f) {
  auto req = RegionRequest(f);
  if (!req.ok()) return req.status();
  auto token = ReadToken(f.token_file);
  if (!token.ok()) return token.status();
  if (f.dry_run) {
    auto creds = ChannelCredentials(f.tls_ca);
    if (!creds.ok()) return creds.status();
    return PreloadPlan(f, *req, *token, *creds);
  }
  auto cache = OpenCache(f.cache);
  if (!cache.ok()) return cache.status();
  auto creds = ChannelCredentials(f.tls_ca);
  if (!creds.ok()) return creds.status();
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(256 << 20);
  auto channel = ServerChannel(f.server, *creds, args);
  if (!channel.ok()) return channel.status();
  common::LazyProgressBar bar("preload");
  client::cache::StreamPreloadOptions opt;
  opt.progress = bar.Callback();
  auto rep = client::cache::PreloadRegion(*channel, *token, **cache, *req, opt);
  bar.Finish();
  std::printf("preloaded %lld tiles at zoom %d into %s in %.1f s\n",
              static_cast<long long>(rep.tiles), f.region.zoom, f.cache.dir.c_str(), rep.seconds);
  std::printf("  fetched %lld, unchanged %lld, failed %lld, stream resumed %lld time(s)\n",
              static_cast<long long>(rep.fetched), static_cast<long long>(rep.not_modified),
              static_cast<long long>(rep.failed), static_cast<long long>(rep.resumes));
  std::printf("  %lld landmarks, %.1f MB on the wire, cache now %.1f MB of %.0f MB\n",
              static_cast<long long>(rep.landmarks), rep.wire_bytes / 1e6, (*cache)->bytes() / 1e6,
              f.cache.budget_mb);
  for (const auto& e : rep.errors) std::printf("  error: %s\n", e.c_str());
  if (rep.failed) {
    return Failure(std::to_string(rep.failed) +
                   " tile(s) failed (listed above): run preload again to fetch them");
  }
  return common::OkStatus();
}

void RegisterPreload(CLI::App& app, Action& action) {
  static PreloadFlags f;
  CLI::App* pre = app.add_subcommand(
      "preload", "fetch the tiles of a region or corridor into the onboard cache");
  pre->footer(
      "Streams the region's tiles (TileService.StreamRegion). Tiles already cached are sent as\n"
      "held and come back not modified, without landmarks; a stream broken by the link resumes\n"
      "with its token, and a preload run again skips what is current. --dry-run asks the server\n"
      "what the preload would fetch (TileService.SurveyRegion): tiles, landmarks, MB, and which\n"
      "cached tiles are already current; it fetches and writes nothing.\n\n"
      "Examples:\n"
      "  navmark preload --token-file aircraft.token --bbox -97.70,47.37,-97.64,47.40 --dry-run\n"
      "  navmark preload --token-file aircraft.token --bbox -97.70,47.37,-97.64,47.40\n"
      "  navmark preload --token-file aircraft.token --corridor \"-97.7 47.38, -97.5 47.40\" "
      "--width 2000");
  pre->add_option("--server", f.server, kServerHelp)->capture_default_str();
  pre->add_option("--token-file", f.token_file, "file holding the bearer token")->required();
  pre->add_option("--tls-ca", f.tls_ca, "PEM of the CA that signed the server's certificate (TLS)");
  AddRegionFlags(pre, f.region);
  pre->add_option("--kind", f.kind, "descriptor kind")->capture_default_str();
  pre->add_option("-k", f.k, "landmarks per tile")->capture_default_str();
  pre->add_option("--min-scale", f.min_scale, "absolute-scale window, metres");
  pre->add_option("--max-scale", f.max_scale, "absolute-scale window, metres (0: none)");
  pre->add_option("--min-navrank", f.min_navrank, "NavRank floor");
  pre->add_option("--cache", f.cache.dir, "cache folder")->capture_default_str();
  pre->add_option("--budget-mb", f.cache.budget_mb, "cache size budget (MB)")
      ->capture_default_str();
  pre->add_flag("--dry-run", f.dry_run,
                "say what would be fetched (tiles, landmarks, MB, what is current) and stop");
  pre->callback([&] { action = [&] { return Report(Preload(f)); }; });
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
        action = Command([&]() -> common::Status {
          auto c = OpenCache(cf);
          if (!c.ok()) return c.status();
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
          return common::OkStatus();
        });
      });
  cache->add_subcommand("verify", "read every entry, check its checksum, drop corrupt ones")
      ->callback([&] {
        action = Command([&]() -> common::Status {
          auto c = OpenCache(cf);
          if (!c.ok()) return c.status();
          auto r = (*c)->Verify();
          std::printf("%lld entries sound (%.1f MB), %lld corrupt dropped\n",
                      static_cast<long long>(r.entries), r.bytes / 1e6,
                      static_cast<long long>(r.corrupt_dropped));
          if (r.corrupt_dropped) {
            return Failure(std::to_string(r.corrupt_dropped) +
                           " corrupt entries were dropped: run preload again to fetch them");
          }
          return common::OkStatus();
        });
      });
  cache->add_subcommand("clear", "remove every cached tile")->callback([&] {
    action = Command([&]() -> common::Status {
      auto c = OpenCache(cf);
      if (!c.ok()) return c.status();
      const auto n = (*c)->List().size();
      auto s = (*c)->Clear();
      if (!s.ok()) return s;
      std::printf("removed %zu tiles from %s\n", n, cf.dir.c_str());
      return common::OkStatus();
    });
  });
}

}  // namespace

void RegisterCache(CLI::App& app, GlobalFlags&, Action& action) {
  RegisterPreload(app, action);
  RegisterCacheMaintenance(app, action);
}

}  // namespace navmark::cli
