// Test harness for integration tests: one real PostgreSQL + PostGIS per test binary, started
// in a temporary folder with the project's own embedded-cluster code (or, with
// NAVMARK_TEST_DB set to a libpq string of an existing server, that server), and a scratch
// database per test.
#pragma once

#include <functional>
#include <string>

#include "server/store/connection.h"

namespace navmark::testing {

// Connection string of the admin database of the test server.
const std::string& AdminConnInfo();

// Names a database to copy (see FilledTemplate).
struct CopyOf {
  std::string template_db;
};

// A migrated database that `fill` fills once per test binary (an ingest, say), made the first
// time `name` is asked for; ScratchDatabase(CopyOf{...}) copies it in a fraction of the time the
// fill takes. Aborts with the reason when it cannot be made.
const std::string& FilledTemplate(const std::string& name,
                                  const std::function<void(server::store::Connection&)>& fill);

// A database created for one test and dropped after it.
class ScratchDatabase {
 public:
  // `migrated`: copy of a template that has all built-in migrations applied.
  explicit ScratchDatabase(bool migrated = true);
  // A copy of `from.template_db` (a FilledTemplate).
  explicit ScratchDatabase(const CopyOf& from);
  ~ScratchDatabase();
  ScratchDatabase(const ScratchDatabase&) = delete;
  ScratchDatabase& operator=(const ScratchDatabase&) = delete;

  const std::string& conninfo() const { return conninfo_; }
  // A connection opened at construction.
  server::store::Connection& conn() { return conn_; }
  // One scalar query result as text (fails the test on error).
  std::string Scalar(const std::string& sql);
  // Reference source 1, a synthetic BRISK record, for landmarks inserted through SQL; a no-op
  // when it exists (fails the test on error).
  void InsertSyntheticSource();

 private:
  void Create(const std::string& template_db);  // "" for an empty database

  std::string name_, conninfo_;
  server::store::Connection conn_;
};

}  // namespace navmark::testing
