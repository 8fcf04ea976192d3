#include "geodata/geoid.h"

#include <gdal_priv.h>
#include <proj.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <sstream>

#include "geodata/gdal_util.h"

namespace navmark::geodata {

std::string GeoidGrid::FindDefaultEgm96() {
  std::vector<std::string> dirs;
  for (const char* env : {"PROJ_DATA", "PROJ_LIB"}) {
    if (const char* v = std::getenv(env); v && *v) dirs.emplace_back(v);
  }
  std::stringstream search(proj_info().searchpath ? proj_info().searchpath : "");
  for (std::string d; std::getline(search, d, ':');) dirs.push_back(d);
  dirs.emplace_back("/usr/share/proj");
  for (const auto& d : dirs) {
    for (const char* name : {"egm96_15.gtx", "us_nga_egm96_15.tif"}) {
      std::filesystem::path p = std::filesystem::path(d) / name;
      if (std::filesystem::exists(p)) return p.string();
    }
  }
  return "";
}

common::StatusOr<GeoidGrid> GeoidGrid::Load(const std::string& path_in) {
  GDALAllRegister();
  QuietGdalErrors quiet;
  std::string path = path_in.empty() ? FindDefaultEgm96() : path_in;
  if (path.empty()) {
    return common::NotFound(
        "the EGM96 geoid grid (egm96_15.gtx) is not in PROJ's data folders: install Debian's "
        "proj-data package (scripts/setup.sh does), or pass --geoid PATH");
  }
  std::unique_ptr<GDALDataset> ds(static_cast<GDALDataset*>(
      GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr, nullptr)));
  if (!ds) return common::NotFound("cannot open geoid grid '" + path + "': " + LastGdalError());
  GeoidGrid g;
  g.path_ = path;
  g.width_ = ds->GetRasterXSize();
  g.height_ = ds->GetRasterYSize();
  if (ds->GetGeoTransform(g.gt_) != CE_None || g.gt_[2] != 0 || g.gt_[4] != 0) {
    return common::InvalidArgument("geoid grid '" + path + "' is not a north-up geographic grid");
  }
  g.data_.resize(static_cast<size_t>(g.width_) * g.height_);
  if (ds->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, g.width_, g.height_, g.data_.data(), g.width_,
                                     g.height_, GDT_Float32, 0, 0) != CE_None) {
    return common::DataLoss("cannot read geoid grid '" + path + "': " + LastGdalError());
  }
  g.wraps_ = std::abs(g.width_ * g.gt_[1]) >= 359.999;
  return g;
}

double GeoidGrid::At(int col, int row) const {
  row = std::clamp(row, 0, height_ - 1);
  if (wraps_) {
    col %= width_;
    if (col < 0) col += width_;
  } else {
    col = std::clamp(col, 0, width_ - 1);
  }
  return data_[static_cast<size_t>(row) * width_ + col];
}

double GeoidGrid::Undulation(double lat_deg, double lon_deg) const {
  // Grid values sit at pixel centres: continuous pixel coordinate minus one half.
  double lon = lon_deg;
  if (wraps_) {
    const double span = 360.0;
    while (lon < gt_[0]) lon += span;
    while (lon >= gt_[0] + span) lon -= span;
  }
  const double fx = (lon - gt_[0]) / gt_[1] - 0.5;
  const double fy = (lat_deg - gt_[3]) / gt_[5] - 0.5;
  const int x0 = static_cast<int>(std::floor(fx));
  const int y0 = static_cast<int>(std::floor(fy));
  const double tx = fx - x0, ty = fy - y0;
  return (1 - tx) * (1 - ty) * At(x0, y0) + tx * (1 - ty) * At(x0 + 1, y0) +
         (1 - tx) * ty * At(x0, y0 + 1) + tx * ty * At(x0 + 1, y0 + 1);
}

}  // namespace navmark::geodata
