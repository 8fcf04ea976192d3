// navmark world --source A.tif [--source B.tif ...] --out world.tif
#include <cstdio>
#include <memory>

#include "cli/commands.h"
#include "common/progress.h"
#include "sim/world.h"

namespace navmark::cli {

void RegisterWorld(CLI::App& app, GlobalFlags&, Action& action) {
  static sim::WorldOptions o;
  static std::string center;
  static bool quiet = false;
  CLI::App* cmd =
      app.add_subcommand("world", "build a large georeferenced test world from real texture");
  cmd->footer(
      "Wide-area search needs thousands of km^2 of ground; real test imagery covers a few.\n"
      "This composes a large north-up UTM GeoTIFF (one grey band) from the texture of the\n"
      "--source rasters:\n"
      "  * the world is a grid of overlapping patches, --patch metres apart;\n"
      "  * each patch resamples a random part of a random source at a random continuous\n"
      "    rotation, a scale of --min-scale..--max-scale times the source's own ground\n"
      "    resolution, a random mirror and a smooth random elastic warp (--warp);\n"
      "  * its bands are mixed with random weights and it gets a random gain and gamma;\n"
      "  * neighbouring patches are feathered together with a raised-cosine window.\n"
      "Every patch's parameters are continuous random draws from --seed, so no two places\n"
      "in the world share the same pixels, even where they reuse the same source ground. The\n"
      "world is flat: fly it with `navmark sim --terrain-height H` and ingest it with\n"
      "`navmark ingest --terrain-height H`. Output is written to a temporary name and\n"
      "renamed when complete.\n\n"
      "Examples:\n"
      "  navmark world --source naip_2009.tif --source naip_2012.tif --center 46.9,-99.1 \\\n"
      "      --size 40x40 --gsd 5 --out world.tif\n"
      "  navmark world --source L7_ETMs.tif --size 10x10 --gsd 10 --out small.tif");
  cmd->add_option("--source", o.sources, "georeferenced raster to take texture from (repeat)")
      ->required();
  cmd->add_option("--out", o.out, "GeoTIFF to write")->required();
  cmd->add_option("--center", center, "lat,lon of the world's centre (default: first source's)");
  static std::string size = "40x40";
  cmd->add_option("--size", size, "width x height in km")->capture_default_str();
  cmd->add_option("--gsd", o.gsd_m, "metres per pixel")->capture_default_str();
  cmd->add_option("--patch", o.patch_m, "patch spacing, m")->capture_default_str();
  cmd->add_option("--min-scale", o.min_scale, "smallest patch scale")->capture_default_str();
  cmd->add_option("--max-scale", o.max_scale, "largest patch scale")->capture_default_str();
  cmd->add_option("--warp", o.warp, "elastic warp amplitude, fraction of --patch")
      ->capture_default_str();
  cmd->add_option("--seed", o.seed, "random seed")->capture_default_str();
  cmd->add_flag("--overwrite", o.overwrite, "replace an existing output");
  cmd->add_flag("-q,--quiet", quiet, "no progress bar");
  cmd->callback([&] {
    action = Command([&]() -> common::Status {
      if (std::sscanf(size.c_str(), "%lfx%lf", &o.width_km, &o.height_km) != 2) {
        return Failure("--size must be WIDTHxHEIGHT in km, like 40x40");
      }
      if (center.empty()) {
        auto ll = sim::RasterCentreLatLon(o.sources.front());
        if (!ll.ok()) return ll.status();
        o.center_lat_deg = ll->first;
        o.center_lon_deg = ll->second;
      } else if (std::sscanf(center.c_str(), "%lf,%lf", &o.center_lat_deg, &o.center_lon_deg) !=
                 2) {
        return Failure("--center must be lat,lon in degrees");
      }
      common::LazyProgressBar bar("world", !quiet, "rows");
      auto rep = sim::MakeWorld(o, bar.Callback());
      bar.Finish();
      if (!rep.ok()) return Failure(rep.status().message() + "\nnothing was written");
      std::printf("world written to %s\n", o.out.c_str());
      std::printf("  %d x %d px at %.2f m (%.1f x %.1f km), %s, centre %.6f,%.6f\n", rep->width,
                  rep->height, o.gsd_m, rep->width * o.gsd_m / 1000, rep->height * o.gsd_m / 1000,
                  rep->crs.c_str(), o.center_lat_deg, o.center_lon_deg);
      std::printf("  %d patches from %zu source(s), seed %llu, %.1f s\n", rep->patches,
                  o.sources.size(), static_cast<unsigned long long>(o.seed), rep->seconds);
      return common::OkStatus();
    });
  });
}

}  // namespace navmark::cli
