// Post-flight upload of the flight recorder (dissertation §3.5): the journal's per-frame sets
// become per-landmark multiplicities m(Q), m(I), m(O) (eq. 75-79), sent in numbered batches
// that the server applies exactly once each, so a link cut halfway is resumed by sending the
// same batches again. The server recomputes NavRank for what each batch touched.
#pragma once

#include <grpcpp/channel.h>

#include <functional>
#include <memory>
#include <string>

#include "common/status.h"

namespace navmark::client::recorder {

struct UploadOptions {
  int batch_landmarks = 5000;
  std::string flight_id;  // "" = the journal's flight name plus a hash of its content
  // How long one batch is retried on an unreachable or failing-over server (UNAVAILABLE,
  // DEADLINE_EXCEEDED), with backoff from 0.2 s to 2 s; 0: one attempt. A database failover
  // takes seconds to about half a minute (docs/operator.md), and the batch lands exactly once.
  double retry_seconds = 60;
  std::function<void(int64_t, int64_t)> progress;  // (batches done, total)
};

struct UploadReport {
  std::string flight_id;
  int64_t frames = 0, landmarks = 0, batches = 0;
  int64_t sent = 0, already_applied = 0, skipped = 0;  // skipped: acknowledged by an earlier run
  uint64_t navrank_updated = 0;
  int64_t torn_bytes = 0;  // journal tail that was not a complete record
  double seconds = 0;
};

// Uploads `journal_path`. Acknowledged batches are remembered beside the journal
// (`<journal>.uploaded`), so a second run sends only what the first did not finish.
common::StatusOr<UploadReport> UploadJournal(std::shared_ptr<grpc::Channel> channel,
                                             const std::string& token,
                                             const std::string& journal_path,
                                             const UploadOptions& options = {});

}  // namespace navmark::client::recorder
