// The region flags of the commands that ask the server about a region (preload, coverage):
// a box, a corridor or a polygon, at one tile zoom, and the request they make.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "common/region.h"
#include "common/status.h"
#include "navmark/v1/tiles.pb.h"

namespace navmark::cli {

struct RegionFlags {
  std::string bbox, corridor, polygon;
  double width_m = 2000;
  int zoom = 15;
};

// --bbox, --corridor, --polygon (one of them), --width, --zoom.
void AddRegionFlags(CLI::App* cmd, RegionFlags& f);

// "lon lat, lon lat, ..." -> points; `what` names the flag in errors.
common::StatusOr<std::vector<common::LonLat>> ParseLonLatList(const std::string& text,
                                                              const std::string& what);
// "a,b,c" -> exactly `count` numbers (any count when 0).
common::StatusOr<std::vector<double>> ParseNumbers(const std::string& text, size_t count,
                                                   const std::string& what);

// The region request for `query`; refuses none or several regions.
common::StatusOr<v1::StreamRegionRequest> RegionRequestFrom(const RegionFlags& f,
                                                            const v1::TileQuery& query);

}  // namespace navmark::cli
