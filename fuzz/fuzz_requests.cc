// Every RPC's request as a client could send it: the first byte picks the message
// (GetTileRequest, StreamRegionRequest, UploadBatchRequest, ListCorrectionsRequest,
// ApplyCorrectionRequest, UndoCorrectionRequest, RecomputeNavRankRequest), the rest
// is parsed as it, as gRPC would, and handed to the server's checks (request_checks.h), which
// run before the store is asked anything. What a check lets through must be what the store can
// take: a valid tile, a bounded region at its zoom, plausible counts.
#include <google/protobuf/stubs/logging.h>

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "fuzz/fuzz_support.h"
#include "server/service/request_checks.h"

namespace {
using namespace navmark;
using server::service::ServiceConfig;

std::string Seed(char kind, const google::protobuf::Message& m) {
  return std::string(1, kind) + m.SerializeAsString();
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // Protobuf logs every string field of invalid UTF-8 it refuses: most inputs, and a log of
  // gigabytes over a long run. The refusal itself is what the target checks.
  google::protobuf::SetLogHandler(nullptr);
  v1::GetTileRequest get;
  get.mutable_tile()->set_z(15), get.mutable_tile()->set_x(7712), get.mutable_tile()->set_y(11400);
  get.mutable_query()->set_kind(v1::DESCRIPTOR_KIND_BRISK);
  get.mutable_query()->set_k(1000);
  get.mutable_query()->set_max_scale_m(40);
  v1::StreamRegionRequest box;
  box.set_zoom(15);
  box.mutable_bbox()->set_west(-97.7), box.mutable_bbox()->set_south(47.3);
  box.mutable_bbox()->set_east(-97.5), box.mutable_bbox()->set_north(47.4);
  *box.mutable_query() = get.query();
  v1::StreamRegionRequest corridor = box;
  corridor.mutable_corridor()->set_width_m(2000);
  for (auto [lon, lat] : {std::pair{-97.7, 47.38}, {-97.5, 47.4}, {-97.45, 47.5}}) {
    auto* p = corridor.mutable_corridor()->add_line();
    p->set_lon(lon), p->set_lat(lat);
  }
  v1::StreamRegionRequest polygon = box;
  for (auto [lon, lat] : {std::pair{-97.7, 47.3}, {-97.5, 47.3}, {-97.6, 47.4}}) {
    auto* p = polygon.mutable_polygon()->add_ring();
    p->set_lon(lon), p->set_lat(lat);
  }
  v1::UploadBatchRequest upload;
  upload.set_flight_id("flight-7:pass.2");
  upload.set_seq(3);
  for (int i = 0; i < 4; ++i) {
    upload.mutable_counts()->add_landmark_id(1000 + i);
    upload.mutable_counts()->add_queried(5);
    upload.mutable_counts()->add_inliers(uint32_t(i));
    upload.mutable_counts()->add_outliers(1);
  }
  v1::ListCorrectionsRequest list;
  list.set_page_size(50);
  list.set_page_token("17");
  v1::ApplyCorrectionRequest correct;
  *correct.mutable_region() = box.bbox();
  correct.set_bias_north_m(2.5), correct.set_bias_east_m(-1), correct.set_bias_down_m(0.25);
  correct.set_origin("calibration flight 12");
  correct.set_source_id(2);
  v1::UndoCorrectionRequest undo;
  undo.set_id(7);
  v1::RecomputeNavRankRequest recompute;
  recompute.set_scope(v1::RecomputeNavRankRequest::SCOPE_ALL);
  fuzz::WriteSeedsIfAsked({Seed(0, get), Seed(1, box), Seed(1, corridor), Seed(1, polygon),
                           Seed(2, upload), Seed(3, list), Seed(4, correct), Seed(5, undo),
                           Seed(6, recompute)});
  return 0;
}

// A server that streams at most 64 tiles per region: the planning code is the same at any
// bound, and small plans keep a region input as cheap as the others (about 10^4 runs a second
// instead of 10^2), so the fuzzer explores rather than lists tiles.
namespace {
ServiceConfig SmallRegions() {
  ServiceConfig c;
  c.max_region_tiles = 64;
  return c;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static const ServiceConfig config = SmallRegions();
  const void* body = data + 1;
  const int n = static_cast<int>(size - 1);
  switch (data[0] % 7) {
    case 0: {
      v1::GetTileRequest req;
      if (!req.ParseFromArray(body, n)) return 0;
      auto r = server::service::CheckTileRequest(req, config);
      if (r.ok()) {
        fuzz::Check(common::ValidateTile(r->tile).ok(), "a GetTile let through an invalid tile");
        fuzz::Check(r->filter.limit >= 1 && r->filter.limit <= config.max_k,
                    "a GetTile let through a k outside 1..max_k");
        fuzz::Check(r->filter.Validate().ok(), "a GetTile let through an invalid filter");
      }
      break;
    }
    case 1: {
      v1::StreamRegionRequest req;
      if (!req.ParseFromArray(body, n)) return 0;
      auto plan = server::service::PlanRegionShape(req, config, [] { return false; });
      if (plan.ok()) {
        // The bounds of request_checks.cc: a box as streamed, a polygon's candidates 4x, a
        // corridor's examined tiles 20x.
        const uint64_t bound = req.has_bbox()      ? config.max_region_tiles
                               : req.has_polygon() ? 4ull * config.max_region_tiles
                                                   : 20ull * config.max_region_tiles;
        fuzz::Check(plan->tiles.size() <= bound, "a region plan exceeds its bound");
        fuzz::Check(plan->polygon_wkt.empty() == !req.has_polygon(),
                    "a polygon's plan without its WKT, or another's with one");
        for (const auto& t : plan->tiles) {
          fuzz::Check(t.z == static_cast<int>(req.zoom()), "a planned tile at another zoom");
          fuzz::Check(common::ValidateTile(t).ok(), "a planned tile that does not exist");
        }
      }
      break;
    }
    case 2: {
      v1::UploadBatchRequest req;
      if (!req.ParseFromArray(body, n)) return 0;
      auto sum = server::service::CheckUploadBatch(req, config);
      if (sum.ok()) {
        const auto& c = req.counts();
        fuzz::Check(sum->size() == 64, "a batch checksum that is not SHA-256 hex");
        fuzz::Check(c.landmark_id_size() > 0, "an empty batch let through");
        for (int i = 0; i < c.landmark_id_size(); ++i)
          fuzz::Check(
              uint64_t(c.inliers(i)) + c.outliers(i) <= c.queried(i) && c.queried(i) <= 864000,
              "implausible counts let through");
      }
      break;
    }
    case 3: {
      v1::ListCorrectionsRequest req;
      if (!req.ParseFromArray(body, n)) return 0;
      auto page = server::service::CheckListCorrections(req);
      if (page.ok())
        fuzz::Check(page->size >= 1 && page->size <= 1000 && page->after >= 0,
                    "a corrections page out of range");
      break;
    }
    case 4: {
      v1::ApplyCorrectionRequest req;
      if (!req.ParseFromArray(body, n)) return 0;
      auto spec = server::service::CheckApplyCorrection(req);
      if (spec.ok()) {
        fuzz::Check(spec->region.has_value() || spec->source_id > 0,
                    "a correction of the whole store let through");
        if (spec->region) {
          const auto& b = *spec->region;
          fuzz::Check(b.min_lon < b.max_lon && b.min_lat < b.max_lat && b.min_lon >= -180 &&
                          b.max_lon <= 180 && b.min_lat >= -90 && b.max_lat <= 90,
                      "a correction's region off the globe let through");
        }
        fuzz::Check(spec->source_id >= 0, "a negative source id let through");
        fuzz::Check(spec->bias_ned.allFinite() && spec->bias_ned.norm() <= 10000 &&
                        !spec->bias_ned.isZero(),
                    "a bias that is not finite, over 10 km or zero let through");
        for (int i = 0; i < 3; ++i)
          fuzz::Check(spec->bias_ned[i] == 0 || std::abs(spec->bias_ned[i]) >= 1e-9,
                      "a sub-nanometre (or subnormal) bias component let through");
        fuzz::Check(!spec->origin.empty() && spec->origin.size() <= 1000,
                    "a correction without an origin, or with one over 1000 bytes");
      }
      break;
    }
    case 5: {
      v1::UndoCorrectionRequest req;
      if (!req.ParseFromArray(body, n)) return 0;
      auto id = server::service::CheckUndoCorrection(req);
      if (id.ok()) fuzz::Check(*id >= 1 && uint32_t(*id) == req.id(), "an undo id changed");
      break;
    }
    case 6: {
      v1::RecomputeNavRankRequest req;
      if (!req.ParseFromArray(body, n)) return 0;
      auto all = server::service::CheckRecomputeNavRank(req);
      fuzz::Check(all.ok() == v1::RecomputeNavRankRequest::Scope_IsValid(req.scope()),
                  "a known scope refused, or an unknown one let through");
      if (all.ok())
        fuzz::Check(*all == (req.scope() == v1::RecomputeNavRankRequest::SCOPE_ALL),
                    "a scope read as another");
      break;
    }
  }
  return 0;
}
