#include "server/service/connection_pool.h"

namespace navmark::server::service {

common::StatusOr<std::unique_ptr<PooledConnection>> ConnectionPool::Connect() {
  NAVMARK_ASSIGN_OR_RETURN(auto conn,
                           store::Connection::Open(conninfo_, options_.connect_timeout_s));
  if (options_.statement_timeout_ms > 0) {
    NAVMARK_RETURN_IF_ERROR(
        conn.Execute("SET statement_timeout = " + std::to_string(options_.statement_timeout_ms)));
    // The server ends a statement at the timeout; a server that does not answer 2 s past it is
    // hung (or stopped), and the connection is dropped so that the next lease finds the node
    // that is writable now (libpq's multi-host target_session_attrs) instead of waiting on it.
    conn.set_reply_timeout(std::chrono::milliseconds(options_.statement_timeout_ms + 2000));
  }
  auto pc = std::make_unique<PooledConnection>();
  pc->conn = std::move(conn);
  NAVMARK_ASSIGN_OR_RETURN(auto st, store::LandmarkStore::Open(pc->conn));
  pc->store.emplace(std::move(st));
  return pc;
}

common::StatusOr<std::unique_ptr<ConnectionPool>> ConnectionPool::Open(const std::string& conninfo,
                                                                       const Options& options) {
  auto pool = std::unique_ptr<ConnectionPool>(new ConnectionPool());
  pool->conninfo_ = conninfo;
  pool->options_ = options;
  for (int i = 0; i < options.size; ++i) {
    if (!options.connect_now) {
      pool->free_.push_back(std::make_unique<PooledConnection>());  // opened on first lease
      continue;
    }
    NAVMARK_ASSIGN_OR_RETURN(auto c, pool->Connect());
    pool->free_.push_back(std::move(c));
  }
  return pool;
}

common::StatusOr<ConnectionPool::Lease> ConnectionPool::Acquire(std::chrono::milliseconds wait) {
  std::unique_ptr<PooledConnection> c;
  {
    std::unique_lock<std::mutex> lock(mu_);
    if (!cv_.wait_for(lock, wait, [&] { return !free_.empty(); })) {
      return common::Unavailable("all database connections are busy; retry shortly");
    }
    c = std::move(free_.back());
    free_.pop_back();
  }
  return Reopened(std::move(c));
}

common::StatusOr<std::optional<ConnectionPool::Lease>> ConnectionPool::TryAcquire() {
  std::unique_ptr<PooledConnection> c;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (free_.empty()) return std::optional<Lease>();
    c = std::move(free_.back());
    free_.pop_back();
  }
  NAVMARK_ASSIGN_OR_RETURN(auto lease, Reopened(std::move(c)));
  return std::optional<Lease>(std::move(lease));
}

common::StatusOr<ConnectionPool::Lease> ConnectionPool::Reopened(
    std::unique_ptr<PooledConnection> c) {
  if (PQstatus(c->conn.raw()) != CONNECTION_OK) {
    // The previous call lost it (database restarted), or it was never opened: open a fresh one.
    auto fresh = Connect();
    if (!fresh.ok()) {
      Return(std::move(c));
      return fresh.status();
    }
    c = std::move(*fresh);
  }
  return Lease(this, std::move(c));
}

void ConnectionPool::Return(std::unique_ptr<PooledConnection> c) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    free_.push_back(std::move(c));
  }
  cv_.notify_one();
}

}  // namespace navmark::server::service
