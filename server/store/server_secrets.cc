#include "server/store/server_secrets.h"

namespace navmark::server::store {

StatusOr<std::string> LoadResumeTokenKey(Connection& conn) {
  NAVMARK_ASSIGN_OR_RETURN(
      auto r, conn.Query("SELECT secret FROM server_secrets WHERE name = 'resume_token_key'", {},
                         /*binary_result=*/true));
  if (r.rows() != 1) {
    return common::FailedPrecondition(
        "the store holds no resume-token key: run the migrations (navmark db migrate)");
  }
  return std::string(reinterpret_cast<const char*>(r.Bytes(0, 0)), size_t(r.Length(0, 0)));
}

}  // namespace navmark::server::store
