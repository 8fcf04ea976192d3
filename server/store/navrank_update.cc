#include "server/store/navrank_update.h"

#include <string>

namespace navmark::server::store {

common::StatusOr<int64_t> RecomputeNavRank(Connection& conn, bool all,
                                           const common::NavRankThresholds& t) {
  NAVMARK_RETURN_IF_ERROR(t.Validate());
  const std::string taus = std::to_string(t.tau_r0) + ", " + std::to_string(t.tau_r1) + ", " +
                           std::to_string(t.tau_r2) + ", " + std::to_string(t.tau_max);
  const std::string rank =
      "navmark_navrank(l.response, k.max_response, s.queried, s.inliers, "
      "s.outliers, " +
      taus + ")";
  Transaction tx(conn);
  NAVMARK_RETURN_IF_ERROR(tx.Begin());
  std::string sql;
  if (all) {
    sql = "UPDATE landmarks u SET navrank = x.rank FROM (SELECT l.id, " + rank +
          " AS rank FROM landmarks l JOIN descriptor_kinds k ON k.id = l.descriptor_kind "
          "LEFT JOIN landmark_stats s ON s.landmark_id = l.id) x "
          "WHERE x.id = u.id AND u.navrank <> x.rank";
  } else {
    // One statement: the stats rows are claimed (dirty cleared) and ranked from the very
    // versions claimed, so a batch committed meanwhile is either ranked here or stays dirty.
    const std::string claimed_rank =
        "navmark_navrank(l.response, k.max_response, d.queried, d.inliers, d.outliers, " + taus +
        ")";
    sql =
        "WITH d AS (UPDATE landmark_stats SET dirty = false WHERE dirty "
        "RETURNING landmark_id, queried, inliers, outliers) "
        "UPDATE landmarks l SET navrank = " +
        claimed_rank +
        " FROM d, descriptor_kinds k WHERE d.landmark_id = l.id AND k.id = l.descriptor_kind "
        "AND l.navrank <> " +
        claimed_rank;
  }
  NAVMARK_ASSIGN_OR_RETURN(auto up, conn.Query(sql));
  if (all) {
    NAVMARK_RETURN_IF_ERROR(conn.Execute("UPDATE landmark_stats SET dirty = false WHERE dirty"));
  }
  NAVMARK_RETURN_IF_ERROR(tx.Commit());
  return up.affected_rows();
}

}  // namespace navmark::server::store
