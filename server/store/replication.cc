#include "server/store/replication.h"

#include <algorithm>

namespace navmark::server::store {

common::StatusOr<int64_t> WalPosition(Connection& conn) {
  NAVMARK_ASSIGN_OR_RETURN(auto r, conn.Query("SELECT pg_is_in_recovery(), CASE WHEN NOT "
                                              "pg_is_in_recovery() THEN (pg_current_wal_lsn() - "
                                              "'0/0'::pg_lsn)::int8 END"));
  if (r.Text(0, 0) == std::string("t"))
    return common::FailedPrecondition("this database is a standby: it has no WAL of its own");
  return r.Int(0, 1);
}

common::StatusOr<StandbyPosition> ReplayPosition(Connection& conn) {
  NAVMARK_ASSIGN_OR_RETURN(
      auto r, conn.Query("SELECT pg_is_in_recovery(), "
                         "coalesce((pg_last_wal_replay_lsn() - '0/0'::pg_lsn)::int8, -1), "
                         "coalesce((pg_last_wal_receive_lsn() - '0/0'::pg_lsn)::int8, -1)"));
  if (r.Text(0, 0) != std::string("t")) {
    return common::FailedPrecondition(
        "this database is not a standby (promoted, or given as --db-replica by mistake)");
  }
  StandbyPosition p;
  p.replayed = r.Int(0, 1);
  p.received = std::max(p.replayed, r.Int(0, 2));
  return p;
}

}  // namespace navmark::server::store
