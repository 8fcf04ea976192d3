#include "server/store/migrations.h"

#include <algorithm>
#include <map>
#include <set>

#include "digest/sha256.h"

namespace navmark::server::store {
namespace {

// Arbitrary but fixed: identifies NavMark's migration lock among other advisory locks.
constexpr const char* kLockKey = "7406133129";

class AdvisoryLock {
 public:
  explicit AdvisoryLock(Connection& c) : c_(c) {}
  Status Acquire() {
    NAVMARK_RETURN_IF_ERROR(c_.Execute(std::string("SELECT pg_advisory_lock(") + kLockKey + ")"));
    held_ = true;
    return common::OkStatus();
  }
  ~AdvisoryLock() {
    if (held_) (void)c_.Execute(std::string("SELECT pg_advisory_unlock(") + kLockKey + ")");
  }

 private:
  Connection& c_;
  bool held_ = false;
};

}  // namespace

StatusOr<MigrationReport> ApplyMigrations(Connection& conn, const std::vector<Migration>& all) {
  std::set<int> versions;
  for (const auto& m : all) {
    if (!versions.insert(m.version).second) {
      return common::FailedPrecondition("two migrations share version " +
                                        std::to_string(m.version) + " (" + m.name +
                                        "): give each file its own number");
    }
  }
  AdvisoryLock lock(conn);
  NAVMARK_RETURN_IF_ERROR(lock.Acquire());
  NAVMARK_RETURN_IF_ERROR(
      conn.Execute("CREATE TABLE IF NOT EXISTS schema_migrations ("
                   " version integer PRIMARY KEY,"
                   " name text NOT NULL,"
                   " checksum_sha256 text NOT NULL,"
                   " applied_at timestamptz NOT NULL DEFAULT now())"));
  NAVMARK_ASSIGN_OR_RETURN(
      auto rows, conn.Query("SELECT version, name, checksum_sha256 FROM schema_migrations"));
  std::map<int, std::pair<std::string, std::string>> applied;
  for (int i = 0; i < rows.rows(); ++i) {
    applied[static_cast<int>(rows.Int(i, 0))] = {std::string(rows.Text(i, 1)),
                                                 std::string(rows.Text(i, 2))};
  }
  MigrationReport report;
  for (const auto& [version, entry] : applied) {
    if (!versions.count(version)) {
      return common::FailedPrecondition(
          "the database has migration " + std::to_string(version) + " (" + entry.first +
          ") which this binary does not know: it was set up by a newer NavMark. Upgrade this "
          "binary, or use a database made by this version.");
    }
  }
  // First verify every applied migration, so a changed file is refused before anything runs.
  for (const auto& m : all) {
    auto it = applied.find(m.version);
    if (it == applied.end()) continue;
    const std::string sum = digest::Sha256Hex(m.sql);
    if (it->second.second != sum) {
      return common::FailedPrecondition(
          "migration " + m.name +
          " was changed after it was applied to this database (applied "
          "checksum " +
          it->second.second.substr(0, 12) + "..., file checksum " + sum.substr(0, 12) +
          "...). Applied migrations are immutable: restore the original "
          "file and put the change in a new, higher-numbered migration.");
    }
    ++report.already_applied;
    report.schema_version = std::max(report.schema_version, m.version);
  }
  std::vector<const Migration*> pending;
  for (const auto& m : all) {
    if (!applied.count(m.version)) pending.push_back(&m);
  }
  std::sort(pending.begin(), pending.end(),
            [](const Migration* a, const Migration* b) { return a->version < b->version; });
  for (const Migration* m : pending) {
    Transaction tx(conn);
    NAVMARK_RETURN_IF_ERROR(tx.Begin());
    Status s = conn.Execute(m->sql);
    if (!s.ok()) return s.WithContext("migration " + m->name + " failed and was rolled back");
    NAVMARK_ASSIGN_OR_RETURN(
        auto ins, conn.Query("INSERT INTO schema_migrations (version, name, checksum_sha256) "
                             "VALUES ($1, $2, $3)",
                             {std::to_string(m->version), m->name, digest::Sha256Hex(m->sql)}));
    (void)ins;
    NAVMARK_RETURN_IF_ERROR(tx.Commit());
    ++report.applied;
    report.schema_version = std::max(report.schema_version, m->version);
  }
  return report;
}

}  // namespace navmark::server::store
