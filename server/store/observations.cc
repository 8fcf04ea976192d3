#include "server/store/observations.h"

#include <string>

namespace navmark::server::store {
namespace {

template <typename C>
std::string PgArray(const C& values) {
  std::string s = "{";
  bool first = true;
  for (auto v : values) {
    if (!first) s += ',';
    s += std::to_string(v);
    first = false;
  }
  return s + "}";
}

}  // namespace

common::StatusOr<BatchOutcome> ApplyObservationBatch(Connection& conn, const std::string& flight_id,
                                                     uint32_t seq, const std::string& checksum,
                                                     const v1::LandmarkCounts& c) {
  const std::string seq_text = std::to_string(seq);
  Transaction tx(conn);
  NAVMARK_RETURN_IF_ERROR(tx.Begin());
  NAVMARK_RETURN_IF_ERROR(
      conn.Query("INSERT INTO flights (id) VALUES ($1) ON CONFLICT DO NOTHING", {flight_id})
          .status());
  // Concurrent retries of one batch serialise on this row.
  NAVMARK_ASSIGN_OR_RETURN(
      auto ins, conn.Query("INSERT INTO upload_batches (flight_id, seq, checksum_sha256) "
                           "VALUES ($1, $2, $3) ON CONFLICT DO NOTHING RETURNING seq",
                           {flight_id, seq_text, checksum}));
  if (ins.rows() == 0) {
    NAVMARK_ASSIGN_OR_RETURN(auto prior, conn.Query("SELECT checksum_sha256 FROM upload_batches "
                                                    "WHERE flight_id = $1 AND seq = $2",
                                                    {flight_id, seq_text}));
    NAVMARK_RETURN_IF_ERROR(tx.Rollback());
    if (prior.rows() == 1 && prior.Text(0, 0) == checksum) return BatchOutcome::kAlreadyApplied;
    return common::Status(common::StatusCode::kAlreadyExists,
                          "batch " + seq_text + " of flight " + flight_id +
                              " was already applied with other content; nothing was changed. "
                              "Number new batches after the last one applied.");
  }
  const std::string ids = PgArray(c.landmark_id()), q = PgArray(c.queried()),
                    in = PgArray(c.inliers()), out = PgArray(c.outliers());
  NAVMARK_ASSIGN_OR_RETURN(
      auto missing, conn.Query("SELECT count(*), min(u.id) FROM unnest($1::int8[]) AS u(id) "
                               "WHERE NOT EXISTS (SELECT 1 FROM landmarks l WHERE l.id = u.id)",
                               {ids}));
  if (missing.Int(0, 0) > 0) {
    NAVMARK_RETURN_IF_ERROR(tx.Rollback());
    return common::InvalidArgument(std::string(missing.Text(0, 0)) +
                                   " landmark id(s) of the batch are not in this store (first: " +
                                   std::string(missing.Text(0, 1)) +
                                   "); nothing was applied. Was the flight flown against another "
                                   "database?");
  }
  // Rows are locked in landmark order, as RecomputeNavRank claims them: concurrent batches of
  // any overlap wait for each other and never deadlock.
  NAVMARK_RETURN_IF_ERROR(
      conn.Query("INSERT INTO landmark_stats (landmark_id, queried, inliers, outliers, dirty) "
                 "SELECT id, sum(q), sum(i), sum(o), true FROM unnest($1::int8[], $2::int8[], "
                 "$3::int8[], $4::int8[]) AS u(id, q, i, o) GROUP BY id ORDER BY id "
                 "ON CONFLICT (landmark_id) DO UPDATE SET "
                 "queried = landmark_stats.queried + EXCLUDED.queried, "
                 "inliers = landmark_stats.inliers + EXCLUDED.inliers, "
                 "outliers = landmark_stats.outliers + EXCLUDED.outliers, "
                 "dirty = true, updated_at = now()",
                 {ids, q, in, out})
          .status());
  NAVMARK_RETURN_IF_ERROR(tx.Commit());
  return BatchOutcome::kApplied;
}

}  // namespace navmark::server::store
