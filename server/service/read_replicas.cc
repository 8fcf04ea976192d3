#include "server/service/read_replicas.h"

#include <algorithm>

#include "common/log.h"
#include "server/store/replication.h"

namespace navmark::server::service {
namespace {

int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

common::StatusOr<std::unique_ptr<ReadReplicas>> ReadReplicas::Open(Options options) {
  if (options.replicas.empty()) return common::InvalidArgument("no replica given");
  std::unique_ptr<ReadReplicas> r(new ReadReplicas());
  r->options_ = std::move(options);
  for (const auto& conninfo : r->options_.replicas) {
    auto rep = std::make_unique<Replica>();
    NAVMARK_ASSIGN_OR_RETURN(rep->pool, ConnectionPool::Open(conninfo, r->options_.pool_size,
                                                             r->options_.statement_timeout_ms,
                                                             /*connect_now=*/false));
    r->replicas_.push_back(std::move(rep));
  }
  r->sampler_ = std::thread([p = r.get()] { p->SampleLoop(); });
  return r;
}

ReadReplicas::~ReadReplicas() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  if (sampler_.joinable()) sampler_.join();
}

// The primary's WAL end, every period, on a connection of its own (the pool's may all be busy
// exactly when replicas are most wanted). A failed sample leaves the last one to age.
void ReadReplicas::SampleLoop() {
  store::Connection conn;
  std::unique_lock<std::mutex> lock(mu_);
  while (!stop_) {
    lock.unlock();
    if (PQstatus(conn.raw()) != CONNECTION_OK) {
      auto fresh = store::Connection::Open(options_.primary);
      if (fresh.ok()) {
        conn = std::move(*fresh);
        // A hung primary must not stall the sampler: its samples age, reads go to the primary
        // path, and the next sample is taken on a fresh connection (after a failover, the new
        // primary's).
        conn.set_reply_timeout(
            std::max(std::chrono::milliseconds(1000), 4 * options_.sample_period));
      }
    }
    bool sampled = false;
    if (PQstatus(conn.raw()) == CONNECTION_OK) {
      const int64_t at = NowNs();
      auto pos = store::WalPosition(conn);
      if (pos.ok()) {
        sampled_.store(*pos);
        sampled_at_ns_.store(at);
        sampled = true;
      }
    }
    if (sampled) {
      primary_lost_at_ns_.store(0);
    } else if (primary_lost_at_ns_.load() == 0) {
      primary_lost_at_ns_.store(NowNs());
    }
    lock.lock();
    cv_.wait_for(lock, options_.sample_period, [&] { return stop_; });
  }
}

int64_t ReadReplicas::Required() const { return std::max(sampled_.load(), own_write_.load()); }

std::optional<ReadReplicas::Read> ReadReplicas::AcquireFresh() {
  // A sample older than a few periods bounds nothing (the primary or the sampler is stuck).
  const int64_t now = NowNs();
  const int64_t max_age =
      4 * std::chrono::duration_cast<std::chrono::nanoseconds>(options_.sample_period).count();
  if (sampled_.load() < 0) {
    position_stale_++;
    return std::nullopt;
  }
  if (now - sampled_at_ns_.load() > max_age) {
    // No recent position. While the primary cannot be reached at all (it died, or is being
    // replaced by a failover), nothing new commits anywhere, so the last position still bounds
    // what a read must see: replicas keep serving through the failover instead of failing over
    // with it. Otherwise (the sampler is merely slow) nothing bounds a read: the primary.
    const int64_t lost = primary_lost_at_ns_.load();
    const int64_t grace =
        std::chrono::duration_cast<std::chrono::nanoseconds>(options_.primary_lost_grace).count();
    if (lost == 0 || now - lost > grace) {
      position_stale_++;
      return std::nullopt;
    }
    primary_lost_reads_++;
  }
  const int64_t required = Required();
  const size_t n = replicas_.size();
  const size_t first = next_++;
  bool any_up = false, any_busy = false;
  for (size_t k = 0; k < n; ++k) {
    const size_t i = (first + k) % n;
    Replica& rep = *replicas_[i];
    if (rep.down_until_ns.load() > now) continue;
    // No wait: a replica whose connections are all busy is skipped, the primary is the rest.
    auto lease = rep.pool->TryAcquire();
    if (!lease.ok()) {
      Failed(i);
      continue;
    }
    if (!lease->has_value()) {
      any_busy = true;
      continue;
    }
    any_up = true;
    auto replayed = store::ReplayPosition((*lease)->conn());
    if (!replayed.ok()) {
      common::log::Warn("replica_failed",
                        {{"replica", std::to_string(i)}, {"error", replayed.status().message()}});
      Failed(i);
      continue;
    }
    if (*replayed < required) continue;
    reads_++;
    return Read{std::move(**lease), i};
  }
  if (any_up) {
    behind_++;
  } else if (any_busy) {
    busy_++;
  }
  return std::nullopt;
}

void ReadReplicas::Failed(size_t replica) {
  down_++;
  const int64_t until =
      NowNs() + std::chrono::duration_cast<std::chrono::nanoseconds>(options_.down_for).count();
  replicas_[replica]->down_until_ns.store(until);
}

common::Status ReadReplicas::NoteWrite(store::Connection& primary) {
  NAVMARK_ASSIGN_OR_RETURN(const int64_t pos, store::WalPosition(primary));
  int64_t seen = own_write_.load();
  while (pos > seen && !own_write_.compare_exchange_weak(seen, pos)) {
  }
  return common::OkStatus();
}

void NoteWrite(ReadReplicas* replicas, store::Connection& primary) {
  if (!replicas) return;
  const auto st = replicas->NoteWrite(primary);
  if (!st.ok()) common::log::Warn("write_position_unknown", {{"error", st.message()}});
}

ReadReplicas::Stats ReadReplicas::stats() const {
  Stats s;
  s.replica_reads = reads_.load();
  s.behind = behind_.load();
  s.down = down_.load();
  s.position_stale = position_stale_.load();
  s.busy = busy_.load();
  s.primary_lost = primary_lost_reads_.load();
  return s;
}

}  // namespace navmark::server::service
