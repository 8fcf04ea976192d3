// A large georeferenced test world for wide-area search (ch. IV searched 45 x 55 km), made from
// the texture of a few real orthoimages. The world is a grid of overlapping patches; each patch
// resamples a random part of a random source at a random continuous rotation, scale (about the
// source's own ground resolution), mirror and smooth elastic warp, mixes the source's bands with
// random weights, applies a random gain and gamma, and is feathered into its neighbours with a
// raised-cosine window. Because every patch's parameters are continuous random draws, no two
// places of the world share the same pixels, even where they reuse the same source ground.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "common/status.h"

namespace navmark::sim {

struct WorldOptions {
  std::vector<std::string> sources;  // georeferenced rasters (any CRS, any bands)
  double center_lat_deg = 0, center_lon_deg = 0;
  double width_km = 40, height_km = 40;
  double gsd_m = 5;
  double patch_m = 1200;  // patch spacing; patches reach 0.7 of it beyond their centre
  double min_scale = 0.8, max_scale = 1.25;  // relative to the source's own resolution
  double warp = 0.04;  // elastic warp amplitude, as a fraction of the patch spacing
  uint64_t seed = 1;
  std::string out;  // GeoTIFF to write
  bool overwrite = false;
};

struct WorldReport {
  int width = 0, height = 0;
  int patches = 0;
  std::string crs;
  double seconds = 0;
};

// (lat, lon) in degrees of a georeferenced raster's centre: the default world centre.
common::StatusOr<std::pair<double, double>> RasterCentreLatLon(const std::string& path);

common::StatusOr<WorldReport> MakeWorld(const WorldOptions& options,
                                        const std::function<void(int64_t, int64_t)>& progress = {});

}  // namespace navmark::sim
