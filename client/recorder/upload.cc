#include "client/recorder/upload.h"

#include <grpcpp/client_context.h>
#include <xxhash.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include "client/recorder/flight_journal.h"
#include "common/atomic_file.h"
#include "common/stopwatch.h"
#include "navmark/v1/observations.grpc.pb.h"

namespace navmark::client::recorder {
namespace fs = std::filesystem;

namespace {

std::string FlightIdFor(const JournalContents& j, const std::string& path) {
  std::string name;
  for (unsigned char c : j.flight_id) {
    name += (std::isalnum(c) || c == '.' || c == '_' || c == '-') ? char(c) : '_';
  }
  if (name.empty()) name = "flight";
  name = name.substr(0, 100);
  // Content hash of the intact records: the same journal always uploads as the same flight,
  // two flights of the same name never collide.
  std::ifstream in(path, std::ios::binary);
  std::string data((std::istreambuf_iterator<char>(in)), {});
  data.resize(size_t(j.valid_bytes));
  char hex[17];
  std::snprintf(hex, sizeof(hex), "%016llx",
                static_cast<unsigned long long>(XXH3_64bits(data.data(), data.size())));
  return name + "-" + hex;
}

int64_t ReadAcknowledged(const fs::path& p, const std::string& flight_id) {
  std::ifstream in(p);
  std::string id;
  int64_t n = 0;
  if (in >> id >> n && id == flight_id) return n;
  return 0;
}

void WriteAcknowledged(const fs::path& p, const std::string& flight_id, int64_t n) {
  // Best effort: losing it only means resending batches the server acknowledges again.
  (void)common::WriteFileAtomically(p, flight_id + " " + std::to_string(n) + "\n");
}

}  // namespace

common::StatusOr<UploadReport> UploadJournal(std::shared_ptr<grpc::Channel> channel,
                                             const std::string& token, const std::string& path,
                                             const UploadOptions& o) {
  const common::Stopwatch t0;
  if (o.batch_landmarks < 1) return common::InvalidArgument("batch size must be at least 1");
  NAVMARK_ASSIGN_OR_RETURN(auto j, ReadJournal(path));
  UploadReport rep;
  rep.frames = int64_t(j.records.size());
  rep.torn_bytes = j.torn_bytes;
  rep.flight_id = o.flight_id.empty() ? FlightIdFor(j, path) : o.flight_id;
  // m(Q), m(I), m(O) per landmark over the flight (eq. 75-79), in id order so every run
  // cuts the same batches.
  struct Counts {
    uint32_t q = 0, i = 0, o = 0;
  };
  std::map<int64_t, Counts> m;
  for (const auto& r : j.records) {
    for (int64_t id : r.queried) ++m[id].q;
    for (int64_t id : r.inliers) ++m[id].i;
    for (int64_t id : r.outliers) ++m[id].o;
  }
  rep.landmarks = int64_t(m.size());
  rep.batches = (rep.landmarks + o.batch_landmarks - 1) / o.batch_landmarks;
  const fs::path ack = path + ".uploaded";
  const int64_t done = std::min(ReadAcknowledged(ack, rep.flight_id), rep.batches);
  rep.skipped = done;
  auto stub = v1::ObservationService::NewStub(channel);
  auto it = m.begin();
  std::advance(it, std::min<int64_t>(done * o.batch_landmarks, rep.landmarks));
  for (int64_t b = done; b < rep.batches; ++b) {
    v1::UploadBatchRequest req;
    req.set_flight_id(rep.flight_id);
    req.set_seq(uint32_t(b));
    auto* c = req.mutable_counts();
    for (int k = 0; k < o.batch_landmarks && it != m.end(); ++k, ++it) {
      c->add_landmark_id(it->first);
      c->add_queried(it->second.q);
      c->add_inliers(it->second.i);
      c->add_outliers(it->second.o);
    }
    v1::UploadBatchResponse resp;
    grpc::Status st;
    const auto give_up = std::chrono::steady_clock::now() +
                         std::chrono::milliseconds(static_cast<int64_t>(o.retry_seconds * 1000));
    for (int attempt = 0;; ++attempt) {
      grpc::ClientContext ctx;
      ctx.AddMetadata("authorization", "Bearer " + token);
      ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
      st = stub->UploadBatch(&ctx, req, &resp);
      if (st.ok() || (st.error_code() != grpc::StatusCode::UNAVAILABLE &&
                      st.error_code() != grpc::StatusCode::DEADLINE_EXCEEDED)) {
        break;
      }
      const auto backoff = std::chrono::milliseconds(std::min(2000, 200 << std::min(attempt, 4)));
      if (std::chrono::steady_clock::now() + backoff >= give_up) break;
      std::this_thread::sleep_for(backoff);
    }
    if (!st.ok()) {
      return common::Status(common::StatusCode(int(st.error_code())),
                            "batch " + std::to_string(b) + " of " + std::to_string(rep.batches) +
                                " of flight " + rep.flight_id + ": " + st.error_message() +
                                (b > 0 ? " (batches before it are applied; run the upload again "
                                         "to resume)"
                                       : ""));
    }
    ++rep.sent;
    rep.already_applied += resp.already_applied();
    rep.navrank_updated += resp.navrank_updated();
    WriteAcknowledged(ack, rep.flight_id, b + 1);
    if (o.progress) o.progress(b + 1, rep.batches);
  }
  rep.seconds = t0.Seconds();
  return rep;
}

}  // namespace navmark::client::recorder
