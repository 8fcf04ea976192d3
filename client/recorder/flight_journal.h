// The on-board flight recorder (dissertation §3.5, eq. 75-79): per frame, the landmarks
// queried (Q_t), the inliers of the accepted fix (I_t) and the candidates rejected as outliers
// (O_t), appended to a journal that survives power loss. Each record is framed, numbered and
// checksummed (XXH3-64) and synced before Append returns, so after a crash every complete
// record reads back and a torn last record is detected and dropped; nothing before it is lost.
//
// File: "NMJ1" + flight id (u16 length + bytes), then records:
//   u32 magic 'NMRC' | u32 payload length | u64 sequence | payload | u64 XXH3(seq + payload)
// Payload: frame (i64), time (f64), then Q, I, O as sorted landmark ids, each a varint count
// and varint deltas (ids are database keys, so deltas are small).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"

namespace navmark::client::recorder {

struct FrameObservations {
  int64_t frame = 0;
  double time_s = 0;
  std::vector<int64_t> queried, inliers, outliers;  // Q_t, I_t, O_t
  bool operator==(const FrameObservations&) const = default;
};

struct JournalContents {
  std::string flight_id;
  std::vector<FrameObservations> records;
  int64_t valid_bytes = 0;  // length of the intact prefix
  int64_t torn_bytes = 0;   // bytes after it: a record cut short by a crash, or damage
  std::string damage;       // what was wrong with the first bad record ("" if none)
};

// Reads every intact record; stops at the first torn or damaged one and says so.
common::StatusOr<JournalContents> ReadJournal(const std::string& path);

class FlightJournal {
 public:
  // Creates the journal, or reopens it for appending after its last intact record (a torn tail
  // from a crash is cut off). Refuses a journal of another flight.
  static common::StatusOr<FlightJournal> Open(const std::string& path,
                                              const std::string& flight_id);
  FlightJournal(FlightJournal&&) noexcept;
  FlightJournal& operator=(FlightJournal&&) noexcept;
  ~FlightJournal();

  // Appends one frame's sets and syncs it to storage. Ids need not be sorted.
  common::Status Append(const FrameObservations& obs);
  int64_t records() const { return next_seq_; }
  // Records recovered when the journal was reopened, and bytes of torn tail cut off.
  int64_t recovered() const { return recovered_; }
  int64_t dropped_bytes() const { return dropped_bytes_; }

 private:
  FlightJournal() = default;
  int fd_ = -1;
  std::string path_;
  int64_t next_seq_ = 0, recovered_ = 0, dropped_bytes_ = 0;
  int64_t offset_ = 0;  // end of the last intact record
};

}  // namespace navmark::client::recorder
