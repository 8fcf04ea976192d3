#include "bench_support.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "server/store/migrations.h"

namespace navmark::bench {
namespace fs = std::filesystem;

namespace {
std::vector<ThrowawayPostgis*>& LiveClusters() {
  static std::vector<ThrowawayPostgis*> live;
  return live;
}
}  // namespace

void Check(const common::Status& s, const std::string& what) {
  if (s.ok()) return;
  std::fprintf(stderr, "bench: %s: %s\n", what.c_str(), s.ToString().c_str());
  // A copy: TearDown() leaves the list alone, but exit must not walk a list being changed.
  for (ThrowawayPostgis* pg : std::vector<ThrowawayPostgis*>(LiveClusters())) pg->TearDown();
  std::exit(1);
}

TempFolder::TempFolder() {
  char tmpl[] = "/tmp/navmark-bench-data-XXXXXX";
  if (!mkdtemp(tmpl)) std::exit(1);
  path_ = tmpl;
}

TempFolder::~TempFolder() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

ThrowawayPostgis::ThrowawayPostgis() {
  char tmpl[] = "/tmp/navmark-bench-XXXXXX";
  if (!mkdtemp(tmpl)) std::exit(1);
  dir_ = tmpl;
  fs::permissions(dir_, fs::perms::owner_all | fs::perms::group_exec | fs::perms::others_exec);
  server::embedded::ClusterOptions o;
  o.root = fs::path(dir_) / "db";
  o.database = "bench_admin";
  auto c = server::embedded::Cluster::Locate(o);
  Check(c.status(), "locating PostgreSQL");
  cluster_ = std::make_unique<server::embedded::Cluster>(std::move(*c));
  LiveClusters().push_back(this);
  Check(cluster_->Start(), "starting the benchmark cluster");
}

void ThrowawayPostgis::TearDown() {
  if (replica_) (void)replica_->Stop();
  if (cluster_) (void)cluster_->Stop();
  replica_.reset(), cluster_.reset();
  std::error_code ec;
  if (!dir_.empty()) fs::remove_all(dir_, ec);
  dir_.clear();
}

ThrowawayPostgis::~ThrowawayPostgis() {
  TearDown();
  auto& live = LiveClusters();
  live.erase(std::remove(live.begin(), live.end(), this), live.end());
}

std::string ThrowawayPostgis::FreshDatabase(const std::string& name, int up_to_version) {
  auto admin = server::store::Connection::Open(cluster_->ConnInfoFor("postgres"));
  Check(admin.status(), "connecting");
  Check(admin->Execute("DROP DATABASE IF EXISTS " + name + " WITH (FORCE)"), "drop");
  Check(admin->Execute("CREATE DATABASE " + name), "create");
  const std::string info = cluster_->ConnInfoFor(name);
  auto conn = server::store::Connection::Open(info);
  Check(conn.status(), "connecting");
  std::vector<server::store::Migration> migrations;
  for (const auto& m : server::store::BuiltinMigrations())
    if (m.version <= up_to_version) migrations.push_back(m);
  Check(server::store::ApplyMigrations(*conn, migrations).status(), "migrate");
  return info;
}

std::string ThrowawayPostgis::StartReplica(const std::string& database) {
  server::embedded::ClusterOptions o;
  o.root = fs::path(dir_) / "replica";
  o.primary_conninfo = cluster_->ConnInfoFor("postgres");
  auto c = server::embedded::Cluster::Locate(o);
  Check(c.status(), "locating the replica");
  replica_ = std::make_unique<server::embedded::Cluster>(std::move(*c));
  Check(replica_->Start(), "starting the replica");
  return replica_->ConnInfoFor(database);
}

void InsertSyntheticSource(server::store::Connection& conn, int id) {
  Check(conn.Execute("INSERT INTO reference_sources (id, path, content_sha256, settings_sha256, "
                     "settings, descriptor_kind, crs_name, crs_wkt, gsd_m, width_px, height_px, "
                     "footprint) VALUES (" +
                     std::to_string(id) + ", 'synthetic', 'a', 'b" + std::to_string(id) +
                     "', '{}', 1, "
                     "'none', '', 1, 1, 1, ST_GeomFromText('POLYGON((0 0,1 0,1 1,0 0))', 4326))"),
        "inserting a synthetic source");
}

server::store::WriteReport WriteSyntheticLandmarks(server::store::Connection& conn,
                                                   const common::TileId& origin, int nx, int ny,
                                                   int64_t per_tile,
                                                   const server::store::WriterOptions& options,
                                                   int source_id) {
  InsertSyntheticSource(conn, source_id);
  std::mt19937_64 rng(source_id);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<uint8_t> desc(64);
  Check(conn.Execute("BEGIN"), "begin");
  auto writer = server::store::LandmarkWriter::Begin(conn, source_id,
                                                     common::DescriptorKind::kBrisk, options);
  Check(writer.status(), "writer");
  const int64_t total = per_tile * nx * ny;
  for (int64_t i = 0; i < total; ++i) {
    const common::TileId t{15, origin.x + static_cast<uint32_t>(i % nx),
                           origin.y + static_cast<uint32_t>((i / nx) % ny)};
    const auto b = common::TileBounds(t);
    // Eight bytes from each draw: one draw a byte took longer than the writer's own sort.
    for (size_t j = 0; j < desc.size(); j += 8) {
      const uint64_t r = rng();
      std::memcpy(desc.data() + j, &r, 8);
    }
    writer->Add({b.min_lon + u(rng) * (b.max_lon - b.min_lon),
                 b.min_lat + u(rng) * (b.max_lat - b.min_lat), 500 + 50 * u(rng), 1.0f, 5.0f,
                 static_cast<int64_t>(common::PackTileId(t)), static_cast<float>(2 + 60 * u(rng)),
                 static_cast<float>(359.9 * u(rng)), static_cast<float>(200 * u(rng)),
                 desc.data()});
    if (i % 4096 == 0) Check(writer->MaybeFlush(), "copy");
  }
  auto rep = writer->Finish();
  Check(rep.status(), "finish");
  Check(conn.Execute("COMMIT"), "commit");
  return *rep;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double idx = p / 100.0 * (v.size() - 1);
  const size_t lo = static_cast<size_t>(idx);
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (idx - lo) * (v[hi] - v[lo]);
}

double Median(std::vector<double> v) { return Percentile(std::move(v), 50); }

int64_t RssBytes() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stoll(line.substr(6)) * 1024;
  }
  return 0;
}

std::string MachineLine() {
  std::ifstream cpu("/proc/cpuinfo");
  std::string line, model = "unknown cpu";
  while (std::getline(cpu, line)) {
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  }
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s, %ld cores, %.0f GB RAM, PostgreSQL %s", model.c_str(),
                sysconf(_SC_NPROCESSORS_ONLN), pages * static_cast<double>(page) / 1e9, "15");
  return buf;
}

}  // namespace navmark::bench
