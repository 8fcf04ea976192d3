#include "server/service/observation_service.h"

#include <cctype>

#include "server/service/call_log.h"
#include "server/service/grpc_status.h"
#include "server/service/maintenance_service.h"
#include "server/store/checksum.h"

namespace navmark::server::service {
namespace {

bool ValidFlightId(const std::string& id) {
  if (id.empty() || id.size() > 128) return false;
  for (unsigned char c : id) {
    if (!std::isalnum(c) && c != '.' && c != '_' && c != ':' && c != '-') return false;
  }
  return true;
}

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

grpc::Status ObservationServiceImpl::UploadBatch(grpc::ServerContext* ctx,
                                                 const v1::UploadBatchRequest* req,
                                                 v1::UploadBatchResponse* resp) {
  CallLog log("UploadBatch");
  auto who = tokens_.Authorize(*ctx, {Role::kAircraft}, "UploadBatch");
  if (!who.ok()) return log.Done(ToGrpc(who.status()));
  log.set_caller(who->name);
  auto applied = Apply(*req, resp);
  if (applied.ok()) {
    // The server learns at once (eq. 80): NavRank of what the batch touched. Also after a
    // retry, in case an earlier attempt committed and then lost its recompute.
    auto lease = pool_.Acquire();
    if (!lease.ok()) return log.Done(ToGrpc(lease.status()));
    auto n = RecomputeNavRank(lease->conn(), /*all=*/false, config_.thresholds);
    if (!n.ok()) return log.Done(ToGrpc(n.status()));
    resp->set_navrank_updated(static_cast<uint64_t>(*n));
  }
  return log.Done(ToGrpc(applied));
}

common::Status ObservationServiceImpl::Apply(const v1::UploadBatchRequest& req,
                                             v1::UploadBatchResponse* resp) {
  if (!ValidFlightId(req.flight_id())) {
    return common::InvalidArgument(
        "flight_id must be 1-128 characters of letters, digits and ._:-");
  }
  const auto& c = req.counts();
  const int n = c.landmark_id_size();
  if (n == 0) return common::InvalidArgument("the batch counts no landmarks");
  if (c.queried_size() != n || c.inliers_size() != n || c.outliers_size() != n) {
    return common::InvalidArgument(
        "counts columns differ in length: landmark_id " + std::to_string(n) + ", queried " +
        std::to_string(c.queried_size()) + ", inliers " + std::to_string(c.inliers_size()) +
        ", outliers " + std::to_string(c.outliers_size()));
  }
  if (n > config_.max_batch_landmarks) {
    return common::Status(common::StatusCode::kResourceExhausted,
                          "the batch counts " + std::to_string(n) +
                              " landmarks; this server takes " + "at most " +
                              std::to_string(config_.max_batch_landmarks) + " per batch: split it");
  }
  // Canonical text of the batch: its identity for "same batch again" versus "other content".
  store::Sha256 h;
  for (int i = 0; i < n; ++i) {
    // I and O are disjoint subsets of Q in each frame (eq. 75-79), so m(I) + m(O) <= m(Q).
    if (static_cast<uint64_t>(c.inliers(i)) + c.outliers(i) > c.queried(i)) {
      return common::InvalidArgument(
          "landmark " + std::to_string(c.landmark_id(i)) + " has " + std::to_string(c.inliers(i)) +
          " inliers + " + std::to_string(c.outliers(i)) + " outliers but was queried only " +
          std::to_string(c.queried(i)) + " times");
    }
    h.Update(std::to_string(c.landmark_id(i)) + ":" + std::to_string(c.queried(i)) + ":" +
             std::to_string(c.inliers(i)) + ":" + std::to_string(c.outliers(i)) + ";");
  }
  const std::string checksum = h.HexDigest();
  const std::string seq = std::to_string(req.seq());
  NAVMARK_ASSIGN_OR_RETURN(auto lease, pool_.Acquire());
  auto& conn = lease.conn();
  store::Transaction tx(conn);
  NAVMARK_RETURN_IF_ERROR(tx.Begin());
  NAVMARK_RETURN_IF_ERROR(
      conn.Query("INSERT INTO flights (id) VALUES ($1) ON CONFLICT DO NOTHING", {req.flight_id()})
          .status());
  // Concurrent retries of one batch serialise on this row.
  NAVMARK_ASSIGN_OR_RETURN(
      auto ins, conn.Query("INSERT INTO upload_batches (flight_id, seq, checksum_sha256) "
                           "VALUES ($1, $2, $3) ON CONFLICT DO NOTHING RETURNING seq",
                           {req.flight_id(), seq, checksum}));
  resp->set_landmarks(static_cast<uint32_t>(n));
  if (ins.rows() == 0) {
    NAVMARK_ASSIGN_OR_RETURN(auto prior, conn.Query("SELECT checksum_sha256 FROM upload_batches "
                                                    "WHERE flight_id = $1 AND seq = $2",
                                                    {req.flight_id(), seq}));
    NAVMARK_RETURN_IF_ERROR(tx.Rollback());
    if (prior.rows() == 1 && prior.Text(0, 0) == checksum) {
      resp->set_already_applied(true);
      return common::OkStatus();
    }
    return common::Status(common::StatusCode::kAlreadyExists,
                          "batch " + seq + " of flight " + req.flight_id() +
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
  NAVMARK_RETURN_IF_ERROR(
      conn.Query("INSERT INTO landmark_stats (landmark_id, queried, inliers, outliers, dirty) "
                 "SELECT id, sum(q), sum(i), sum(o), true FROM unnest($1::int8[], $2::int8[], "
                 "$3::int8[], $4::int8[]) AS u(id, q, i, o) GROUP BY id "
                 "ON CONFLICT (landmark_id) DO UPDATE SET "
                 "queried = landmark_stats.queried + EXCLUDED.queried, "
                 "inliers = landmark_stats.inliers + EXCLUDED.inliers, "
                 "outliers = landmark_stats.outliers + EXCLUDED.outliers, "
                 "dirty = true, updated_at = now()",
                 {ids, q, in, out})
          .status());
  return tx.Commit();
}

}  // namespace navmark::server::service
