// Test harness for integration tests: one real PostgreSQL + PostGIS per test binary, started
// in a temporary folder with the project's own embedded-cluster code (or, with
// NAVMARK_TEST_DB set to a libpq string of an existing server, that server), and a scratch
// database per test.
#pragma once

#include <string>

#include "server/store/connection.h"

namespace navmark::testing {

// Connection string of the admin database of the test server.
const std::string& AdminConnInfo();

// A database created for one test and dropped after it.
class ScratchDatabase {
 public:
  // `migrated`: copy of a template that has all built-in migrations applied.
  explicit ScratchDatabase(bool migrated = true);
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
  std::string name_, conninfo_;
  server::store::Connection conn_;
};

}  // namespace navmark::testing
