// The planner's view of a coverage survey: vector layers for GIS (GeoPackage or GeoJSON,
// through GDAL/OGR, so they open in QGIS) and a PNG map with the tiles coloured by usable
// landmarks, the blind ones marked, and the corridor and its footprints drawn.
#pragma once

#include <string>
#include <vector>

#include "common/status.h"
#include "plan/coverage.h"

namespace navmark::plan {

struct CoverageLayers {
  std::vector<TileCoverage> tiles;
  std::vector<FootprintCoverage> footprints;  // empty unless a corridor was given
  std::vector<LonLat> corridor;               // the polyline, if any
  int64_t usable_count = 0;
};

// Writes `path` by its extension: `.gpkg` holds the layers tiles, footprints and corridor;
// `.geojson` (or `.json`) holds the tiles, and the footprints and corridor go to
// `<stem>.footprints.geojson` and `<stem>.corridor.geojson` beside it. Each file is written
// to a temporary name and renamed, so a failed write leaves no half-written file.
common::Status WriteCoverageVector(const std::string& path, const CoverageLayers& layers);

// Renders a PNG map (Web Mercator, north up, at most `max_side_px` on its longer side). With
// `background` (any GDAL raster, e.g. the orthoimage), the map is drawn over it.
common::Status RenderCoveragePng(const std::string& path, const CoverageLayers& layers,
                                 const std::string& background = "", int max_side_px = 1400);

}  // namespace navmark::plan
