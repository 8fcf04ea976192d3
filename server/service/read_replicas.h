// Tile reads from hot standbys (PostgreSQL streaming replicas), never older than what this
// server has seen the primary hold. A replica serves a read only when it has replayed the
// primary's WAL up to both the primary's position sampled at most one period ago (writes made
// through any server) and this server's last write (store/replication.h); otherwise, or while
// it is down, the read goes to the primary. While the primary cannot be reached or does not
// answer the sampler (a failover, a hung node), the last position sampled stands, so that reads
// go on from the standbys.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "server/service/connection_pool.h"
#include "server/store/replication.h"

namespace navmark::server::service {

class ReadReplicas {
 public:
  struct Options {
    std::string primary;                // libpq string of the primary (for the position sampler)
    std::vector<std::string> replicas;  // libpq strings of the standbys
    int pool_size = 8;                  // connections per replica
    int statement_timeout_ms = 0;
    std::chrono::milliseconds sample_period{50};  // a sample older than 4 periods bounds nothing
    // A replica that failed is not tried for this long, doubled at each failure in a row up to
    // `down_for_max`: a hung node costs one probe per period instead of one per second. A
    // replica that answers as a primary (promoted) is asked again after `down_for`, always.
    std::chrono::milliseconds down_for{1000};
    std::chrono::milliseconds down_for_max{8000};
    // Longest wait for a replica's answer to the freshness probe (a tiny query): a node whose
    // processes are stopped holds the read no longer than this before the next one is asked.
    std::chrono::milliseconds probe_timeout{1000};
    // For a connection string that sets none: a hung replica's connection attempt ends then.
    int connect_timeout_s = 2;
    // While the sampler cannot reach the primary at all, replicas serve reads against the last
    // position sampled, for at most this long (a failover takes seconds).
    std::chrono::milliseconds primary_lost_grace{60000};
  };
  // Connects lazily: a replica that is down at start is used once it is up.
  static common::StatusOr<std::unique_ptr<ReadReplicas>> Open(Options options);
  ~ReadReplicas();

  // A lease on a replica that is up and has replayed up to what reads must see, or none: read on
  // the primary. `replica` identifies it for Failed().
  struct Read {
    ConnectionPool::Lease lease;
    size_t replica;
  };
  std::optional<Read> AcquireFresh();
  // false while the primary cannot be reached or has not answered the position sampler for a
  // few periods: a read waiting for a primary connection had better ask the replicas.
  bool PrimaryAnswers() const;
  // The read on `replica` failed: skip it for a while.
  void Failed(size_t replica);
  // After a write committed through `primary`: later reads must see it.
  common::Status NoteWrite(store::Connection& primary);

  struct Stats {
    uint64_t replica_reads = 0;   // leases handed out
    uint64_t behind = 0;          // reads sent to the primary: no replica had replayed enough
    uint64_t down = 0;            // replica failures (connect or query)
    uint64_t position_stale = 0;  // reads sent to the primary: no recent primary position
    uint64_t busy = 0;            // reads sent to the primary: every replica connection in use
    uint64_t primary_lost = 0;    // replica reads while the primary could not be reached
  };
  Stats stats() const;

 private:
  struct Replica {
    std::unique_ptr<ConnectionPool> pool;
    std::atomic<int64_t> down_until_ns{0};
    std::atomic<int> failures{0};  // in a row, since it last answered
  };
  ReadReplicas() = default;
  void SampleLoop();
  int64_t Required() const;
  int64_t MaxSampleAgeNs() const;
  // A replica's positions, its answer awaited no longer than the probe timeout.
  common::StatusOr<store::StandbyPosition> Probe(store::Connection& conn) const;
  // Since when (steady clock, ns) the primary is lost or silent; 0 while it answers.
  int64_t PrimaryLostSince(int64_t now) const;

  Options options_;
  std::vector<std::unique_ptr<Replica>> replicas_;
  std::atomic<size_t> next_{0};
  std::atomic<int64_t> sampled_{-1};       // the primary's WAL end, last sampled
  std::atomic<int64_t> sampled_at_ns_{0};  // when (steady clock)
  std::atomic<int64_t> own_write_{-1};     // the primary's WAL end after this server's last write
  std::atomic<int64_t> primary_lost_at_ns_{0};    // since when no sample succeeded; 0: reachable
  std::atomic<int64_t> sample_started_at_ns_{0};  // the sample waiting for an answer; 0: none
  mutable std::atomic<uint64_t> reads_{0}, behind_{0}, down_{0}, position_stale_{0}, busy_{0},
      primary_lost_reads_{0};
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread sampler_;
};

// ReadReplicas::NoteWrite when there are replicas. A failure is logged only: the write is
// committed, and the sampler's next position covers it within a period.
void NoteWrite(ReadReplicas* replicas, store::Connection& primary);

}  // namespace navmark::server::service
