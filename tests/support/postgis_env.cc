#include "support/postgis_env.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>

#include "server/embedded/cluster.h"
#include "server/store/migrations.h"
#include "support/test_files.h"

namespace navmark::testing {
namespace fs = std::filesystem;

namespace {

struct Server {
  std::unique_ptr<server::embedded::Cluster> cluster;  // null when NAVMARK_TEST_DB is used
  std::string admin;
  std::string base;  // NAVMARK_TEST_DB, to which " dbname=..." is appended
  fs::path dir;
  bool template_ready = false;
};

Server& TheServer() {
  static Server* s = [] {
    auto* srv = new Server();
    if (const char* ext = std::getenv("NAVMARK_TEST_DB"); ext && *ext) {
      srv->base = ext;
      srv->admin = srv->base;
      return srv;
    }
    char tmpl[] = "/tmp/navmark-test-XXXXXX";
    if (!mkdtemp(tmpl)) {
      ADD_FAILURE() << "cannot make a temporary folder for the test cluster";
      std::abort();
    }
    srv->dir = tmpl;
    LetTheClusterAccountEnter(srv->dir.string());
    server::embedded::ClusterOptions o;
    o.root = srv->dir / "db";
    o.database = "navmark_admin";
    auto c = server::embedded::Cluster::Locate(o);
    if (!c.ok()) {
      std::fprintf(stderr, "test cluster: %s\n", c.status().ToString().c_str());
      std::abort();
    }
    srv->cluster = std::make_unique<server::embedded::Cluster>(std::move(*c));
    // Start() also migrates navmark_admin; harmless, and proves the path works.
    auto st = srv->cluster->Start();
    if (!st.ok()) {
      std::fprintf(stderr, "test cluster did not start: %s\n", st.ToString().c_str());
      std::abort();
    }
    srv->admin = srv->cluster->ConnInfoFor("postgres");
    return srv;
  }();
  return *s;
}

class PostgisEnvironment : public ::testing::Environment {
 public:
  void TearDown() override {
    Server& s = TheServer();
    if (s.cluster) {
      (void)s.cluster->Stop();
      std::error_code ec;
      fs::remove_all(s.dir, ec);
    }
  }
};

[[maybe_unused]] ::testing::Environment* const kEnv =
    ::testing::AddGlobalTestEnvironment(new PostgisEnvironment());

std::string DbConn(const std::string& db) {
  Server& s = TheServer();
  // libpq takes the last value of a repeated keyword, so appending dbname overrides it.
  return s.cluster ? s.cluster->ConnInfoFor(db) : s.base + " dbname='" + db + "'";
}

void Must(server::store::Connection& c, const std::string& sql) {
  auto s = c.Execute(sql);
  if (!s.ok()) {
    std::fprintf(stderr, "test harness: %s\n  in: %s\n", s.ToString().c_str(), sql.c_str());
    std::abort();
  }
}

// The migrated database every scratch database and filled template is copied from.
std::string MigratedTemplate() { return "navmark_test_template_" + std::to_string(getpid()); }

void EnsureTemplate() {
  Server& s = TheServer();
  if (s.template_ready) return;
  auto admin = server::store::Connection::Open(DbConn("postgres"));
  if (!admin.ok()) std::abort();
  const std::string tname = MigratedTemplate();
  Must(*admin, "DROP DATABASE IF EXISTS " + tname);
  Must(*admin, "CREATE DATABASE " + tname);
  {
    auto t = server::store::Connection::Open(DbConn(tname));
    if (!t.ok()) std::abort();
    auto r = server::store::ApplyMigrations(*t, server::store::BuiltinMigrations());
    if (!r.ok()) {
      std::fprintf(stderr, "migrating the test template failed: %s\n",
                   r.status().ToString().c_str());
      std::abort();
    }
  }
  s.template_ready = true;
}

std::atomic<int> g_counter{0};

}  // namespace

const std::string& AdminConnInfo() { return TheServer().admin; }

const std::string& FilledTemplate(const std::string& name,
                                  const std::function<void(server::store::Connection&)>& fill) {
  static std::map<std::string, std::string> made;  // name -> database
  if (auto it = made.find(name); it != made.end()) return it->second;
  EnsureTemplate();
  const std::string db = "navmark_test_" + name + "_" + std::to_string(getpid());
  auto admin = server::store::Connection::Open(DbConn("postgres"));
  if (!admin.ok()) {
    std::fprintf(stderr, "test harness: %s\n", admin.status().ToString().c_str());
    std::abort();
  }
  Must(*admin, "DROP DATABASE IF EXISTS " + db);
  Must(*admin, "CREATE DATABASE " + db + " TEMPLATE " + MigratedTemplate());
  {
    // Closed before any copy is made: CREATE DATABASE ... TEMPLATE needs the template idle.
    auto c = server::store::Connection::Open(DbConn(db));
    if (!c.ok()) {
      std::fprintf(stderr, "test harness: %s\n", c.status().ToString().c_str());
      std::abort();
    }
    fill(*c);
  }
  if (::testing::Test::HasFatalFailure() || ::testing::Test::HasNonfatalFailure()) {
    std::fprintf(stderr, "test harness: filling the template database %s failed\n", db.c_str());
    std::abort();
  }
  return made.emplace(name, db).first->second;
}

ScratchDatabase::ScratchDatabase(bool migrated) {
  TheServer();
  if (migrated) EnsureTemplate();
  Create(migrated ? MigratedTemplate() : "");
}

ScratchDatabase::ScratchDatabase(const CopyOf& from) {
  TheServer();
  Create(from.template_db);
}

void ScratchDatabase::Create(const std::string& template_db) {
  name_ = "navmark_test_" + std::to_string(getpid()) + "_" + std::to_string(g_counter++);
  auto admin = server::store::Connection::Open(DbConn("postgres"));
  if (!admin.ok()) {
    ADD_FAILURE() << admin.status().ToString();
    return;
  }
  Must(*admin,
       "CREATE DATABASE " + name_ + (template_db.empty() ? "" : " TEMPLATE " + template_db));
  conninfo_ = DbConn(name_);
  auto c = server::store::Connection::Open(conninfo_);
  if (!c.ok()) {
    ADD_FAILURE() << c.status().ToString();
    return;
  }
  conn_ = std::move(*c);
}

ScratchDatabase::~ScratchDatabase() {
  conn_ = server::store::Connection();
  auto admin = server::store::Connection::Open(DbConn("postgres"));
  if (admin.ok()) (void)admin->Execute("DROP DATABASE IF EXISTS " + name_ + " WITH (FORCE)");
}

std::string ScratchDatabase::Scalar(const std::string& sql) {
  auto r = conn_.Query(sql);
  if (!r.ok()) {
    ADD_FAILURE() << r.status().ToString() << "\n  in: " << sql;
    return "";
  }
  if (r->rows() < 1 || r->cols() < 1) return "";
  return std::string(r->Text(0, 0));
}

void ScratchDatabase::InsertSyntheticSource() {
  const common::Status st = conn_.Execute(
      "INSERT INTO reference_sources (id, path, content_sha256, settings_sha256, settings, "
      "descriptor_kind, crs_name, crs_wkt, gsd_m, width_px, height_px, footprint) VALUES "
      "(1, 'synthetic', 'a', 'b', '{}', 1, 'WGS 84', '', 1, 1, 1, "
      "ST_GeomFromText('POLYGON((0 0,1 0,1 1,0 0))', 4326)) ON CONFLICT DO NOTHING");
  if (!st.ok()) ADD_FAILURE() << "inserting the synthetic reference source: " << st.ToString();
}

}  // namespace navmark::testing
