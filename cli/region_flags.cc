#include "cli/region_flags.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace navmark::cli {
namespace {

// The whole of `item` (spaces around it allowed) as one finite number.
bool ParseDouble(const std::string& item, double* v) {
  const char* s = item.c_str();
  char* end = nullptr;
  errno = 0;
  *v = std::strtod(s, &end);
  if (end == s || errno == ERANGE) return false;
  while (*end == ' ' || *end == '\t') ++end;
  return *end == '\0' && std::isfinite(*v);
}

}  // namespace

void AddRegionFlags(CLI::App* cmd, RegionFlags& f) {
  auto* b = cmd->add_option("--bbox", f.bbox, "west,south,east,north in degrees");
  auto* c =
      cmd->add_option("--corridor", f.corridor, "polyline \"lon lat, lon lat, ...\" in degrees");
  auto* p = cmd->add_option("--polygon", f.polygon, "ring \"lon lat, lon lat, ...\" in degrees");
  b->excludes(c)->excludes(p);
  c->excludes(p);
  cmd->add_option("--width", f.width_m, "corridor width (m)")->capture_default_str();
  cmd->add_option("--zoom", f.zoom, "tile zoom")->capture_default_str();
}

common::StatusOr<std::vector<double>> ParseNumbers(const std::string& text, size_t count,
                                                   const std::string& what) {
  std::vector<double> v;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    double d;
    if (!ParseDouble(item, &d))
      return common::InvalidArgument(what + ": '" + item + "' is not a finite number");
    v.push_back(d);
  }
  if (count && v.size() != count) {
    return common::InvalidArgument(what + " needs " + std::to_string(count) +
                                   " comma-separated numbers, got " + std::to_string(v.size()));
  }
  return v;
}

common::StatusOr<std::vector<common::LonLat>> ParseLonLatList(const std::string& text,
                                                              const std::string& what) {
  std::vector<common::LonLat> out;
  std::stringstream ss(text);
  for (std::string pt; std::getline(ss, pt, ',');) {
    std::stringstream ps(pt);
    std::string lon, lat, extra;
    double x, y;
    if (!(ps >> lon >> lat) || (ps >> extra) || !ParseDouble(lon, &x) || !ParseDouble(lat, &y)) {
      return common::InvalidArgument(what + " point '" + pt + "' is not \"lon lat\" in degrees");
    }
    out.emplace_back(x, y);
  }
  return out;
}

common::StatusOr<v1::StreamRegionRequest> RegionRequestFrom(const RegionFlags& f,
                                                            const v1::TileQuery& query) {
  const int given = !f.bbox.empty() + !f.corridor.empty() + !f.polygon.empty();
  if (given != 1)
    return common::InvalidArgument("give one region: --bbox, --corridor or --polygon");
  v1::StreamRegionRequest req;
  req.set_zoom(static_cast<uint32_t>(f.zoom));
  if (!f.bbox.empty()) {
    NAVMARK_ASSIGN_OR_RETURN(const auto v, ParseNumbers(f.bbox, 4, "--bbox"));
    auto* bb = req.mutable_bbox();
    bb->set_west(v[0]), bb->set_south(v[1]), bb->set_east(v[2]), bb->set_north(v[3]);
  } else if (!f.corridor.empty()) {
    NAVMARK_ASSIGN_OR_RETURN(const auto pts, ParseLonLatList(f.corridor, "--corridor"));
    for (const auto& [lon, lat] : pts) {
      auto* p = req.mutable_corridor()->add_line();
      p->set_lon(lon), p->set_lat(lat);
    }
    req.mutable_corridor()->set_width_m(f.width_m);
  } else {
    NAVMARK_ASSIGN_OR_RETURN(const auto pts, ParseLonLatList(f.polygon, "--polygon"));
    for (const auto& [lon, lat] : pts) {
      auto* p = req.mutable_polygon()->add_ring();
      p->set_lon(lon), p->set_lat(lat);
    }
  }
  *req.mutable_query() = query;
  return req;
}

}  // namespace navmark::cli
