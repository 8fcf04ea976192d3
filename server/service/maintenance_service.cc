#include "server/service/maintenance_service.h"

#include "server/service/call_log.h"
#include "server/service/grpc_status.h"
#include "server/service/request_checks.h"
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
  const auto all = CheckRecomputeNavRank(*req);
  if (!all.ok()) return log.Done(ToGrpc(all.status()));
  auto lease = pool_.Acquire();
  if (!lease.ok()) return log.Done(ToGrpc(lease.status()));
  auto n = store::RecomputeNavRank(lease->conn(), *all, config_.thresholds);
  if (!n.ok()) return log.Done(ToGrpc(n.status()));
  NoteWrite(replicas_, lease->conn());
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
  const auto spec = CheckApplyCorrection(*req);
  if (!spec.ok()) return log.Done(ToGrpc(spec.status()));
  auto lease = pool_.Acquire();
  if (!lease.ok()) return log.Done(ToGrpc(lease.status()));
  auto c = store::ApplyCorrection(lease->conn(), *spec);
  if (!c.ok()) return log.Done(ToGrpc(c.status()));
  NoteWrite(replicas_, lease->conn());
  *resp = std::move(*c);
  return log.Done(grpc::Status::OK);
}

grpc::Status MaintenanceServiceImpl::ListCorrections(grpc::ServerContext* ctx,
                                                     const v1::ListCorrectionsRequest* req,
                                                     v1::ListCorrectionsResponse* resp) {
  CallLog log("ListCorrections");
  auto who = tokens_.Authorize(*ctx, {}, "ListCorrections");
  if (!who.ok()) return log.Done(ToGrpc(who.status()));
  log.set_caller(who->name);
  const auto page_req = CheckListCorrections(*req);
  if (!page_req.ok()) return log.Done(ToGrpc(page_req.status()));
  const int64_t after = page_req->after;
  const int page = page_req->size;
  auto lease = pool_.Acquire();
  if (!lease.ok()) return log.Done(ToGrpc(lease.status()));
  auto list = store::ListCorrections(lease->conn(), after, page + 1);
  if (!list.ok()) return log.Done(ToGrpc(list.status()));
  // Half the send limit, so the page with its framing always fits.
  const size_t budget = static_cast<size_t>(config_.max_reply_bytes / 2);
  for (size_t i = 0; i < list->size(); ++i) {
    auto& c = (*list)[i];
    const bool full = static_cast<int>(i) == page ||
                      (i > 0 && resp->ByteSizeLong() + c.ByteSizeLong() + 16 > budget);
    if (full) {
      resp->set_next_page_token(std::to_string(resp->corrections().rbegin()->id()));
      break;
    }
    *resp->add_corrections() = std::move(c);
  }
  return log.Done(grpc::Status::OK);
}

grpc::Status MaintenanceServiceImpl::UndoCorrection(grpc::ServerContext* ctx,
                                                    const v1::UndoCorrectionRequest* req,
                                                    v1::Correction* resp) {
  CallLog log("UndoCorrection");
  auto who = tokens_.Authorize(*ctx, {}, "UndoCorrection");
  if (!who.ok()) return log.Done(ToGrpc(who.status()));
  log.set_caller(who->name);
  const auto id = CheckUndoCorrection(*req);
  if (!id.ok()) return log.Done(ToGrpc(id.status()));
  auto lease = pool_.Acquire();
  if (!lease.ok()) return log.Done(ToGrpc(lease.status()));
  auto c = store::UndoCorrection(lease->conn(), *id);
  if (!c.ok()) return log.Done(ToGrpc(c.status()));
  NoteWrite(replicas_, lease->conn());
  *resp = std::move(*c);
  return log.Done(grpc::Status::OK);
}

}  // namespace navmark::server::service
