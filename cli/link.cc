#include "cli/link.h"

#include <fstream>
#include <sstream>

#include "client/cache/server_channel.h"

namespace navmark::cli {

common::StatusOr<std::string> ReadToken(const std::string& token_file) {
  std::ifstream tf(token_file);
  std::string token;
  if (!(tf >> token))
    return common::InvalidArgument("cannot read a token from '" + token_file + "'");
  return token;
}

common::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> ChannelCredentials(
    const std::string& tls_ca) {
  if (tls_ca.empty()) return grpc::InsecureChannelCredentials();
  std::ifstream in(tls_ca);
  if (!in) return common::InvalidArgument("cannot read the CA certificate '" + tls_ca + "'");
  std::stringstream pem;
  pem << in.rdbuf();
  grpc::SslCredentialsOptions o;
  o.pem_root_certs = pem.str();
  return grpc::SslCredentials(o);
}

common::StatusOr<std::shared_ptr<grpc::Channel>> ServerChannel(
    const std::string& servers, const std::shared_ptr<grpc::ChannelCredentials>& creds,
    grpc::ChannelArguments args) {
  auto ch = client::cache::ServerChannel(servers, creds, std::move(args));
  if (!ch.ok()) return common::InvalidArgument("--server: " + std::string(ch.status().message()));
  return ch;
}

}  // namespace navmark::cli
