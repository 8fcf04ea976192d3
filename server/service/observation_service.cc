#include "server/service/observation_service.h"

#include <chrono>
#include <thread>

#include "common/log.h"
#include "server/service/call_log.h"
#include "server/service/grpc_status.h"
#include "server/service/request_checks.h"
#include "server/store/navrank_update.h"
#include "server/store/observations.h"

namespace navmark::server::service {
namespace {

// Runs `work` again, after a short and growing pause, while it fails with ABORTED (a deadlock
// or serialization failure: nothing was written).
template <typename F>
auto WithRetries(F work) -> decltype(work()) {
  auto result = work();
  for (int attempt = 1;
       attempt < 8 && !result.ok() && result.status().code() == common::StatusCode::kAborted;
       ++attempt) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5 << attempt));
    result = work();
  }
  return result;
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
    // retry, in case an earlier attempt committed and then lost its recompute. The batch is
    // committed whatever happens here, so it is acknowledged: a failed recompute leaves the
    // rows marked and the next recompute (any upload's, or an operator's) ranks them.
    auto n = WithRetries([&]() -> common::StatusOr<int64_t> {
      NAVMARK_ASSIGN_OR_RETURN(auto lease, pool_.Acquire());
      return store::RecomputeNavRank(lease.conn(), /*all=*/false, config_.thresholds);
    });
    if (n.ok()) {
      resp->set_navrank_updated(static_cast<uint64_t>(*n));
    } else {
      common::log::Warn("navrank_deferred",
                        {{"flight", req->flight_id()}, {"error", n.status().message()}});
    }
    if (replicas_) {
      if (auto lease = pool_.Acquire(); lease.ok()) NoteWrite(replicas_, lease->conn());
    }
  }
  return log.Done(ToGrpc(applied));
}

common::Status ObservationServiceImpl::Apply(const v1::UploadBatchRequest& req,
                                             v1::UploadBatchResponse* resp) {
  NAVMARK_ASSIGN_OR_RETURN(const std::string checksum, CheckUploadBatch(req, config_));
  const auto& c = req.counts();
  const int n = c.landmark_id_size();
  resp->set_landmarks(static_cast<uint32_t>(n));
  // A conflict rolls the batch back whole, so trying again is safe; the client sees a conflict
  // only if it persists.
  NAVMARK_ASSIGN_OR_RETURN(const store::BatchOutcome outcome,
                           WithRetries([&]() -> common::StatusOr<store::BatchOutcome> {
                             NAVMARK_ASSIGN_OR_RETURN(auto lease, pool_.Acquire());
                             return store::ApplyObservationBatch(lease.conn(), req.flight_id(),
                                                                 req.seq(), checksum, c);
                           }));
  resp->set_already_applied(outcome == store::BatchOutcome::kAlreadyApplied);
  return common::OkStatus();
}

}  // namespace navmark::server::service
