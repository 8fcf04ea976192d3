#include "server/service/maintenance_service.h"

#include "server/service/call_log.h"
#include "server/service/corrections.h"
#include "server/service/grpc_status.h"

namespace navmark::server::service {

common::StatusOr<int64_t> RecomputeNavRank(store::Connection& conn, bool all,
                                           const common::NavRankThresholds& t) {
  NAVMARK_RETURN_IF_ERROR(t.Validate());
  const std::string taus = std::to_string(t.tau_r0) + ", " + std::to_string(t.tau_r1) + ", " +
                           std::to_string(t.tau_r2) + ", " + std::to_string(t.tau_max);
  const std::string rank =
      "navmark_navrank(l.response, k.max_response, s.queried, s.inliers, "
      "s.outliers, " +
      taus + ")";
  store::Transaction tx(conn);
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

grpc::Status MaintenanceServiceImpl::RecomputeNavRank(grpc::ServerContext* ctx,
                                                      const v1::RecomputeNavRankRequest* req,
                                                      v1::RecomputeNavRankResponse* resp) {
  CallLog log("RecomputeNavRank");
  auto who = tokens_.Authorize(*ctx, {}, "RecomputeNavRank");
  if (!who.ok()) return log.Done(ToGrpc(who.status()));
  log.set_caller(who->name);
  auto lease = pool_.Acquire();
  if (!lease.ok()) return log.Done(ToGrpc(lease.status()));
  auto n = service::RecomputeNavRank(
      lease->conn(), req->scope() == v1::RecomputeNavRankRequest::SCOPE_ALL, config_.thresholds);
  if (!n.ok()) return log.Done(ToGrpc(n.status()));
  resp->set_landmarks_updated(static_cast<uint64_t>(*n));
  return log.Done(grpc::Status::OK);
}

grpc::Status MaintenanceServiceImpl::ApplyCorrection(grpc::ServerContext* ctx,
                                                     const v1::ApplyCorrectionRequest* req,
                                                     v1::Correction* resp) {
  CallLog log("ApplyCorrection");
  auto who = tokens_.Authorize(*ctx, {}, "ApplyCorrection");
  if (!who.ok()) return log.Done(ToGrpc(who.status()));
  log.set_caller(who->name);
  auto lease = pool_.Acquire();
  if (!lease.ok()) return log.Done(ToGrpc(lease.status()));
  const auto& r = req->region();
  auto c = service::ApplyCorrection(lease->conn(), {r.west(), r.south(), r.east(), r.north()},
                                    {req->bias_north_m(), req->bias_east_m(), req->bias_down_m()},
                                    req->origin());
  if (!c.ok()) return log.Done(ToGrpc(c.status()));
  *resp = std::move(*c);
  return log.Done(grpc::Status::OK);
}

grpc::Status MaintenanceServiceImpl::ListCorrections(grpc::ServerContext* ctx,
                                                     const v1::ListCorrectionsRequest*,
                                                     v1::ListCorrectionsResponse* resp) {
  CallLog log("ListCorrections");
  auto who = tokens_.Authorize(*ctx, {}, "ListCorrections");
  if (!who.ok()) return log.Done(ToGrpc(who.status()));
  log.set_caller(who->name);
  auto lease = pool_.Acquire();
  if (!lease.ok()) return log.Done(ToGrpc(lease.status()));
  auto list = service::ListCorrections(lease->conn());
  if (!list.ok()) return log.Done(ToGrpc(list.status()));
  for (auto& c : *list) *resp->add_corrections() = std::move(c);
  return log.Done(grpc::Status::OK);
}

grpc::Status MaintenanceServiceImpl::UndoCorrection(grpc::ServerContext* ctx,
                                                    const v1::UndoCorrectionRequest* req,
                                                    v1::Correction* resp) {
  CallLog log("UndoCorrection");
  auto who = tokens_.Authorize(*ctx, {}, "UndoCorrection");
  if (!who.ok()) return log.Done(ToGrpc(who.status()));
  log.set_caller(who->name);
  auto lease = pool_.Acquire();
  if (!lease.ok()) return log.Done(ToGrpc(lease.status()));
  auto c = service::UndoCorrection(lease->conn(), static_cast<int>(req->id()));
  if (!c.ok()) return log.Done(ToGrpc(c.status()));
  *resp = std::move(*c);
  return log.Done(grpc::Status::OK);
}

}  // namespace navmark::server::service
