#include "server/store/navrank_update.h"

#include <string>

#include "server/store/write_lock.h"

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
  // One recompute at a time: two would update the same landmarks in different orders. Uploads
  // do not wait for this lock, only for the stats rows, which both sides lock in id order.
  NAVMARK_RETURN_IF_ERROR(LockLandmarkUpdates(conn));
  // The dirty stats rows are claimed in landmark order (FOR UPDATE after the sort), waiting for
  // a batch that holds one and then reading its committed counts, so a batch committed
  // meanwhile is either ranked here from its final counts or stays dirty.
  const std::string claim =
      "c AS (SELECT landmark_id FROM landmark_stats WHERE dirty ORDER BY landmark_id FOR UPDATE), "
      "d AS (UPDATE landmark_stats s SET dirty = false FROM c WHERE s.landmark_id = c.landmark_id "
      "RETURNING s.landmark_id, s.queried, s.inliers, s.outliers) ";
  if (all) {
    // Claimed first, ranked in a second statement: its snapshot then holds every count the
    // claim waited for.
    NAVMARK_RETURN_IF_ERROR(conn.Query("WITH " + claim + "SELECT count(*) FROM d").status());
    NAVMARK_ASSIGN_OR_RETURN(
        auto up, conn.Query("UPDATE landmarks u SET navrank = x.rank FROM (SELECT l.id, " + rank +
                            " AS rank FROM landmarks l JOIN descriptor_kinds k ON k.id = "
                            "l.descriptor_kind LEFT JOIN landmark_stats s ON s.landmark_id = "
                            "l.id) x WHERE x.id = u.id AND u.navrank <> x.rank"));
    NAVMARK_RETURN_IF_ERROR(tx.Commit());
    return up.affected_rows();
  }
  const std::string claimed_rank =
      "navmark_navrank(l.response, k.max_response, d.queried, d.inliers, d.outliers, " + taus + ")";
  NAVMARK_ASSIGN_OR_RETURN(
      auto up, conn.Query("WITH " + claim + "UPDATE landmarks l SET navrank = " + claimed_rank +
                          " FROM d, descriptor_kinds k WHERE d.landmark_id = l.id AND "
                          "k.id = l.descriptor_kind AND l.navrank <> " +
                          claimed_rank));
  NAVMARK_RETURN_IF_ERROR(tx.Commit());
  return up.affected_rows();
}

}  // namespace navmark::server::store
