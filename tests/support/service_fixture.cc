#include "support/service_fixture.h"

#include <grpcpp/create_channel.h>

#include "server/ingest/ingest.h"

namespace navmark::testing {

const std::string& ServiceFixture::IngestedTemplate() {
  // The orthoimage stays for the binary's lifetime: its source record names it.
  static const TempDir image_dir;
  return FilledTemplate("ingested", [](server::store::Connection& conn) {
    GeoTiffSpec s;
    s.geotransform = {600000, 2, 0, 5250000, 0, -2};
    const std::string image = image_dir.Path("ortho.tif");
    ASSERT_TRUE(WriteGeoTiff(image, MakeTexture(1200, 900, 5), s));
    server::ingest::IngestOptions o;
    o.raster = image;
    o.terrain_height_m = 400;
    auto rep = server::ingest::Ingest(conn, o);
    ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  });
}

void ServiceFixture::SetUp() {
  auto busiest = db_.conn().Query(
      "SELECT base_tile FROM landmarks GROUP BY 1 ORDER BY count(*) DESC, 1 LIMIT 1");
  ASSERT_TRUE(busiest.ok());
  tile_ = *common::UnpackTileId(static_cast<uint64_t>(busiest->Int(0, 0)));
  StartServer();
}

void ServiceFixture::StartServer() {
  using server::service::Role;
  server::service::ServerOptions so;
  so.listen = "127.0.0.1:0";
  so.db = db_.conninfo();
  so.db_replicas = db_replicas_;
  so.replica_sample_ms = replica_sample_ms_;
  so.pool_size = pool_size_;
  so.max_message_bytes = max_message_bytes_;
  so.tls_cert = tls_cert_;
  so.tls_key = tls_key_;
  so.tokens.Add(kPlannerToken, Role::kPlanner, "planner");
  so.tokens.Add(kAircraftToken, Role::kAircraft, "aircraft-7");
  so.tokens.Add(kOperatorToken, Role::kOperator, "operator");
  auto srv = server::service::NavmarkServer::Start(std::move(so));
  ASSERT_TRUE(srv.ok()) << srv.status().ToString();
  server_ = std::move(*srv);
  if (tls_cert_.empty()) channel_ = NewChannel();
}

std::shared_ptr<grpc::Channel> ServiceFixture::NewChannel() const {
  return grpc::CreateChannel("127.0.0.1:" + std::to_string(server_->port()),
                             grpc::InsecureChannelCredentials());
}

std::unique_ptr<grpc::ClientContext> ServiceFixture::Ctx(const char* token) const {
  auto c = std::make_unique<grpc::ClientContext>();
  if (token) c->AddMetadata("authorization", std::string("Bearer ") + token);
  c->set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  return c;
}

common::LonLatBox ServiceFixture::Footprint() {
  auto r = db_.conn().Query(
      "SELECT ST_XMin(footprint), ST_YMin(footprint), ST_XMax(footprint), "
      "ST_YMax(footprint) FROM reference_sources ORDER BY id LIMIT 1");
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  if (!r.ok() || r->rows() != 1) return {};
  return {r->Double(0, 0), r->Double(0, 1), r->Double(0, 2), r->Double(0, 3)};
}

v1::TileQuery ServiceFixture::Query(uint32_t k) const {
  v1::TileQuery q;
  q.set_kind(v1::DESCRIPTOR_KIND_BRISK);
  q.set_k(k);
  return q;
}

}  // namespace navmark::testing
