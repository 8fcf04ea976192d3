// The --server list: one address dialled as given, several resolved into one round-robin
// target, and every malformed list refused with what is wrong.
#include "client/cache/server_channel.h"

#include <grpcpp/create_channel.h>
#include <gtest/gtest.h>

namespace navmark::client::cache {
namespace {

std::string Error(const std::string& servers) {
  auto t = ServerTarget(servers);
  EXPECT_FALSE(t.ok()) << servers << " gave " << *t;
  EXPECT_EQ(t.status().code(), common::StatusCode::kInvalidArgument);
  return t.ok() ? "" : std::string(t.status().message());
}

TEST(ServerTarget, OneAddressIsDialledAsGiven) {
  EXPECT_EQ(*ServerTarget("localhost:50051"), "localhost:50051");
  EXPECT_EQ(*ServerTarget("  10.0.0.5:7000 "), "10.0.0.5:7000");
  EXPECT_EQ(*ServerTarget("unix:/run/navmark.sock"), "unix:/run/navmark.sock");
}

TEST(ServerTarget, SeveralBecomeOneResolvedTarget) {
  EXPECT_EQ(*ServerTarget("127.0.0.1:5001,127.0.0.1:5002"), "ipv4:127.0.0.1:5001,127.0.0.1:5002");
  EXPECT_EQ(*ServerTarget("127.0.0.1:5001, 127.0.0.2:5002, 127.0.0.3:5003"),
            "ipv4:127.0.0.1:5001,127.0.0.2:5002,127.0.0.3:5003");
  EXPECT_EQ(*ServerTarget("[::1]:5001,[::1]:5002"), "ipv6:[::1]:5001,[::1]:5002");
  // A name is resolved (localhost is in every /etc/hosts; its first address may be v4 or v6).
  auto named = ServerTarget("localhost:5001,localhost:5002");
  ASSERT_TRUE(named.ok()) << named.status().ToString();
  EXPECT_TRUE(named->rfind("ipv4:", 0) == 0 || named->rfind("ipv6:", 0) == 0) << *named;
  EXPECT_NE(named->find(":5002"), std::string::npos) << *named;
}

TEST(ServerTarget, MalformedListsSayWhatIsWrong) {
  EXPECT_NE(Error("").find("empty server address"), std::string::npos);
  EXPECT_NE(Error("127.0.0.1:1,,127.0.0.1:2").find("empty server address"), std::string::npos);
  EXPECT_NE(Error("127.0.0.1:1,").find("empty server address"), std::string::npos);
  EXPECT_NE(Error("127.0.0.1:1,127.0.0.1").find("no host:port"), std::string::npos);
  EXPECT_NE(Error("127.0.0.1:1,127.0.0.1:70000").find("between 1 and 65535"), std::string::npos);
  EXPECT_NE(Error("127.0.0.1:1,127.0.0.1:0").find("between 1 and 65535"), std::string::npos);
  EXPECT_NE(Error("127.0.0.1:1,127.0.0.1:5x").find("between 1 and 65535"), std::string::npos);
  EXPECT_NE(Error("127.0.0.1:1,[::1:5").find("[address]:port"), std::string::npos);
  EXPECT_NE(Error("127.0.0.1:1,no-such-server.invalid:5").find("cannot resolve"),
            std::string::npos);
  EXPECT_NE(Error("127.0.0.1:1,[::1]:2").find("mix IPv4 and IPv6"), std::string::npos);
}

TEST(ServerChannel, RefusesWhatServerTargetRefuses) {
  auto ch = ServerChannel("127.0.0.1:1,", grpc::InsecureChannelCredentials());
  EXPECT_EQ(ch.status().code(), common::StatusCode::kInvalidArgument);
  auto ok = ServerChannel("127.0.0.1:1,127.0.0.1:2", grpc::InsecureChannelCredentials());
  EXPECT_TRUE(ok.ok()) << ok.status().ToString();
}

}  // namespace
}  // namespace navmark::client::cache
