// navmark db start | stop | status | url | migrate | summary | compare-sources
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>

#include "cli/commands.h"
#include "cli/home.h"
#include "server/compare/source_comparison.h"
#include "server/compare/source_consensus.h"
#include "server/store/landmark_store.h"
#include "server/store/migrations.h"

namespace navmark::cli {

namespace {

common::Status PrintSummary(const std::string& conninfo) {
  auto conn = server::store::Connection::Open(conninfo);
  if (!conn.ok()) return conn.status();
  auto store = server::store::LandmarkStore::Open(*conn);
  if (!store.ok()) return store.status();
  auto s = store->Summary();
  if (!s.ok()) return s.status();
  std::printf("NavMark landmark store (schema version %d, base tile zoom %d)\n", s->schema_version,
              s->base_zoom);
  std::printf("  landmarks : %s in %s tiles, %.1f MB on disk\n", Thousands(s->landmarks).c_str(),
              Thousands(s->tiles).c_str(), s->table_bytes / 1e6);
  for (const auto& [kind, n] : s->landmarks_by_kind) {
    std::printf("              %s %s\n", Thousands(n).c_str(), kind.c_str());
  }
  if (s->landmarks > 0) {
    std::printf("  extent    : lon %.5f .. %.5f, lat %.5f .. %.5f\n", s->min_lon, s->max_lon,
                s->min_lat, s->max_lat);
    std::printf("  heights   : %.1f .. %.1f m above the WGS-84 ellipsoid\n", s->min_height,
                s->max_height);
    std::printf("  NavRank   : %d .. %d, mean %.1f\n", s->min_navrank, s->max_navrank,
                s->mean_navrank);
  }
  std::printf("  sources   : %zu\n", s->sources.size());
  for (const auto& src : s->sources) {
    std::printf("    #%d %s\n       %s, %s, GSD %.2f m, imaged %s, ingested %s UTC\n", src.id,
                src.path.c_str(), src.kind.c_str(), src.crs_name.c_str(), src.gsd_m,
                src.acquisition_date.empty() ? "(date not given)" : src.acquisition_date.c_str(),
                src.ingested_at.c_str());
    std::printf("       %s landmarks over %.2f km2: %.0f per km2\n",
                Thousands(src.landmarks).c_str(), src.area_km2,
                src.area_km2 > 0 ? src.landmarks / src.area_km2 : 0.0);
    std::printf("       NavRank by 32s (0-31 .. 224-255):");
    for (int64_t n : src.navrank_histogram) std::printf(" %s", Thousands(n).c_str());
    std::printf("\n");
  }
  return common::OkStatus();
}

// Every overlapping pair of template sources measured against each other and stored; a line
// per pair on stdout, progress on stderr.
common::Status CompareSources(const std::string& conninfo,
                              const server::compare::CompareOptions& o) {
  auto conn = server::store::Connection::Open(conninfo);
  if (!conn.ok()) return conn.status();
  auto store = server::store::LandmarkStore::Open(*conn);
  if (!store.ok()) return store.status();
  auto done = server::compare::CompareSources(
      *conn, o, [](int i, int n, const server::store::OverlappingSources& p) {
        std::fprintf(stderr, "[%d/%d] source %d against %d (%.2f km2 of overlap)\n", i + 1, n, p.a,
                     p.b, p.overlap_km2);
      });
  if (!done.ok()) return done.status();
  if (done->empty()) {
    std::printf(
        "no two template sources overlap%s: nothing to compare (ingest another year of the same "
        "ground with --detector template)\n",
        o.only_source > 0 ? (" with source " + std::to_string(o.only_source)).c_str() : "");
    return common::OkStatus();
  }
  std::printf(
      "source b's position of the same ground minus source a's (m), median over a's "
      "templates:\n");
  std::printf("  %-4s %-4s %9s %9s %15s %8s %8s %8s %8s\n", "a", "b", "north", "east", "matched",
              "sigma_n", "sigma_e", "spread_n", "spread_e");
  for (const auto& c : *done) {
    const auto& f = c.offset;
    std::printf("  %-4d %-4d %+9.2f %+9.2f %7d of %-5d %8.2f %8.2f %8.2f %8.2f%s\n", f.source_a,
                f.source_b, f.offset_north_m, f.offset_east_m, f.matched, f.samples,
                f.sigma_north_m, f.sigma_east_m, f.spread_north_m, f.spread_east_m,
                c.stored ? "" : "  (not stored)");
    if (!c.note.empty()) std::printf("       %s\n", c.note.c_str());
  }
  // The network of every pair the store holds (measured now or before).
  auto stored = server::store::ListSourceOffsets(*conn);
  if (!stored.ok()) return stored.status();
  std::map<int, std::string> paths;
  for (const auto& c : *done) paths[c.pair.a] = c.pair.a_path, paths[c.pair.b] = c.pair.b_path;
  std::printf("\neach source against the consensus of those it overlaps (their mean; m):\n");
  std::printf("  %-6s %9s %9s %8s %8s %6s %11s  %s\n", "source", "north", "east", "sigma_n",
              "sigma_e", "pairs", "misclosure", "path");
  for (const auto& s : server::compare::SourceConsensus(*stored)) {
    const auto p = paths.find(s.source_id);
    std::printf("  %-6d %+9.2f %+9.2f %8.2f %8.2f %6d %11.2f  %s\n", s.source_id, s.north_east.x(),
                s.north_east.y(), s.sigma.x(), s.sigma.y(), s.pairs, s.misclosure_m,
                p == paths.end() ? "" : std::filesystem::path(p->second).filename().c_str());
  }
  return common::OkStatus();
}

// Which cluster a db subcommand means: the embedded one, a read replica of it (--replica NAME:
// a hot standby in <home>/replicas/NAME), or the highly available one (--ha: Patroni and etcd
// in <home>/ha; on start, --ha N nodes; on url, --ha-standby K its node K as a replica).
struct DbTarget {
  std::string replica;
  int ha_nodes = 0;
  bool ha = false;
  int ha_standby = 0;
};

common::Status StartCluster(const std::string& home, const DbTarget& t) {
  if (t.ha_nodes > 0) {
    auto c = LocateHaCluster(home, t.ha_nodes);
    if (!c.ok()) return c.status();
    if (c->Exists() && c->nodes() != t.ha_nodes) {
      return Failure("the highly available cluster in " + c->root().string() + " has " +
                     std::to_string(c->nodes()) + " nodes, not " + std::to_string(t.ha_nodes) +
                     ": start it with --ha " + std::to_string(c->nodes()) +
                     ", or stop it and remove the folder to make it anew");
    }
    server::store::MigrationReport rep;
    auto s = c->Start(&rep);
    if (!s.ok()) return s;
    const auto p = c->Primary();
    std::printf(
        "highly available PostGIS running in %s: %d nodes, primary node%d (schema version "
        "%d, %d migration(s) applied now)\n",
        c->root().string().c_str(), c->nodes(), p ? *p + 1 : 0, rep.schema_version, rep.applied);
    std::printf("connect with: psql \"%s\"\n", c->ConnInfo().c_str());
    return common::OkStatus();
  }
  auto c = LocateCluster(home, t.replica);
  if (!c.ok()) return c.status();
  server::store::MigrationReport rep;
  auto s = c->Start(&rep);
  if (!s.ok()) return s;
  if (c->is_replica()) {
    std::printf("read replica running in %s, following the embedded primary\n",
                c->root().string().c_str());
  } else {
    std::printf("embedded PostGIS running in %s (schema version %d, %d migration(s) applied now)\n",
                c->root().string().c_str(), rep.schema_version, rep.applied);
  }
  std::printf("connect with: psql \"%s\"\n", c->ConnInfo().c_str());
  return common::OkStatus();
}

common::Status StopCluster(const std::string& home, const DbTarget& t) {
  if (t.ha) {
    auto c = LocateHaCluster(home);
    if (!c.ok()) return c.status();
    auto s = c->Stop();
    if (!s.ok()) return s;
    std::printf("highly available PostGIS stopped (%s)\n", c->root().string().c_str());
    return common::OkStatus();
  }
  auto c = LocateCluster(home, t.replica);
  if (!c.ok()) return c.status();
  auto s = c->Stop();
  if (!s.ok()) return s;
  std::printf("%s stopped (%s)\n", c->is_replica() ? "read replica" : "embedded PostGIS",
              c->root().string().c_str());
  return common::OkStatus();
}

int ClusterStatus(const std::string& home, const DbTarget& t) {
  if (t.ha) {
    auto c = LocateHaCluster(home);
    if (!c.ok()) return Fail(c.status().message());
    if (!c->Exists()) {
      std::printf("%s: not made (start it with `navmark db start --ha 3`)\n",
                  c->root().string().c_str());
      return 3;
    }
    std::printf("%s: %d nodes\n", c->root().string().c_str(), c->nodes());
    std::printf("  %-6s %-8s %-9s %s\n", "node", "role", "timeline", "patroni");
    int primaries = 0;
    for (const auto& m : c->Members()) {
      primaries += m.role == "primary";
      std::printf("  %-6s %-8s %-9d %s\n", m.name.c_str(), m.role.c_str(), m.timeline,
                  m.patroni_pid > 0 ? "running" : "stopped");
    }
    return primaries == 1 ? 0 : 3;
  }
  auto c = LocateCluster(home, t.replica);
  if (!c.ok()) return Fail(c.status().message());
  auto running = c->IsRunning();
  if (!running.ok()) return Fail(running.status().message());
  std::printf("%s: %s\n", c->root().string().c_str(), *running ? "running" : "stopped");
  return *running ? 0 : 3;
}

common::Status PrintUrl(const std::string& home, const DbTarget& t) {
  if (t.ha || t.ha_standby > 0) {
    auto c = LocateHaCluster(home);
    if (!c.ok()) return c.status();
    if (!c->Exists())
      return Failure("there is no highly available cluster in " + c->root().string() +
                     ": `navmark db start --ha 3`");
    if (t.ha_standby > c->nodes()) {
      return Failure("the cluster has " + std::to_string(c->nodes()) + " nodes");
    }
    std::printf("%s\n", t.ha_standby > 0 ? c->StandbyConnInfo(t.ha_standby - 1).c_str()
                                         : c->ConnInfo().c_str());
    return common::OkStatus();
  }
  if (!t.replica.empty()) {
    auto c = LocateCluster(home, t.replica);
    if (!c.ok()) return c.status();
    auto running = c->IsRunning();
    if (!running.ok()) return running.status();
    if (!*running) {
      return Failure("the read replica " + t.replica + " (" + c->root().string() +
                     ") is not running: start it with `navmark db start --replica " + t.replica +
                     "`");
    }
    std::printf("%s\n", c->ConnInfo().c_str());
    return common::OkStatus();
  }
  auto u = ResolveDatabase("", home);
  if (!u.ok()) return u.status();
  std::printf("%s\n", u->c_str());
  return common::OkStatus();
}

}  // namespace

void RegisterDb(CLI::App& app, GlobalFlags& g, Action& action) {
  CLI::App* db = app.add_subcommand("db", "the embedded PostgreSQL + PostGIS cluster");
  db->footer(
      "The cluster lives in a folder of the checkout (--home, NAVMARK_HOME), listens on a\n"
      "private unix socket only, and runs as the 'postgres' account when started by root.\n\n"
      "Examples:\n  navmark db start\n  psql \"$(navmark db url)\"\n  navmark db summary\n"
      "  navmark db migrate --db 'host=db.example dbname=navmark user=operator'\n"
      "  navmark db start --replica r1   (a read replica of it)\n  navmark db stop");
  db->require_subcommand(1);

  static DbTarget target;
  const auto add_ha = [](CLI::App* sub) {
    sub->add_flag("--ha", target.ha,
                  "the highly available cluster (Patroni and etcd, <home>/ha) instead");
  };
  const auto add_replica = [](CLI::App* sub) {
    sub->add_option("--replica", target.replica,
                    "a read replica of the embedded cluster instead (a hot standby in "
                    "<home>/replicas/NAME with its own socket, copied on first start)");
  };
  CLI::App* start =
      db->add_subcommand("start", "create the cluster on first use, start it, apply migrations");
  add_replica(start);
  start
      ->add_option("--ha", target.ha_nodes,
                   "a highly available cluster of this many nodes instead (Patroni and etcd in "
                   "<home>/ha: a primary and standbys, one synchronous; a dead primary is "
                   "replaced by a standby within seconds)")
      ->check(CLI::Range(2, 9))
      ->excludes("--replica");
  start->footer(
      "A replica follows the primary by PostgreSQL's streaming replication; the primary must\n"
      "be running when the replica is first started (it is copied with pg_basebackup).\n\n"
      "Examples:\n  navmark db start\n  navmark db start --replica r1\n"
      "  psql \"$(navmark db url --replica r1)\"\n  navmark db start --ha 3\n"
      "  navmark-server --db \"$(navmark db url --ha)\" --tokens tokens.txt");
  start->callback([&] { action = Command([&] { return StartCluster(g.home, target); }); });
  CLI::App* stop =
      db->add_subcommand("stop", "stop the embedded cluster (fast shutdown; data is kept)");
  add_replica(stop);
  add_ha(stop);
  stop->callback([&] { action = Command([&] { return StopCluster(g.home, target); }); });
  CLI::App* status = db->add_subcommand(
      "status", "say whether the embedded cluster runs; exit 0 if it does, 3 if not");
  add_replica(status);
  add_ha(status);
  status->callback([&] { action = [&] { return ClusterStatus(g.home, target); }; });
  CLI::App* url =
      db->add_subcommand("url", "print the libpq connection string (psql \"$(navmark db url)\")");
  add_replica(url);
  add_ha(url);
  url->add_option("--ha-standby", target.ha_standby,
                  "node K of the highly available cluster as a read replica "
                  "(target_session_attrs=standby), for navmark-server --db-replica")
      ->check(CLI::Range(1, 9));
  url->callback([&] { action = Command([&] { return PrintUrl(g.home, target); }); });
  static std::string db_url;
  CLI::App* migrate = db->add_subcommand("migrate", "apply pending migrations to a database");
  migrate->add_option("--db", db_url, "libpq connection string (default: the embedded cluster)");
  migrate->callback([&] {
    action = Command([&]() -> common::Status {
      auto url = ResolveDatabase(db_url, g.home);
      if (!url.ok()) return url.status();
      auto conn = server::store::Connection::Open(*url);
      if (!conn.ok()) return conn.status();
      auto rep = server::store::ApplyMigrations(*conn, server::store::BuiltinMigrations());
      if (!rep.ok()) return rep.status();
      std::printf("schema version %d (%d migration(s) applied now, %d already)\n",
                  rep->schema_version, rep->applied, rep->already_applied);
      return common::OkStatus();
    });
  });
  CLI::App* summary = db->add_subcommand(
      "summary",
      "print what the database holds: totals, and per source its date, kind, count, "
      "density and NavRank histogram");
  summary->footer(
      "Example:\n  navmark db summary\n  navmark db summary --db 'host=db.example dbname=navmark'");
  summary->add_option("--db", db_url, "libpq connection string (default: the embedded cluster)");
  summary->callback([&] {
    action = Command([&]() -> common::Status {
      auto url = ResolveDatabase(db_url, g.home);
      if (!url.ok()) return url.status();
      return PrintSummary(*url);
    });
  });

  static server::compare::CompareOptions compare;
  CLI::App* cmp = db->add_subcommand(
      "compare-sources",
      "measure how far each template source places the ground from every other one it "
      "overlaps (the registration of one year's imagery against another's) and keep it in the "
      "store (table source_offsets)");
  cmp->footer(
      "Each of source a's templates (a sample spread over the overlap) is correlated, by the\n"
      "aircraft's template matcher, with source b's templates around it. The offset is the\n"
      "median, spread how much it wanders from template to template. An offset of metres is\n"
      "what fixes over that ground will show whichever year the map holds: calibrate there\n"
      "(navmark calibrate) or fly the source the fixes agree with.\n\n"
      "Examples:\n  navmark db compare-sources\n  navmark db compare-sources --source 3 "
      "--samples 5000");
  cmp->add_option("--db", db_url, "libpq connection string (default: the embedded cluster)");
  cmp->add_option("--source", compare.only_source, "only the pairs with this source id")
      ->check(CLI::PositiveNumber);
  cmp->add_option("--samples", compare.samples,
                  "templates of the first source correlated per pair, spread over the overlap")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  cmp->add_option("--radius", compare.offset.radius_m, "the largest offset looked for per axis, m")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str();
  cmp->add_option("--min-score", compare.offset.min_score,
                  "normalised correlation a template's match must reach")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmp->callback([&] {
    action = Command([&]() -> common::Status {
      auto url = ResolveDatabase(db_url, g.home);
      if (!url.ok()) return url.status();
      return CompareSources(*url, compare);
    });
  });
}

}  // namespace navmark::cli
