// Bulk writer for the landmarks of one source (§3.4.2): binary COPY into a temporary staging
// table, then one INSERT in tile and rank order, with NavRank from eq. 80's middle branch.
// Runs inside the caller's transaction, so a source is written whole or not at all.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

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
  double sort_seconds = 0;       // sorting on the client (WriterOptions::sort_buffer_bytes)
  double finish_seconds = 0;     // r_max, re-rank, the sorted insert and any index rebuild
  double insert_seconds = 0;     // of finish_seconds: the sorted insert
  double index_seconds = 0;      // of finish_seconds: rebuilding the indexes (first load)
  bool rebuilt_indexes = false;  // the first-load path below was taken
};

struct WriterOptions {
  common::NavRankThresholds thresholds;
  // When the landmarks table is empty and at least this many landmarks are staged, drop the
  // secondary indexes and the primary key, insert, and build them again: about 2x faster than
  // maintaining them row by row (1M landmarks: 11.9 s against 22.2 s, before the key was
  // included). It holds an exclusive lock on the table until commit, which an empty table's
  // readers cannot notice.
  int64_t rebuild_indexes_from = 100000;
  // Keep only the strongest (by response) this many landmarks of each base tile; 0 keeps all.
  int max_per_tile = 0;
  // A source that fits in this many bytes of client memory is sorted (and capped) here and
  // staged in its final order, so the server inserts it without sorting it: PostgreSQL's sort
  // of 1M staged rows, wide with their descriptors, took longer than the insert itself. A
  // larger source is staged as it comes, in sorted runs of this size, and the server sorts.
  // 0 always leaves the sort to the server.
  size_t sort_buffer_bytes = size_t{512} << 20;
};

class LandmarkWriter {
 public:
  // Starts staging for `source_id`; the caller has begun a transaction.
  static StatusOr<LandmarkWriter> Begin(Connection& conn, int source_id,
                                        common::DescriptorKind kind,
                                        const WriterOptions& options = {});
  LandmarkWriter(LandmarkWriter&&) = default;

  void Add(const StagedLandmark& l);
  // Sends what is buffered once it is large enough: a sorted run once the sort buffer is full,
  // else the COPY buffer.
  Status MaybeFlush();
  int64_t staged() const { return added_; }
  // Moves the staged landmarks into `landmarks`; the caller commits.
  StatusOr<WriteReport> Finish();

 private:
  LandmarkWriter(Connection& conn, int source_id, common::DescriptorKind kind,
                 const WriterOptions& options);
  // One landmark held for sorting; the i-th held's descriptor is HeldDescriptor(i).
  struct Held {
    double lon_deg, lat_deg, height_m;
    float sigma_h_m, sigma_v_m;
    int64_t base_tile;
    float abs_scale_m, orientation_deg, response;
  };
  size_t HeldBytes() const;
  // Sorts what is held by (tile, response descending, lon, lat), drops what is beyond
  // max_per_tile in each tile when `cap`, and sends it to the staging COPY; returns how many
  // it sent.
  StatusOr<int64_t> SendHeld(bool cap);
  void Stage(const Held& h, const uint8_t* descriptor);
  const uint8_t* HeldDescriptor(size_t i) const;

  Connection* conn_;
  int source_id_;
  common::DescriptorKind kind_;
  WriterOptions options_;
  std::unique_ptr<CopyBinaryWriter> copy_;
  // In blocks, not one growing array: a million landmarks copied at each doubling, and the
  // page faults of each new copy, took longer than their sort.
  std::deque<Held> held_;
  std::vector<std::unique_ptr<uint8_t[]>> descriptor_blocks_;
  size_t per_block_ = 0;  // descriptors in each block
  int64_t added_ = 0;
  double sort_seconds_ = 0;
  int runs_sent_ = 0;  // sorted runs already staged: more than the last means the server sorts
  double max_response_ = 0;
};

}  // namespace navmark::server::store
