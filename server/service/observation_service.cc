#include "server/service/observation_service.h"

#include <cctype>
#include <chrono>
#include <thread>

#include "common/log.h"
#include "geodata/checksum.h"
#include "server/service/call_log.h"
#include "server/service/grpc_status.h"
#include "server/store/navrank_update.h"
#include "server/store/observations.h"

namespace navmark::server::service {
namespace {

constexpr uint32_t kMaxQueriesPerLandmark = 864000;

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

bool ValidFlightId(const std::string& id) {
  if (id.empty() || id.size() > 128) return false;
  for (unsigned char c : id) {
    if (!std::isalnum(c) && c != '.' && c != '_' && c != ':' && c != '-') return false;
  }
  return true;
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
  geodata::Sha256 h;
  for (int i = 0; i < n; ++i) {
    // A landmark is queried at most once per frame: more than a day of frames at 10 Hz in
    // one batch is a client's bug, and would swamp the landmark's NavRank for good.
    if (c.queried(i) > kMaxQueriesPerLandmark) {
      return common::InvalidArgument(
          "landmark " + std::to_string(c.landmark_id(i)) + " is counted as queried " +
          std::to_string(c.queried(i)) + " times in one batch; at most " +
          std::to_string(kMaxQueriesPerLandmark) +
          " (one per frame of a day at 10 Hz) are plausible. Nothing was applied.");
    }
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
