// Resume tokens as a client could send them: the input is a token, a NUL, and the stream's
// request identity. A token is accepted only if it is exactly the one the server would make for
// that request and index; anything else (a changed character, a suffix, another request) is
// refused. A forged token that passed would let a client resume into another region.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz/fuzz_support.h"
#include "server/service/resume_token.h"

namespace {
const navmark::server::service::ResumeTokens& Tokens() {
  static const navmark::server::service::ResumeTokens t("fuzz-key-0123456789abcdef0123456789");
  return t;
}
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const std::string request = "\x08\x0f\x12\x20region-request-bytes";
  std::vector<std::string> seeds;
  for (uint32_t i : {0u, 7u, 65535u})
    seeds.push_back(Tokens().Make(request, i) + std::string(1, '\0') + request);
  navmark::fuzz::WriteSeedsIfAsked(seeds);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  const size_t nul = in.find('\0');
  const std::string_view token = in.substr(0, nul);
  const std::string_view request = nul == std::string_view::npos ? "" : in.substr(nul + 1);
  auto index = Tokens().Parse(token, request);
  if (index.ok())
    navmark::fuzz::Check(Tokens().Make(request, *index) == token,
                         "a token accepted that the server would not have made");
  return 0;
}
