#include "server/service/maintenance_service.h"

#include "server/service/call_log.h"
#include "server/service/grpc_status.h"
#include "server/store/corrections.h"
#include "server/store/navrank_update.h"

namespace navmark::server::service {

grpc::Status MaintenanceServiceImpl::RecomputeNavRank(grpc::ServerContext* ctx,
                                                      const v1::RecomputeNavRankRequest* req,
                                                      v1::RecomputeNavRankResponse* resp) {
  CallLog log("RecomputeNavRank");
  auto who = tokens_.Authorize(*ctx, {}, "RecomputeNavRank");
  if (!who.ok()) return log.Done(ToGrpc(who.status()));
  log.set_caller(who->name);
  auto lease = pool_.Acquire();
  if (!lease.ok()) return log.Done(ToGrpc(lease.status()));
  auto n = store::RecomputeNavRank(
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
  auto c = store::ApplyCorrection(lease->conn(), {r.west(), r.south(), r.east(), r.north()},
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
  auto list = store::ListCorrections(lease->conn());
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
  auto c = store::UndoCorrection(lease->conn(), static_cast<int>(req->id()));
  if (!c.ok()) return log.Done(ToGrpc(c.status()));
  *resp = std::move(*c);
  return log.Done(grpc::Status::OK);
}

}  // namespace navmark::server::service
