// Internal to plan/: a (lon, lat) ring as an OGR polygon, for areas and GIS output.
#pragma once

#include <ogr_geometry.h>

#include <vector>

#include "common/region.h"

namespace navmark::plan {

// The ring closed (its first point repeated) if it is not.
inline OGRPolygon OgrPolygon(const std::vector<common::LonLat>& pts) {
  OGRLinearRing ring;
  for (const auto& p : pts) ring.addPoint(p.first, p.second);
  ring.closeRings();
  OGRPolygon poly;
  poly.addRing(&ring);
  return poly;
}

}  // namespace navmark::plan
