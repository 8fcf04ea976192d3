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
    ConnectionPool::Options po;
    po.size = r->options_.pool_size;
    po.statement_timeout_ms = r->options_.statement_timeout_ms;
    po.connect_now = false;  // a replica may be down at start
    po.connect_timeout_s = r->options_.connect_timeout_s;
    NAVMARK_ASSIGN_OR_RETURN(rep->pool, ConnectionPool::Open(conninfo, po));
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
      auto fresh = store::Connection::Open(options_.primary, options_.connect_timeout_s);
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
      sample_started_at_ns_.store(at);
      auto pos = store::WalPosition(conn);
      sample_started_at_ns_.store(0);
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

int64_t ReadReplicas::MaxSampleAgeNs() const {
  return 4 * std::chrono::duration_cast<std::chrono::nanoseconds>(options_.sample_period).count();
}

int64_t ReadReplicas::PrimaryLostSince(int64_t now) const {
  const int64_t lost = primary_lost_at_ns_.load();
  if (lost != 0) return lost;
  // A sample that has waited for the primary's answer for a few periods is as good as a failed
  // one: the primary hangs (or is too loaded to answer, when it is no place for reads either).
  const int64_t asked = sample_started_at_ns_.load();
  if (asked != 0 && now - asked > MaxSampleAgeNs()) return asked;
  return 0;
}

bool ReadReplicas::PrimaryAnswers() const { return PrimaryLostSince(NowNs()) == 0; }

common::StatusOr<store::StandbyPosition> ReadReplicas::Probe(store::Connection& conn) const {
  const auto read_timeout = conn.reply_timeout();
  conn.set_reply_timeout(options_.probe_timeout);
  auto pos = store::ReplayPosition(conn);
  conn.set_reply_timeout(read_timeout);
  return pos;
}

std::optional<ReadReplicas::Read> ReadReplicas::AcquireFresh() {
  const int64_t now = NowNs();
  if (sampled_.load() < 0) {
    position_stale_++;
    return std::nullopt;
  }
  // While the primary cannot be reached or does not answer (it died, hangs, or is being
  // replaced by a failover), nothing new commits anywhere, so the last position still bounds
  // what a read must see: replicas keep serving through the failover instead of failing over
  // with it (for at most the grace). Otherwise a position older than a few periods bounds
  // nothing (the sampler is behind): the primary.
  const int64_t lost_since = PrimaryLostSince(now);
  const int64_t grace =
      std::chrono::duration_cast<std::chrono::nanoseconds>(options_.primary_lost_grace).count();
  const bool lost = lost_since != 0 && now - lost_since <= grace;
  if (lost) {
    primary_lost_reads_++;
  } else if (now - sampled_at_ns_.load() > MaxSampleAgeNs()) {
    position_stale_++;
    return std::nullopt;
  }
  const int64_t required = Required();
  const size_t n = replicas_.size();
  const size_t first = next_++;
  bool any_up = false, any_busy = false;
  // Without the primary, what must a read see? Not all the primary held: WAL it wrote and never
  // sent (it froze between the two) reaches no standby, and waiting for it would fail every
  // read until a new primary writes past it. Every acknowledged commit reached the synchronous
  // standby, so what the standbys have received, the most of any, is what survives: so each
  // up replica is asked once, and the one that has replayed the most serves if it has replayed
  // that (or the whole requirement).
  std::optional<Read> best;
  int64_t best_replayed = -1, most_received = -1;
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
    auto pos = Probe((*lease)->conn());
    if (!pos.ok()) {
      common::log::Warn("replica_failed",
                        {{"replica", std::to_string(i)}, {"error", pos.status().message()}});
      // It answered as a primary (promoted in a failover): healthy, only not a standby now,
      // and maybe one again soon: asked again after the base time, never longer.
      if (pos.status().code() == common::StatusCode::kFailedPrecondition) rep.failures.store(0);
      Failed(i);
      continue;
    }
    rep.failures.store(0);
    if (!lost) {
      if (pos->replayed < required) continue;
      reads_++;
      return Read{std::move(**lease), i};
    }
    most_received = std::max(most_received, pos->received);
    if (pos->replayed > best_replayed) {
      best_replayed = pos->replayed;
      best.reset();  // its lease back first (a lease cannot be assigned)
      best.emplace(Read{std::move(**lease), i});
    }
  }
  if (best) {
    // A standby whose primary just died replays the last of what it received within
    // milliseconds: wait for that rather than fail the read.
    const int64_t need = std::min(required, most_received);
    for (int t = 0; best_replayed < need && t < 25; ++t) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      auto pos = Probe(best->lease.conn());
      if (!pos.ok()) break;
      best_replayed = pos->replayed;
    }
    if (best_replayed >= need) {
      reads_++;
      return best;
    }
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
  Replica& rep = *replicas_[replica];
  const int64_t now = NowNs();
  // Reads that were already under way when it failed fail too: one failure, not several.
  int64_t seen = rep.down_until_ns.load();
  if (seen > now) return;
  const int in_a_row = std::min(rep.failures.load(), 16);
  const auto wait = std::min(options_.down_for * (int64_t{1} << in_a_row), options_.down_for_max);
  const int64_t until = now + std::chrono::duration_cast<std::chrono::nanoseconds>(wait).count();
  if (rep.down_until_ns.compare_exchange_strong(seen, until)) rep.failures++;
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
