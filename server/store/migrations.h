// Schema migrations: numbered SQL files (migrations/NNNN_name.sql) applied in order, each
// exactly once, each in its own transaction, recorded in `schema_migrations` with a SHA-256.
// A migration whose text changed after it was applied is refused: migrations are immutable.
#pragma once

#include <string>
#include <vector>

#include "server/store/connection.h"

namespace navmark::server::store {

struct Migration {
  int version;
  std::string name;  // file name, e.g. "0001_initial.sql"
  std::string sql;
};

// The migrations compiled into this binary (generated from migrations/*.sql).
const std::vector<Migration>& BuiltinMigrations();

struct MigrationReport {
  int applied = 0;          // newly applied by this call
  int already_applied = 0;  // found in schema_migrations with a matching checksum
  int schema_version = 0;   // highest version now applied
};

// Applies the pending migrations. Serialised across processes with an advisory lock, so two
// tools starting at once do not race. Fails without changes when an applied migration's
// checksum differs, when versions repeat, or when the database is newer than this binary.
StatusOr<MigrationReport> ApplyMigrations(Connection& conn, const std::vector<Migration>& all);

}  // namespace navmark::server::store
