// Bearer-token authentication with roles. A tokens file has one `TOKEN ROLE [NAME]` per line
// (# starts a comment); roles: planner (read, preload), aircraft (read, upload), operator
// (everything, including recompute and corrections).
#pragma once

#include <grpcpp/server_context.h>

#include <initializer_list>
#include <map>
#include <string>
#include <string_view>

#include "common/status.h"

namespace navmark::server::service {

enum class Role { kPlanner, kAircraft, kOperator };

const char* RoleName(Role r);

struct Principal {
  Role role;
  std::string name;
};

class TokenTable {
 public:
  static common::StatusOr<TokenTable> LoadFile(const std::string& path);
  // The same from the file's text; errors name `where` (the file) and the line.
  static common::StatusOr<TokenTable> Parse(std::string_view text, const std::string& where);
  void Add(const std::string& token, Role role, const std::string& name);

  // UNAUTHENTICATED without a known bearer token, PERMISSION_DENIED for a role not in
  // `allowed` (operators are always allowed).
  common::StatusOr<Principal> Authorize(const grpc::ServerContext& ctx,
                                        std::initializer_list<Role> allowed,
                                        const char* what) const;
  size_t size() const { return tokens_.size(); }

 private:
  std::map<std::string, Principal> tokens_;
};

}  // namespace navmark::server::service
