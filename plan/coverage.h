// What a mission planner needs to see before a flight: per tile, how many landmarks a camera
// at a height would use (those in its absolute-scale window, eq. 56), and along a corridor
// the image footprints (eq. 55) with how many landmarks each would load, so that the legs
// where the aircraft would be blind stand out. Inputs are the server's tile surveys
// (TileService.SurveyRegion); nothing here reads the store.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "common/region.h"
#include "common/status.h"
#include "common/tiles.h"

namespace navmark::plan {

using common::LonLat;

// One tile of the region: the landmarks the camera's query would load, by NavRank (8 bins
// of 32, 0-31 first).
struct TileCoverage {
  common::TileId tile;
  int64_t landmarks = 0;
  std::array<int64_t, 8> navrank_histogram{};
  bool usable = false;  // landmarks >= the usable count
};

// One image footprint along a corridor: a nadir image whose top points along the track.
struct FootprintCoverage {
  int index = 0;
  double along_m = 0;             // distance from the corridor's start
  LonLat centre;                  // lon, lat in degrees
  std::array<LonLat, 4> corners;  // ring, counter-clockwise seen from above
  double landmarks = 0;           // estimated: each tile's count times the share of its area
  bool blind = false;             // landmarks below the usable count
};

// Footprints of `width_m` across by `length_m` along the track, centred on the polyline every
// `spacing_m` from its start (the last one at its end). Distances on the local tangent plane of
// each segment's start, exact enough for footprints of a few kilometres.
common::StatusOr<std::vector<FootprintCoverage>> FootprintsAlong(const std::vector<LonLat>& line,
                                                                 double width_m, double length_m,
                                                                 double spacing_m);

// Fills each footprint's landmark estimate and blind flag from the tiles' counts, assuming
// landmarks spread evenly within a tile (a tile's landmarks times the share of the tile's area
// that the footprint covers). Areas are computed by GDAL/OGR (GEOS).
common::Status EstimateFootprintLandmarks(const std::vector<TileCoverage>& tiles,
                                          int64_t usable_count,
                                          std::vector<FootprintCoverage>* footprints);

}  // namespace navmark::plan
