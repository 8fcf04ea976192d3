// navmark coverage: where an aircraft would be blind, from the server's tile surveys (planner).
#include <grpcpp/create_channel.h>

#include <cmath>
#include <cstdio>

#include "cli/commands.h"
#include "cli/link.h"
#include "cli/region_flags.h"
#include "client/cache/preload.h"
#include "client/match/scale_filter.h"
#include "common/camera_footprint.h"
#include "common/descriptor_kind.h"
#include "common/progress.h"
#include "flight/camera_file.h"
#include "plan/coverage.h"
#include "plan/coverage_map.h"

namespace navmark::cli {
namespace {

struct CoverageFlags {
  RegionFlags region;
  std::string server = "127.0.0.1:50051", token_file, tls_ca, kind = "brisk";
  std::string camera_file, image_size, out = "coverage.gpkg", png, background;
  double focal_px = 0, agl_m = 0, min_keypoint_px = 12, min_scale = -1, max_scale = -1;
  double spacing_m = 0;
  int k = 10000, min_navrank = 0, png_size = 1400;
  int64_t usable = 50;
};

common::StatusOr<common::PinholeIntrinsics> CameraOf(const CoverageFlags& f) {
  if (!f.camera_file.empty()) {
    if (!f.image_size.empty() || f.focal_px > 0)
      return common::InvalidArgument("give --camera FILE or --image-size and --focal, not both");
    NAVMARK_ASSIGN_OR_RETURN(const flight::CameraFile c, flight::ReadCameraFile(f.camera_file));
    return c.camera;
  }
  if (f.image_size.empty() || !(f.focal_px > 0)) {
    return common::InvalidArgument(
        "say which camera: --camera FILE (navmark calibrate's), or --image-size W,H and --focal "
        "PX");
  }
  NAVMARK_ASSIGN_OR_RETURN(const auto wh, ParseNumbers(f.image_size, 2, "--image-size"));
  const auto k = common::PinholeIntrinsics::Centred(static_cast<int>(wh[0]),
                                                    static_cast<int>(wh[1]), f.focal_px);
  NAVMARK_RETURN_IF_ERROR(k.Validate());
  return k;
}

// The server's survey of the region: per tile its landmarks and NavRank histogram, into
// layers->tiles; counts the empty tiles, those below --usable, and the landmarks.
struct SurveyCounts {
  int64_t empty = 0, below = 0, landmarks = 0;
};

common::StatusOr<SurveyCounts> Survey(const CoverageFlags& f, const v1::StreamRegionRequest& req,
                                      plan::CoverageLayers* layers) {
  auto token = ReadToken(f.token_file);
  if (!token.ok()) return token.status();
  auto creds = ChannelCredentials(f.tls_ca);
  if (!creds.ok()) return creds.status();
  auto channel = ServerChannel(f.server, *creds);
  if (!channel.ok()) return channel.status();
  common::LazyProgressBar bar("survey");
  client::cache::StreamPreloadOptions opt;
  opt.progress = bar.Callback();
  auto rep = client::cache::SurveyRegion(*channel, *token, nullptr, req, opt);
  bar.Finish();
  if (!rep.error.empty()) {
    std::string hint;
    if (rep.error.find("ermission") != std::string::npos)
      hint = " (coverage needs a planner, aircraft or operator token)";
    return Failure(rep.error + hint);
  }
  if (rep.tiles.empty())
    return Failure("the region holds no tiles at zoom " + std::to_string(f.region.zoom));
  SurveyCounts n;
  for (const auto& t : rep.tiles) {
    plan::TileCoverage c;
    c.tile = {static_cast<int>(t.tile().z()), t.tile().x(), t.tile().y()};
    c.landmarks = t.landmarks();
    for (int i = 0; i < t.navrank_histogram_size() && i < 8; ++i)
      c.navrank_histogram[static_cast<size_t>(i)] = t.navrank_histogram(i);
    c.usable = c.landmarks >= f.usable;
    n.empty += c.landmarks == 0;
    n.below += !c.usable;
    n.landmarks += c.landmarks;
    layers->tiles.push_back(c);
  }
  return n;
}

// What the survey says, and the corridor's blind stretches.
void PrintCoverage(const CoverageFlags& f, const common::PinholeIntrinsics& camera,
                   const common::Footprint& fp, double lo, double hi,
                   const plan::CoverageLayers& layers, const SurveyCounts& n) {
  std::printf(
      "coverage of %zu tiles at zoom %d for a %dx%d camera (f %.0f px) at %.0f m above "
      "ground\n",
      layers.tiles.size(), f.region.zoom, camera.width, camera.height,
      std::sqrt(camera.fx * camera.fy), f.agl_m);
  std::printf(
      "  footprint %.0f x %.0f m, GSD %.2f m; %s landmarks in the scale window "
      "%.1f-%.1f m\n",
      fp.width_m, fp.height_m, fp.gsd_m, f.kind.c_str(), lo, hi);
  std::printf("  tiles     : %s landmarks in all; %lld below %lld usable (%lld of them empty)\n",
              Thousands(n.landmarks).c_str(), static_cast<long long>(n.below),
              static_cast<long long>(f.usable), static_cast<long long>(n.empty));
  if (!layers.footprints.empty()) {
    int64_t blind = 0;
    double longest = 0, run_start = -1;
    for (const auto& x : layers.footprints) {
      blind += x.blind;
      if (x.blind && run_start < 0) run_start = x.along_m;
      if (run_start >= 0) longest = std::max(longest, x.along_m - run_start + fp.height_m);
      if (!x.blind) run_start = -1;
    }
    std::printf(
        "  corridor  : %zu footprints over %.1f km, %lld blind (under %lld landmarks); "
        "longest blind stretch %.1f km\n",
        layers.footprints.size(), layers.footprints.back().along_m / 1000,
        static_cast<long long>(blind), static_cast<long long>(f.usable),
        blind ? longest / 1000 : 0.0);
  }
}

common::Status Coverage(const CoverageFlags& f) {
  auto camera = CameraOf(f);
  if (!camera.ok()) return camera.status();
  if (!(f.agl_m > 0)) return Failure("--agl (height above ground, m) must be positive");
  auto fp = common::NadirFootprint(*camera, f.agl_m);
  if (!fp.ok()) return fp.status();
  // The scale window the aircraft would track with (eq. 56), unless given.
  auto window = client::match::ResolvableLandmarkScales(*camera, f.agl_m, f.min_keypoint_px);
  if (!window.ok()) return window.status();
  const double lo = f.min_scale >= 0 ? f.min_scale : window->min_m;
  const double hi = f.max_scale >= 0 ? f.max_scale : window->max_m;
  auto kind = common::ParseDescriptorKind(f.kind);
  if (!kind.ok()) return kind.status();
  v1::TileQuery q;
  q.set_kind(static_cast<v1::DescriptorKind>(*kind));
  q.set_k(static_cast<uint32_t>(f.k));
  q.set_min_scale_m(static_cast<float>(lo));
  q.set_max_scale_m(static_cast<float>(hi));
  q.set_min_navrank(static_cast<uint32_t>(f.min_navrank));
  auto req = RegionRequestFrom(f.region, q);
  if (!req.ok()) return req.status();
  plan::CoverageLayers layers;
  layers.usable_count = f.usable;
  if (req->has_corridor()) {
    for (const auto& p : req->corridor().line()) layers.corridor.emplace_back(p.lon(), p.lat());
    // The image's top points along the track: its height is the along-track extent.
    auto fps = plan::FootprintsAlong(layers.corridor, fp->width_m, fp->height_m,
                                     f.spacing_m > 0 ? f.spacing_m : fp->height_m);
    if (!fps.ok()) return fps.status();
    layers.footprints = std::move(*fps);
  }
  NAVMARK_ASSIGN_OR_RETURN(const SurveyCounts counts, Survey(f, *req, &layers));
  if (auto s = plan::EstimateFootprintLandmarks(layers.tiles, f.usable, &layers.footprints);
      !s.ok()) {
    return s;
  }
  PrintCoverage(f, *camera, *fp, lo, hi, layers, counts);
  if (auto s = plan::WriteCoverageVector(f.out, layers); !s.ok()) return s;
  std::printf("  wrote %s", f.out.c_str());
  if (!f.png.empty()) {
    if (auto s = plan::RenderCoveragePng(f.png, layers, f.background, f.png_size); !s.ok())
      return s;
    std::printf(" and %s", f.png.c_str());
  }
  std::printf("\n");
  return common::OkStatus();
}

}  // namespace

void RegisterCoverage(CLI::App& app, GlobalFlags&, Action& action) {
  static CoverageFlags f;
  CLI::App* cmd = app.add_subcommand(
      "coverage", "where an aircraft would be blind: usable landmarks per tile and per footprint");
  cmd->footer(
      "Asks navmark-server (TileService.SurveyRegion; a planner token is enough) how many\n"
      "landmarks each tile of the region holds within the camera's absolute-scale window\n"
      "(eq. 56, as `locate` tracks), by NavRank; along a corridor, it lays nadir footprints\n"
      "(eq. 55) every --spacing metres and estimates each one's landmarks from the tiles it\n"
      "covers. Tiles and footprints under --usable are flagged. Writes GIS layers (--out:\n"
      ".gpkg with layers tiles, footprints, corridor; or .geojson) and a PNG map (--png),\n"
      "optionally over an orthoimage (--background).\n\n"
      "Example:\n"
      "  navmark coverage --token-file planner.token --corridor \"-97.70 47.37, -97.62 47.40\"\n"
      "      --image-size 640,480 --focal 800 --agl 1500 --out cov.gpkg --png cov.png\n"
      "      --background ortho.tif");
  cmd->add_option("--server", f.server, kServerHelp)->capture_default_str();
  cmd->add_option("--token-file", f.token_file, "file holding a planner (or other) token")
      ->required();
  cmd->add_option("--tls-ca", f.tls_ca, "PEM of the CA that signed the server's certificate (TLS)");
  AddRegionFlags(cmd, f.region);
  cmd->add_option("--camera", f.camera_file, "camera file (navmark calibrate's --out)");
  cmd->add_option("--image-size", f.image_size, "image width,height in pixels");
  cmd->add_option("--focal", f.focal_px, "focal length in pixels");
  cmd->add_option("--agl", f.agl_m, "height above ground (m)")->required();
  cmd->add_option("--kind", f.kind, "descriptor kind")->capture_default_str();
  cmd->add_option("-k", f.k, "landmarks per tile, as preloaded")->capture_default_str();
  cmd->add_option("--min-navrank", f.min_navrank, "NavRank floor")->capture_default_str();
  cmd->add_option("--min-keypoint-px", f.min_keypoint_px,
                  "the detector's smallest keypoint (px), for the scale window")
      ->capture_default_str();
  cmd->add_option("--min-scale", f.min_scale, "scale window, metres (default: the camera's)");
  cmd->add_option("--max-scale", f.max_scale, "scale window, metres (default: the camera's)");
  cmd->add_option("--usable", f.usable,
                  "landmarks a tile or footprint needs to count as seeing (default 50)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--spacing", f.spacing_m,
                  "metres between footprints along a corridor (default: the footprint's length)");
  cmd->add_option("--out", f.out, "GIS output: .gpkg or .geojson")->capture_default_str();
  cmd->add_option("--png", f.png, "PNG map");
  cmd->add_option("--background", f.background, "raster to draw the PNG over (any GDAL format)");
  cmd->add_option("--png-size", f.png_size, "the PNG's longer side, pixels")
      ->check(CLI::Range(64, 8192))
      ->capture_default_str();
  cmd->callback([&] { action = [&] { return Report(Coverage(f)); }; });
}

}  // namespace navmark::cli
