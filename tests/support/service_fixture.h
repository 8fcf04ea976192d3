// A running navmark-server (in process, on a loopback port) over a scratch PostGIS database
// holding the landmarks of a synthetic orthoimage, with one token per role.
#pragma once

#include <grpcpp/channel.h>
#include <grpcpp/client_context.h>
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "common/tiles.h"
#include "server/service/server_builder.h"
#include "support/postgis_env.h"
#include "support/raster_fixtures.h"

namespace navmark::testing {

inline constexpr const char* kPlannerToken = "planner-token-0001";
inline constexpr const char* kAircraftToken = "aircraft-token-001";
inline constexpr const char* kOperatorToken = "operator-token-001";

class ServiceFixture : public ::testing::Test {
 protected:
  void SetUp() override;
  void TearDown() override { StopServer(); }
  // (Re)starts the server on the same database; the port may change.
  void StartServer();
  void StopServer() { server_.reset(); }
  std::shared_ptr<grpc::Channel> NewChannel() const;
  std::unique_ptr<grpc::ClientContext> Ctx(const char* token) const;
  // A query of the busiest tile's BRISK landmarks.
  v1::TileQuery Query(uint32_t k) const;
  // The bounding box of the (first) reference source.
  common::LonLatBox Footprint();
  // The database that every test's db_ copies (made on first use).
  static const std::string& IngestedTemplate();

  std::string tls_cert_, tls_key_;  // set before StartServer() for a TLS server
  int pool_size_ = 2;               // database connections of the server
  int max_message_bytes_ = 64 << 20;
  std::vector<std::string> db_replicas_;  // hot standbys the server reads tiles from
  int replica_sample_ms_ = 50;
  TempDir dir_;
  // A copy of the landmarks of one synthetic orthoimage, ingested once per test binary.
  ScratchDatabase db_{CopyOf{IngestedTemplate()}};
  common::TileId tile_;  // the base tile holding the most landmarks
  std::unique_ptr<server::service::NavmarkServer> server_;
  std::shared_ptr<grpc::Channel> channel_;
};

}  // namespace navmark::testing
