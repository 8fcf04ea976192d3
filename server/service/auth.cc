#include "server/service/auth.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>

namespace navmark::server::service {

const char* RoleName(Role r) {
  switch (r) {
    case Role::kPlanner:
      return "planner";
    case Role::kAircraft:
      return "aircraft";
    case Role::kOperator:
      return "operator";
  }
  return "?";
}

void TokenTable::Add(const std::string& token, Role role, const std::string& name) {
  tokens_[token] = Principal{role, name};
}

common::StatusOr<TokenTable> TokenTable::LoadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return common::NotFound("cannot read the tokens file '" + path + "'");
  std::stringstream text;
  text << in.rdbuf();
  return Parse(text.str(), path);
}

common::StatusOr<TokenTable> TokenTable::Parse(std::string_view text, const std::string& path) {
  std::istringstream in{std::string(text)};
  TokenTable t;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream words(line);
    std::string token, role, name;
    if (!(words >> token)) continue;
    words >> role >> name;
    Role r;
    if (role == "planner") {
      r = Role::kPlanner;
    } else if (role == "aircraft") {
      r = Role::kAircraft;
    } else if (role == "operator") {
      r = Role::kOperator;
    } else {
      // A role of token length is likely a token in the wrong column: not echoed to the log.
      const std::string shown = role.size() < 16 ? "'" + role + "'" : "of 16 characters or more";
      return common::InvalidArgument(path + ":" + std::to_string(n) + ": the role " + shown +
                                     " is not one of planner, aircraft, operator");
    }
    if (token.size() < 16) {
      return common::InvalidArgument(path + ":" + std::to_string(n) +
                                     ": tokens must be at least 16 characters");
    }
    t.Add(token, r, name.empty() ? "line " + std::to_string(n) : name);
  }
  if (t.size() == 0) return common::InvalidArgument("the tokens file '" + path + "' has no tokens");
  return t;
}

common::StatusOr<Principal> TokenTable::Authorize(const grpc::ServerContext& ctx,
                                                  std::initializer_list<Role> allowed,
                                                  const char* what) const {
  const auto& md = ctx.client_metadata();
  auto it = md.find("authorization");
  if (it == md.end()) {
    return common::Status(common::StatusCode::kUnauthenticated,
                          "no credentials: send the header 'authorization: Bearer <token>'");
  }
  const std::string value(it->second.data(), it->second.size());
  // The scheme is case-insensitive (RFC 7235 section 2.1): "Bearer", "bearer", "BEARER".
  const std::string prefix = "bearer ";
  const bool bearer = value.size() >= prefix.size() &&
                      std::equal(prefix.begin(), prefix.end(), value.begin(), [](char p, char v) {
                        return p == std::tolower(static_cast<unsigned char>(v));
                      });
  if (!bearer) {
    return common::Status(common::StatusCode::kUnauthenticated,
                          "the authorization header must be 'Bearer <token>'");
  }
  auto p = tokens_.find(value.substr(prefix.size()));
  if (p == tokens_.end()) {
    return common::Status(common::StatusCode::kUnauthenticated, "unknown token");
  }
  if (p->second.role == Role::kOperator) return p->second;
  for (Role r : allowed) {
    if (r == p->second.role) return p->second;
  }
  std::string roles;
  for (Role r : allowed) roles += std::string(roles.empty() ? "" : ", ") + RoleName(r);
  roles += std::string(roles.empty() ? "" : ", ") + "operator";
  return common::Status(common::StatusCode::kPermissionDenied,
                        std::string(what) + " needs the role " + roles + "; '" + p->second.name +
                            "' is " + RoleName(p->second.role));
}

}  // namespace navmark::server::service
