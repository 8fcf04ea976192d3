// A libpq connection with Status-returning calls, result ownership and transactions.
#pragma once

#include <libpq-fe.h>

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/status.h"

namespace navmark::server::store {

using common::Status;
using common::StatusOr;

// An owned PGresult.
class PgResult {
 public:
  PgResult() = default;
  explicit PgResult(PGresult* r) : r_(r) {}
  ~PgResult() { PQclear(r_); }
  PgResult(PgResult&& o) noexcept : r_(o.r_) { o.r_ = nullptr; }
  PgResult& operator=(PgResult&& o) noexcept;
  PgResult(const PgResult&) = delete;
  PgResult& operator=(const PgResult&) = delete;

  int rows() const { return PQntuples(r_); }
  int cols() const { return PQnfields(r_); }
  // Rows an INSERT/UPDATE/DELETE touched.
  int64_t affected_rows() const;
  bool IsNull(int row, int col) const { return PQgetisnull(r_, row, col) != 0; }
  std::string_view Text(int row, int col) const {
    return {PQgetvalue(r_, row, col), static_cast<size_t>(PQgetlength(r_, row, col))};
  }
  // Text-format accessors.
  int64_t Int(int row, int col) const;
  double Double(int row, int col) const;
  // Binary-format accessors (network byte order, as PostgreSQL sends them).
  const uint8_t* Bytes(int row, int col) const {
    return reinterpret_cast<const uint8_t*>(PQgetvalue(r_, row, col));
  }
  int Length(int row, int col) const { return PQgetlength(r_, row, col); }
  int64_t BinInt8(int row, int col) const;
  int32_t BinInt4(int row, int col) const;
  int16_t BinInt2(int row, int col) const;
  double BinFloat8(int row, int col) const;
  float BinFloat4(int row, int col) const;

 private:
  PGresult* r_ = nullptr;
};

using Params = std::vector<std::optional<std::string>>;

class Connection {
 public:
  // Opens a libpq connection ("host=... dbname=..." or "postgresql://..."). With
  // `default_connect_timeout_s` > 0, a connection string that sets no connect_timeout of its own
  // gets that one: libpq's default waits for ever on a server whose processes are stopped.
  static StatusOr<Connection> Open(const std::string& conninfo, int default_connect_timeout_s = 0);
  Connection() = default;
  ~Connection();
  Connection(Connection&& o) noexcept : c_(o.c_), reply_timeout_(o.reply_timeout_) {
    o.c_ = nullptr;
  }
  Connection& operator=(Connection&& o) noexcept;
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  // Runs one or more statements without parameters.
  Status Execute(std::string_view sql);
  // Runs one statement with text parameters; `binary_result` asks for binary columns.
  StatusOr<PgResult> Query(const std::string& sql, const Params& params = {},
                           bool binary_result = false);
  Status Prepare(const std::string& name, const std::string& sql);
  StatusOr<PgResult> QueryPrepared(const std::string& name, const Params& params,
                                   bool binary_result = false);

  // COPY ... FROM STDIN: start, send chunks, finish.
  Status BeginCopyIn(const std::string& copy_sql);
  Status PutCopyData(const char* data, size_t size);
  Status EndCopyIn();

  PGconn* raw() { return c_; }

  // Longest wait for the server's answer to one statement; 0 (the default) waits for ever.
  // Past it the connection is dropped and the call returns UNAVAILABLE. A hung server (its
  // processes stopped, its kernel still acknowledging, so no TCP timeout fires) would otherwise
  // hold the caller, and the pool's connection, for as long as it hangs: with a failover the
  // writable node has moved on by then.
  void set_reply_timeout(std::chrono::milliseconds t) { reply_timeout_ = t; }
  std::chrono::milliseconds reply_timeout() const { return reply_timeout_; }

 private:
  explicit Connection(PGconn* c) : c_(c) {}
  StatusOr<PgResult> Check(PGresult* r, std::string_view what);
  // PQexec's wait for the last result of what was sent, bounded by reply_timeout_. `sent` is
  // what PQsend* returned; on a timeout, `*timed_out` is set and the connection is closed.
  PGresult* AwaitResult(bool sent, bool* timed_out);
  // What PQexec did before sending, and PQsend* does not: results nobody read are dropped and a
  // COPY left open is ended, so that the next statement can be sent at all.
  void DiscardPending();
  StatusOr<PgResult> Finish(bool sent, std::string_view what);
  PGconn* c_ = nullptr;
  std::chrono::milliseconds reply_timeout_{0};
};

// BEGIN on construction via Begin(); ROLLBACK on destruction unless Commit() succeeded.
class Transaction {
 public:
  explicit Transaction(Connection& c) : c_(c) {}
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  // `mode`, e.g. "ISOLATION LEVEL REPEATABLE READ READ ONLY", follows BEGIN.
  Status Begin(const std::string& mode = "");
  Status Commit();
  Status Rollback();

 private:
  Connection& c_;
  bool open_ = false;
};

// Maps a failed PGresult (or connection) to a Status: unique violations to ALREADY_EXISTS,
// lost connections to UNAVAILABLE, everything else to INTERNAL, with PostgreSQL's message.
Status StatusFromPg(PGconn* conn, const PGresult* r, std::string_view what);

}  // namespace navmark::server::store
