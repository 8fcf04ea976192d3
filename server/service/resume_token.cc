#include "server/service/resume_token.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>

#include <cstdio>

namespace navmark::server::service {
namespace {

constexpr std::string_view kPrefix = "r2.";
constexpr size_t kIndexHex = 8, kMacHex = 32;

bool IsLowerHex(std::string_view s) {
  for (char c : s) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

}  // namespace

std::string ResumeTokens::Mac(std::string_view request, uint32_t next_index) const {
  // The index goes first at a fixed width, so no (request, index) pair reads as another.
  std::string msg(4, '\0');
  for (int i = 0; i < 4; ++i) msg[size_t(i)] = char((next_index >> (24 - 8 * i)) & 0xff);
  msg.append(request);
  unsigned char out[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  HMAC(EVP_sha256(), key_.data(), static_cast<int>(key_.size()),
       reinterpret_cast<const unsigned char*>(msg.data()), msg.size(), out, &len);
  std::string hex;
  char b[3];
  for (size_t i = 0; i < kMacHex / 2; ++i) {
    std::snprintf(b, sizeof b, "%02x", out[i]);
    hex += b;
  }
  return hex;
}

std::string ResumeTokens::Make(std::string_view request, uint32_t next_index) const {
  char index[kIndexHex + 1];
  std::snprintf(index, sizeof index, "%08x", next_index);
  return std::string(kPrefix) + index + "." + Mac(request, next_index);
}

common::StatusOr<uint32_t> ResumeTokens::Parse(std::string_view token,
                                               std::string_view request) const {
  const common::Status refused = common::InvalidArgument(
      "the resume token is not one this server made for this request (altered, damaged, or for "
      "another region or query): resend the request that produced it unchanged, or start again "
      "without a token");
  if (token.size() != kPrefix.size() + kIndexHex + 1 + kMacHex ||
      token.substr(0, kPrefix.size()) != kPrefix || token[kPrefix.size() + kIndexHex] != '.') {
    return refused;
  }
  const std::string_view index_hex = token.substr(kPrefix.size(), kIndexHex);
  const std::string_view mac = token.substr(kPrefix.size() + kIndexHex + 1);
  if (!IsLowerHex(index_hex) || !IsLowerHex(mac)) return refused;
  uint32_t index = 0;
  for (char c : index_hex) index = index * 16 + uint32_t(c <= '9' ? c - '0' : c - 'a' + 10);
  const std::string expected = Mac(request, index);
  if (CRYPTO_memcmp(expected.data(), mac.data(), kMacHex) != 0) return refused;
  return index;
}

}  // namespace navmark::server::service
