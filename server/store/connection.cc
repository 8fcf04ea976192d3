#include "server/store/connection.h"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace navmark::server::store {
namespace {

template <typename T>
T ReadBigEndian(const uint8_t* p) {
  T v;
  if constexpr (sizeof(T) == 2) {
    uint16_t u;
    std::memcpy(&u, p, 2);
    u = ntohs(u);
    std::memcpy(&v, &u, 2);
  } else if constexpr (sizeof(T) == 4) {
    uint32_t u;
    std::memcpy(&u, p, 4);
    u = ntohl(u);
    std::memcpy(&v, &u, 4);
  } else {
    uint64_t u;
    std::memcpy(&u, p, 8);
    u = be64toh(u);
    std::memcpy(&v, &u, 8);
  }
  return v;
}

std::string Trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

}  // namespace

PgResult& PgResult::operator=(PgResult&& o) noexcept {
  if (this != &o) {
    PQclear(r_);
    r_ = o.r_;
    o.r_ = nullptr;
  }
  return *this;
}

int64_t PgResult::affected_rows() const {
  const char* s = PQcmdTuples(r_);
  return (s && *s) ? std::atoll(s) : 0;
}

// strtoll/strtod, not std::stoll/stod: those throw on a subnormal or out-of-range value, and an
// exception must not escape an RPC handler (after a commit, it would report committed work as
// failed). PostgreSQL's own text is always well formed.
int64_t PgResult::Int(int row, int col) const {
  const std::string t(Text(row, col));
  return std::strtoll(t.c_str(), nullptr, 10);
}
double PgResult::Double(int row, int col) const {
  const std::string t(Text(row, col));
  return std::strtod(t.c_str(), nullptr);
}
int64_t PgResult::BinInt8(int row, int col) const {
  return ReadBigEndian<int64_t>(Bytes(row, col));
}
int32_t PgResult::BinInt4(int row, int col) const {
  return ReadBigEndian<int32_t>(Bytes(row, col));
}
int16_t PgResult::BinInt2(int row, int col) const {
  return ReadBigEndian<int16_t>(Bytes(row, col));
}
double PgResult::BinFloat8(int row, int col) const {
  return ReadBigEndian<double>(Bytes(row, col));
}
float PgResult::BinFloat4(int row, int col) const { return ReadBigEndian<float>(Bytes(row, col)); }

Status StatusFromPg(PGconn* conn, const PGresult* r, std::string_view what) {
  std::string msg;
  const char* sqlstate = r ? PQresultErrorField(r, PG_DIAG_SQLSTATE) : nullptr;
  if (r) {
    const char* primary = PQresultErrorField(r, PG_DIAG_MESSAGE_PRIMARY);
    const char* detail = PQresultErrorField(r, PG_DIAG_MESSAGE_DETAIL);
    const char* hint = PQresultErrorField(r, PG_DIAG_MESSAGE_HINT);
    msg = primary ? primary : Trim(PQresultErrorMessage(r));
    if (detail) msg += " (" + std::string(detail) + ")";
    if (hint) msg += "; hint: " + std::string(hint);
  }
  if (msg.empty() && conn) msg = Trim(PQerrorMessage(conn));
  std::string text = std::string(what) + ": " + msg;
  if (sqlstate) text += " [SQLSTATE " + std::string(sqlstate) + "]";
  // Clients see a stable message; PostgreSQL's text (SQL, values, socket paths) stays in the
  // message, which only the server's log and its operators read.
  const std::string said(what);
  if (conn && PQstatus(conn) != CONNECTION_OK) {
    return common::Unavailable(text +
                               " - the database connection was lost; check that the "
                               "server is running and retry")
        .WithPublicMessage(said + ": the landmark store is unreachable; retry later");
  }
  if (sqlstate && (std::strcmp(sqlstate, "25006") == 0 || std::strncmp(sqlstate, "57P", 3) == 0)) {
    // read_only_sql_transaction (the node was demoted to a standby under this connection),
    // admin/crash shutdown, cannot_connect_now: nothing was written, and another node (after a
    // failover) or the same one a moment later takes the retry.
    return common::Unavailable(text +
                               " - the database node cannot take this now (failover or "
                               "restart); retry")
        .WithPublicMessage(said + ": the landmark store is changing over; retry");
  }
  if (sqlstate && std::strcmp(sqlstate, "23505") == 0) {
    return Status(common::StatusCode::kAlreadyExists, text)
        .WithPublicMessage(said + ": it exists already");
  }
  if (sqlstate && (std::strcmp(sqlstate, "40P01") == 0 || std::strcmp(sqlstate, "40001") == 0)) {
    // deadlock_detected, serialization_failure: nothing was written; the work may be retried.
    return common::Aborted(text + " - a concurrent transaction conflicted; retry")
        .WithPublicMessage(said + ": a concurrent change conflicted; nothing was written, retry");
  }
  if (sqlstate && (std::strncmp(sqlstate, "22", 2) == 0 || std::strncmp(sqlstate, "23", 2) == 0)) {
    return common::InvalidArgument(text).WithPublicMessage(
        said + ": the request holds a value the store cannot take (out of range or malformed)");
  }
  if (sqlstate && std::strcmp(sqlstate, "57014") == 0) {
    // query_canceled: raised by statement_timeout, the server's per-call time limit.
    const std::string why =
        " - the database work took longer than this server allows "
        "(statement timeout); ask for less, or raise the limit";
    return common::Status(common::StatusCode::kDeadlineExceeded, text + why)
        .WithPublicMessage(said + why);
  }
  return common::Internal(text).WithPublicMessage(said + ": the landmark store failed");
}

StatusOr<Connection> Connection::Open(const std::string& conninfo, int default_connect_timeout_s) {
  // The connection string is expanded in place of `dbname`, after connect_timeout: a
  // connect_timeout it sets itself comes later and wins (libpq: the last value of a key word).
  const std::string timeout = std::to_string(default_connect_timeout_s);
  const char* keys[] = {"connect_timeout", "dbname", nullptr};
  const char* values[] = {default_connect_timeout_s > 0 ? timeout.c_str() : nullptr,
                          conninfo.c_str(), nullptr};
  PGconn* c = PQconnectdbParams(keys, values, /*expand_dbname=*/1);
  if (c == nullptr) return common::Internal("libpq could not allocate a connection");
  if (PQstatus(c) != CONNECTION_OK) {
    std::string err = Trim(PQerrorMessage(c));
    PQfinish(c);
    return common::Unavailable("cannot connect to PostgreSQL (" + conninfo + "): " + err +
                               ". Start the embedded database with `navmark db start`, or "
                               "pass --db with a reachable PostGIS.")
        .WithPublicMessage("the server cannot reach its landmark store; retry later");
  }
  // Keep the server quiet: NOTICEs (e.g. "relation already exists, skipping") go nowhere.
  PQsetNoticeProcessor(
      c, [](void*, const char*) {}, nullptr);
  return Connection(c);
}

Connection::~Connection() {
  if (c_) PQfinish(c_);
}

Connection& Connection::operator=(Connection&& o) noexcept {
  if (this != &o) {
    if (c_) PQfinish(c_);
    c_ = o.c_;
    reply_timeout_ = o.reply_timeout_;
    o.c_ = nullptr;
  }
  return *this;
}

void Connection::DiscardPending() {
  if (c_ == nullptr || PQstatus(c_) != CONNECTION_OK) return;
  while (PGresult* r = PQgetResult(c_)) {
    const ExecStatusType st = PQresultStatus(r);
    PQclear(r);
    if (st == PGRES_COPY_IN) {
      // A COPY left open (its writer gave up halfway): end it, and swallow its error below.
      if (PQputCopyEnd(c_, "COPY abandoned by the next statement") < 0) return;
    } else if (st == PGRES_COPY_OUT || st == PGRES_COPY_BOTH) {
      return;  // never started by this class
    }
    if (PQstatus(c_) == CONNECTION_BAD) return;
  }
}

PGresult* Connection::AwaitResult(bool sent, bool* timed_out) {
  *timed_out = false;
  if (!sent) return nullptr;  // PQerrorMessage says why
  if (reply_timeout_.count() > 0) {
    const auto deadline = std::chrono::steady_clock::now() + reply_timeout_;
    while (PQisBusy(c_)) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      pollfd p{PQsocket(c_), POLLIN, 0};
      const int n = left.count() > 0 ? poll(&p, 1, static_cast<int>(left.count())) : 0;
      if (n == 0) {
        // Closing our end makes libpq see the connection as lost (CONNECTION_BAD), so the
        // pool opens a fresh one, to whichever node is writable then.
        *timed_out = true;
        shutdown(PQsocket(c_), SHUT_RDWR);
        (void)PQconsumeInput(c_);
        break;
      }
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 || !PQconsumeInput(c_)) break;  // PQgetResult reports the error
    }
  }
  // As PQexec: the last result, except that a COPY's start is returned at once.
  PGresult* last = nullptr;
  while (PGresult* r = PQgetResult(c_)) {
    PQclear(last);
    last = r;
    const ExecStatusType st = PQresultStatus(r);
    if (st == PGRES_COPY_IN || st == PGRES_COPY_OUT || st == PGRES_COPY_BOTH) break;
    if (PQstatus(c_) == CONNECTION_BAD) break;
  }
  return last;
}

StatusOr<PgResult> Connection::Finish(bool sent, std::string_view what) {
  bool timed_out = false;
  PGresult* r = AwaitResult(sent, &timed_out);
  if (timed_out) {
    PQclear(r);
    const std::string said(what);
    return common::Unavailable(said + ": the database did not answer within " +
                               std::to_string(reply_timeout_.count()) +
                               " ms; the connection is dropped (a hung or failed-over server?)")
        .WithPublicMessage(said + ": the landmark store did not answer; retry");
  }
  return Check(r, what);
}

StatusOr<PgResult> Connection::Check(PGresult* r, std::string_view what) {
  PgResult owned(r);
  ExecStatusType st = r ? PQresultStatus(r) : PGRES_FATAL_ERROR;
  if (st == PGRES_COMMAND_OK || st == PGRES_TUPLES_OK || st == PGRES_COPY_IN) return owned;
  return StatusFromPg(c_, r, what);
}

Status Connection::Execute(std::string_view sql) {
  std::string s(sql);
  DiscardPending();
  auto r = Finish(PQsendQuery(c_, s.c_str()) == 1, "query failed");
  return r.ok() ? common::OkStatus() : r.status();
}

namespace {
struct ParamArrays {
  std::vector<const char*> values;
  explicit ParamArrays(const Params& p) {
    values.reserve(p.size());
    for (const auto& v : p) values.push_back(v ? v->c_str() : nullptr);
  }
};
}  // namespace

StatusOr<PgResult> Connection::Query(const std::string& sql, const Params& params,
                                     bool binary_result) {
  ParamArrays a(params);
  DiscardPending();
  return Finish(PQsendQueryParams(c_, sql.c_str(), static_cast<int>(params.size()), nullptr,
                                  a.values.data(), nullptr, nullptr, binary_result ? 1 : 0) == 1,
                "query failed");
}

Status Connection::Prepare(const std::string& name, const std::string& sql) {
  DiscardPending();
  auto r = Finish(PQsendPrepare(c_, name.c_str(), sql.c_str(), 0, nullptr) == 1,
                  "preparing statement '" + name + "' failed");
  return r.ok() ? common::OkStatus() : r.status();
}

StatusOr<PgResult> Connection::QueryPrepared(const std::string& name, const Params& params,
                                             bool binary_result) {
  ParamArrays a(params);
  DiscardPending();
  return Finish(PQsendQueryPrepared(c_, name.c_str(), static_cast<int>(params.size()),
                                    a.values.data(), nullptr, nullptr, binary_result ? 1 : 0) == 1,
                "statement '" + name + "' failed");
}

Status Connection::BeginCopyIn(const std::string& copy_sql) {
  bool timed_out = false;
  DiscardPending();
  PGresult* r = AwaitResult(PQsendQuery(c_, copy_sql.c_str()) == 1, &timed_out);
  if (r == nullptr || PQresultStatus(r) != PGRES_COPY_IN) {
    Status s = StatusFromPg(c_, r, "COPY could not start");
    PQclear(r);
    return s;
  }
  PQclear(r);
  return common::OkStatus();
}

Status Connection::PutCopyData(const char* data, size_t size) {
  if (PQputCopyData(c_, data, static_cast<int>(size)) != 1) {
    return StatusFromPg(c_, nullptr, "COPY data could not be sent");
  }
  return common::OkStatus();
}

Status Connection::EndCopyIn() {
  if (PQputCopyEnd(c_, nullptr) != 1) return StatusFromPg(c_, nullptr, "COPY could not end");
  auto r = Finish(true, "COPY failed");
  return r.ok() ? common::OkStatus() : r.status();
}

Transaction::~Transaction() {
  if (open_) (void)Rollback();
}

Status Transaction::Begin(const std::string& mode) {
  NAVMARK_RETURN_IF_ERROR(c_.Execute(mode.empty() ? "BEGIN" : "BEGIN " + mode));
  open_ = true;
  return common::OkStatus();
}

Status Transaction::Commit() {
  open_ = false;
  return c_.Execute("COMMIT");
}

Status Transaction::Rollback() {
  open_ = false;
  return c_.Execute("ROLLBACK");
}

}  // namespace navmark::server::store
