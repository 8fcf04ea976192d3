// The server's tokens file (`TOKEN ROLE [NAME]` per line, # comments), parsed as
// TokenTable::LoadFile parses it: any bytes load as a non-empty table or are refused with a
// message.
#include <cstddef>
#include <cstdint>

#include "fuzz/fuzz_support.h"
#include "server/service/auth.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  navmark::fuzz::WriteSeedsIfAsked(
      {"planner-token-0001 planner mission-planning\n"
       "aircraft-token-0042 aircraft tail-42   # the test aircraft\n"
       "operator-token-0001 operator\n",
       "# only comments\n\n", "short planner\n", "long-enough-token-1 pilot\n"});
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto table = navmark::server::service::TokenTable::Parse(text, "tokens.txt");
  if (table.ok()) {
    navmark::fuzz::Check(table->size() > 0, "an empty token table loaded");
  } else {
    navmark::fuzz::Check(!table.status().message().empty(), "a refusal without a message");
  }
  return 0;
}
