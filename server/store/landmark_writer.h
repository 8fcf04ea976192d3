// Bulk writer for the landmarks of one source (§3.4.2): binary COPY into a temporary staging
// table, then one INSERT sorted by tile and rank, with NavRank from eq. 80's middle branch.
// Runs inside the caller's transaction, so a source is written whole or not at all.
#pragma once

#include <cstdint>
#include <memory>

#include "common/descriptor_kind.h"
#include "common/navrank.h"
#include "server/store/copy_binary.h"

namespace navmark::server::store {

struct StagedLandmark {
  double lon_deg, lat_deg, height_m;  // WGS-84, ellipsoidal height
  float sigma_h_m, sigma_v_m;
  int64_t base_tile;
  float abs_scale_m, orientation_deg, response;
  const uint8_t* descriptor;  // Info(kind).bytes bytes
};

struct WriteReport {
  int64_t landmarks = 0;         // stored
  int64_t dropped_by_cap = 0;    // staged but beyond max_per_tile in their base tile
  double max_response = 0;       // r_max now in force for the kind
  int64_t rescaled = 0;          // landmarks of earlier sources re-ranked for a raised r_max
  double copy_seconds = 0;       // time in COPY (sending and the server's verdict)
  double finish_seconds = 0;     // r_max, re-rank, the sorted insert and any index rebuild
  double insert_seconds = 0;     // of finish_seconds: the sorted insert
  double index_seconds = 0;      // of finish_seconds: rebuilding the indexes (first load)
  bool rebuilt_indexes = false;  // the first-load path below was taken
};

struct WriterOptions {
  common::NavRankThresholds thresholds;
  // When the landmarks table is empty and at least this many landmarks are staged, drop the
  // secondary indexes, insert, and build them again: about 2x faster than maintaining them
  // row by row (1M landmarks: 11.9 s against 22.2 s). It holds an exclusive lock on the table
  // until commit, which an empty table's readers cannot notice.
  int64_t rebuild_indexes_from = 100000;
  // Keep only the strongest (by response) this many landmarks of each base tile; 0 keeps all.
  int max_per_tile = 0;
};

class LandmarkWriter {
 public:
  // Starts staging for `source_id`; the caller has begun a transaction.
  static StatusOr<LandmarkWriter> Begin(Connection& conn, int source_id,
                                        common::DescriptorKind kind,
                                        const WriterOptions& options = {});
  LandmarkWriter(LandmarkWriter&&) = default;

  void Add(const StagedLandmark& l);
  // Sends what is buffered once it is large enough.
  Status MaybeFlush() { return copy_->MaybeFlush(); }
  int64_t staged() const { return copy_->rows(); }
  // Moves the staged landmarks into `landmarks`; the caller commits.
  StatusOr<WriteReport> Finish();

 private:
  LandmarkWriter(Connection& conn, int source_id, common::DescriptorKind kind,
                 const WriterOptions& options);
  Connection* conn_;
  int source_id_;
  common::DescriptorKind kind_;
  WriterOptions options_;
  std::unique_ptr<CopyBinaryWriter> copy_;
  double max_response_ = 0;
};

}  // namespace navmark::server::store
