#include "server/service/grpc_status.h"

#include <gtest/gtest.h>

#include "server/service/resume_token.h"

namespace navmark::server::service {
namespace {

TEST(ToGrpc, ServerFaultsAndOperatorDetailNeverReachTheClient) {
  const auto unreachable =
      common::Unavailable("cannot connect to PostgreSQL (host=/srv/secret/socket password=hunter2)")
          .WithPublicMessage("the server cannot reach its landmark store; retry later");
  const auto g = ToGrpc(unreachable);
  EXPECT_EQ(g.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(g.error_message().find("host="), std::string::npos) << g.error_message();
  EXPECT_EQ(g.error_message().find("hunter2"), std::string::npos);
  EXPECT_NE(g.error_message().find("retry later"), std::string::npos);
  EXPECT_NE(g.error_message().find("incident"), std::string::npos);
  // An INTERNAL without a public message gets a generic one.
  const auto internal = ToGrpc(common::Internal("ERROR: relation \"landmarks\" [SQLSTATE 42P01]"));
  EXPECT_EQ(internal.error_code(), grpc::StatusCode::INTERNAL);
  EXPECT_EQ(internal.error_message().find("SQLSTATE"), std::string::npos);
  // Two incidents are told apart.
  EXPECT_NE(ToGrpc(common::Internal("x")).error_message(), internal.error_message());
  // A client's mistake keeps its own words; context stays with the public message too.
  EXPECT_EQ(ToGrpc(common::InvalidArgument("zoom must be 1-30")).error_message(),
            "zoom must be 1-30");
  const auto range =
      common::InvalidArgument("value \"3000000000\" is out of range for type integer")
          .WithPublicMessage("a value is out of range")
          .WithContext("upload");
  EXPECT_EQ(ToGrpc(range).error_message().rfind("upload: a value is out of range", 0), 0u)
      << ToGrpc(range).error_message();
  EXPECT_NE(range.message().find("3000000000"), std::string::npos);  // the operator's copy
}

TEST(ResumeTokens, OnlyTheTokenMadeForTheRequestParses) {
  const ResumeTokens tokens(std::string(32, '\x42'));
  const std::string t = tokens.Make("request-a", 17);
  auto ok = tokens.Parse(t, "request-a");
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(*ok, 17u);
  EXPECT_FALSE(tokens.Parse(t, "request-b").ok());
  EXPECT_FALSE(ResumeTokens(std::string(32, '\x43')).Parse(t, "request-a").ok());
  // Every single-character change is refused.
  for (size_t i = 0; i < t.size(); ++i) {
    for (char c : {'0', '9', 'a', 'f', 'A', '.', ' ', '+'}) {
      if (t[i] == c) continue;
      std::string bad = t;
      bad[i] = c;
      EXPECT_FALSE(tokens.Parse(bad, "request-a").ok()) << bad;
    }
  }
  EXPECT_FALSE(tokens.Parse(t + "0", "request-a").ok());
  EXPECT_FALSE(tokens.Parse(t.substr(1), "request-a").ok());
  EXPECT_FALSE(tokens.Parse("", "request-a").ok());
}

}  // namespace
}  // namespace navmark::server::service
