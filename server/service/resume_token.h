// Resume tokens of a region stream: opaque to clients and authenticated, so a token resumes
// only the very request that produced it, at the position the server wrote into it.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "common/status.h"

namespace navmark::server::service {

// "r2.<8 hex: next index>.<32 hex: HMAC-SHA256(key, request, index), truncated>". The key is
// the store's (store::LoadResumeTokenKey), so every server over one store accepts the tokens
// of the others.
class ResumeTokens {
 public:
  explicit ResumeTokens(std::string key) : key_(std::move(key)) {}

  // `request` identifies the stream: the request's bytes without its held tiles and token.
  std::string Make(std::string_view request, uint32_t next_index) const;
  // The index a token names, or INVALID_ARGUMENT when it is malformed, altered, or made for
  // another request or by a server over another store.
  common::StatusOr<uint32_t> Parse(std::string_view token, std::string_view request) const;

 private:
  std::string Mac(std::string_view request, uint32_t next_index) const;
  std::string key_;
};

}  // namespace navmark::server::service
