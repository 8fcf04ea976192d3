// Status and StatusOr: the error type of every NavMark library. No exceptions cross module
// boundaries; a failure carries a code (gRPC-compatible numbering) and a message that tells a
// person what was wrong and what to do.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <variant>

namespace navmark::common {

// Numbered as grpc::StatusCode so that the gRPC layer maps codes one to one.
enum class StatusCode {
  kOk = 0,
  kCancelled = 1,
  kUnknown = 2,
  kInvalidArgument = 3,
  kDeadlineExceeded = 4,
  kNotFound = 5,
  kAlreadyExists = 6,
  kPermissionDenied = 7,
  kResourceExhausted = 8,
  kFailedPrecondition = 9,
  kAborted = 10,
  kOutOfRange = 11,
  kUnimplemented = 12,
  kInternal = 13,
  kUnavailable = 14,
  kDataLoss = 15,
  kUnauthenticated = 16,
};

const char* StatusCodeName(StatusCode code);

class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  // "INVALID_ARGUMENT: message", or "OK".
  std::string ToString() const;
  // Prefixes context to the message ("while X: message"), keeping the code.
  Status WithContext(const std::string& context) const;

  // What a client across a trust boundary may read, when the message holds detail meant for
  // the operator only (SQL, connection strings, socket paths). Empty: the message is public.
  const std::string& public_message() const { return public_message_; }
  Status WithPublicMessage(std::string public_message) const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
  std::string public_message_;
};

inline Status OkStatus() { return {}; }
inline Status InvalidArgument(std::string m) {
  return {StatusCode::kInvalidArgument, std::move(m)};
}
inline Status NotFound(std::string m) { return {StatusCode::kNotFound, std::move(m)}; }
inline Status FailedPrecondition(std::string m) {
  return {StatusCode::kFailedPrecondition, std::move(m)};
}
inline Status Internal(std::string m) { return {StatusCode::kInternal, std::move(m)}; }
inline Status Unavailable(std::string m) { return {StatusCode::kUnavailable, std::move(m)}; }
inline Status DataLoss(std::string m) { return {StatusCode::kDataLoss, std::move(m)}; }
inline Status Aborted(std::string m) { return {StatusCode::kAborted, std::move(m)}; }
inline Status OutOfRange(std::string m) { return {StatusCode::kOutOfRange, std::move(m)}; }
inline Status Cancelled(std::string m) { return {StatusCode::kCancelled, std::move(m)}; }

// A value or the Status that explains why there is none.
template <typename T>
class [[nodiscard]] StatusOr {
 public:
  StatusOr(T value) : value_(std::move(value)) {}         // NOLINT: implicit by design
  StatusOr(Status status) : status_(std::move(status)) {  // NOLINT
    if (status_.ok()) status_ = Internal("StatusOr constructed from an OK status without a value");
  }

  bool ok() const { return value_.has_value(); }
  const Status& status() const { return status_; }
  T& value() & { return *value_; }
  const T& value() const& { return *value_; }
  T&& value() && { return std::move(*value_); }
  T* operator->() { return &*value_; }
  const T* operator->() const { return &*value_; }
  T& operator*() & { return *value_; }
  const T& operator*() const& { return *value_; }

 private:
  Status status_;
  std::optional<T> value_;
};

}  // namespace navmark::common

// Returns from the enclosing function when `expr` (a Status) is not OK.
#define NAVMARK_RETURN_IF_ERROR(expr)                   \
  do {                                                  \
    ::navmark::common::Status navmark_status_ = (expr); \
    if (!navmark_status_.ok()) return navmark_status_;  \
  } while (0)

#define NAVMARK_CONCAT_INNER(a, b) a##b
#define NAVMARK_CONCAT(a, b) NAVMARK_CONCAT_INNER(a, b)
// Declares `lhs` from a StatusOr expression, or returns its Status.
#define NAVMARK_ASSIGN_OR_RETURN(lhs, expr)                \
  auto NAVMARK_CONCAT(navmark_or_, __LINE__) = (expr);     \
  if (!NAVMARK_CONCAT(navmark_or_, __LINE__).ok())         \
    return NAVMARK_CONCAT(navmark_or_, __LINE__).status(); \
  lhs = std::move(NAVMARK_CONCAT(navmark_or_, __LINE__)).value()
