// A fixed pool of PostgreSQL connections, each with its prepared LandmarkStore, shared by the
// gRPC handler threads. A lost connection is reopened on its next lease.
#pragma once

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "server/store/landmark_store.h"

namespace navmark::server::service {

struct PooledConnection {
  store::Connection conn;
  std::optional<store::LandmarkStore> store;
};

class ConnectionPool {
 public:
  struct Options {
    int size = 8;
    // > 0 bounds every statement: longer ones end in DEADLINE_EXCEEDED, and a server that has
    // not answered 2 s past it is taken as hung (UNAVAILABLE, reopened).
    int statement_timeout_ms = 0;
    // Without it, connections open on their first lease (a replica may be down at start).
    bool connect_now = true;
    // For a connection string that sets none: how long a connection attempt may take (a hung
    // server would hold it for ever otherwise).
    int connect_timeout_s = 10;
  };
  static common::StatusOr<std::unique_ptr<ConnectionPool>> Open(const std::string& conninfo,
                                                                const Options& options);

  // A connection for the duration of a call; returned to the pool on destruction.
  class Lease {
   public:
    Lease(ConnectionPool* pool, std::unique_ptr<PooledConnection> c)
        : pool_(pool), c_(std::move(c)) {}
    Lease(Lease&&) = default;
    ~Lease() {
      if (c_) pool_->Return(std::move(c_));
    }
    store::Connection& conn() { return c_->conn; }
    store::LandmarkStore& store() { return *c_->store; }

   private:
    ConnectionPool* pool_;
    std::unique_ptr<PooledConnection> c_;
  };

  // UNAVAILABLE if none is free within `wait`.
  common::StatusOr<Lease> Acquire(std::chrono::milliseconds wait = std::chrono::seconds(10));
  // A free connection now, or none if all are busy; an error if it cannot be (re)opened.
  common::StatusOr<std::optional<Lease>> TryAcquire();

 private:
  common::StatusOr<std::unique_ptr<PooledConnection>> Connect();
  common::StatusOr<Lease> Reopened(std::unique_ptr<PooledConnection> c);
  void Return(std::unique_ptr<PooledConnection> c);
  std::string conninfo_;
  Options options_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<std::unique_ptr<PooledConnection>> free_;
};

}  // namespace navmark::server::service
