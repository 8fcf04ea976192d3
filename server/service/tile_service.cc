#include "server/service/tile_service.h"

#include <cmath>
#include <limits>

#include "common/tiles.h"
#include "server/service/grpc_status.h"
#include "server/store/checksum.h"

namespace navmark::server::service {
namespace {

common::StatusOr<store::LandmarkFilter> FilterFrom(const v1::TileQuery& q, const ServiceConfig& c) {
  store::LandmarkFilter f;
  if (q.kind() == v1::DESCRIPTOR_KIND_UNSPECIFIED) {
    return common::InvalidArgument(
        "query.kind is required: one of DESCRIPTOR_KIND_BRISK, _ORB, "
        "_AKAZE, _SIFT");
  }
  auto kind = common::DescriptorKindFromId(q.kind());
  if (!kind.ok()) return kind.status();
  f.kind = *kind;
  if (q.k() == 0) return common::InvalidArgument("query.k must be at least 1");
  if (q.k() > c.max_k) {
    return common::Status(common::StatusCode::kResourceExhausted,
                          "query.k = " + std::to_string(q.k()) +
                              " is over this server's limit of " + std::to_string(c.max_k) +
                              " landmarks per tile: ask for fewer, or for finer tiles");
  }
  f.limit = q.k();
  if (!std::isfinite(q.max_scale_m()) || !std::isfinite(q.min_scale_m())) {
    return common::InvalidArgument(
        "query scale window must be finite numbers (got NaN or infinity)");
  }
  f.min_scale_m = q.min_scale_m();
  f.max_scale_m = q.max_scale_m() > 0 ? q.max_scale_m() : std::numeric_limits<double>::infinity();
  if (q.min_navrank() > 255) return common::InvalidArgument("query.min_navrank must be 0-255");
  f.min_navrank = static_cast<int>(q.min_navrank());
  NAVMARK_RETURN_IF_ERROR(f.Validate());
  return f;
}

}  // namespace

grpc::Status TileServiceImpl::GetTile(grpc::ServerContext* ctx, const v1::GetTileRequest* req,
                                      v1::GetTileResponse* resp) {
  auto who = tokens_.Authorize(*ctx, {Role::kPlanner, Role::kAircraft}, "GetTile");
  if (!who.ok()) return ToGrpc(who.status());
  return ToGrpc(Fetch(*req, resp));
}

common::Status TileServiceImpl::Fetch(const v1::GetTileRequest& req, v1::GetTileResponse* resp) {
  if (!req.has_tile()) return common::InvalidArgument("tile is required");
  const common::TileId tile{static_cast<int>(req.tile().z()), req.tile().x(), req.tile().y()};
  if (req.tile().z() > static_cast<uint32_t>(common::kMaxTileZoom)) {
    return common::InvalidArgument("tile zoom " + std::to_string(req.tile().z()) +
                                   " is out of range [0, 30]");
  }
  NAVMARK_RETURN_IF_ERROR(common::ValidateTile(tile));
  NAVMARK_ASSIGN_OR_RETURN(const auto filter, FilterFrom(req.query(), config_));
  NAVMARK_ASSIGN_OR_RETURN(auto lease, pool_.Acquire());
  store::Transaction tx(lease.conn());
  // One snapshot for the version and the landmarks, so the etag describes what is sent.
  NAVMARK_RETURN_IF_ERROR(tx.Begin("ISOLATION LEVEL REPEATABLE READ READ ONLY"));
  const int base = lease.store().base_zoom();
  const common::TileId at_base = tile.z >= base ? common::ParentTile(tile, base) : tile;
  const auto range = common::DescendantRange(at_base, std::max(base, at_base.z));
  NAVMARK_ASSIGN_OR_RETURN(
      auto v, lease.conn().Query("SELECT coalesce(sum(version), 0), count(*) FROM tile_versions "
                                 "WHERE base_tile >= $1 AND base_tile < $2",
                                 {std::to_string(range.first), std::to_string(range.end)}));
  const std::string key = common::ToString(tile) + "|" + req.query().SerializeAsString() + "|" +
                          std::string(v.Text(0, 0)) + "|" + std::string(v.Text(0, 1));
  const std::string etag = "\"" + store::Sha256Hex(key).substr(0, 24) + "\"";
  *resp->mutable_tile() = req.tile();
  resp->set_etag(etag);
  if (!req.if_none_match().empty() && req.if_none_match() == etag) {
    resp->set_not_modified(true);
    return tx.Commit();
  }
  NAVMARK_ASSIGN_OR_RETURN(auto set, lease.store().BestInTile(tile, filter));
  NAVMARK_RETURN_IF_ERROR(tx.Commit());
  auto* c = resp->mutable_landmarks();
  c->mutable_id()->Assign(set.id.begin(), set.id.end());
  c->mutable_lat_deg()->Assign(set.lat_deg.begin(), set.lat_deg.end());
  c->mutable_lon_deg()->Assign(set.lon_deg.begin(), set.lon_deg.end());
  c->mutable_height_m()->Assign(set.height_m.begin(), set.height_m.end());
  c->mutable_abs_scale_m()->Assign(set.abs_scale_m.begin(), set.abs_scale_m.end());
  c->mutable_orientation_deg()->Assign(set.orientation_deg.begin(), set.orientation_deg.end());
  c->mutable_response()->Assign(set.response.begin(), set.response.end());
  c->set_navrank(std::string(set.navrank.begin(), set.navrank.end()));
  c->mutable_sigma_h_m()->Assign(set.sigma_h_m.begin(), set.sigma_h_m.end());
  c->mutable_sigma_v_m()->Assign(set.sigma_v_m.begin(), set.sigma_v_m.end());
  c->set_descriptor_bytes(static_cast<uint32_t>(set.descriptor_bytes));
  c->set_descriptors(std::string(set.descriptors.begin(), set.descriptors.end()));
  return common::OkStatus();
}

}  // namespace navmark::server::service
