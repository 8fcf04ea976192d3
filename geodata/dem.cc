#include "geodata/dem.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "geodata/gdal_util.h"
#include "geodata/raster_georef.h"

namespace navmark::geodata {
using common::Status;

common::StatusOr<std::unique_ptr<Dem>> Dem::Open(const std::string& path) {
  GDALAllRegister();
  QuietGdalErrors quiet;
  std::unique_ptr<Dem> d(new Dem());
  d->path_ = path;
  d->ds_.reset(static_cast<GDALDataset*>(
      GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr, nullptr)));
  if (!d->ds_) {
    return common::InvalidArgument("cannot open DEM '" + path + "': " + LastGdalError() +
                                   " (is it a raster GDAL can read?)");
  }
  if (d->ds_->GetRasterCount() < 1)
    return common::InvalidArgument("DEM '" + path + "' has no band");
  if (d->ds_->GetGeoTransform(d->gt_) != CE_None || !GDALInvGeoTransform(d->gt_, d->inv_gt_)) {
    return common::InvalidArgument("DEM '" + path + "' has no usable georeference");
  }
  const OGRSpatialReference* srs = d->ds_->GetSpatialRef();
  if (!srs || srs->IsEmpty()) {
    return common::InvalidArgument("DEM '" + path + "' has no coordinate reference system");
  }
  OGRSpatialReference dem_srs(*srs);
  dem_srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  OGRSpatialReference wgs84 = Wgs84LonLat();
  d->from_wgs84_.reset(OGRCreateCoordinateTransformation(&wgs84, &dem_srs));
  if (!d->from_wgs84_) {
    return common::InvalidArgument("DEM '" + path + "' has a CRS PROJ cannot relate to WGS-84");
  }
  d->width_ = d->ds_->GetRasterXSize();
  d->height_ = d->ds_->GetRasterYSize();
  int has = 0;
  d->nodata_ = d->ds_->GetRasterBand(1)->GetNoDataValue(&has);
  d->has_nodata_ = has != 0;
  return d;
}

Status Dem::Sample(const std::vector<double>& lon, const std::vector<double>& lat,
                   std::vector<double>* height, std::vector<bool>* valid,
                   bool outside_is_error) const {
  QuietGdalErrors quiet;
  const size_t n = lon.size();
  height->assign(n, 0.0);
  valid->assign(n, false);
  if (n == 0) return common::OkStatus();
  std::vector<double> x(lon), y(lat);
  std::vector<int> ok(n, 0);
  from_wgs84_->Transform(n, x.data(), y.data(), nullptr, ok.data());
  // Continuous pixel coordinates of the sample points (centre convention: minus one half).
  double minx = 1e300, miny = 1e300, maxx = -1e300, maxy = -1e300;
  std::vector<bool> inside(n, false);
  for (size_t i = 0; i < n; ++i) {
    const double gx = x[i], gy = y[i];
    x[i] = inv_gt_[0] + gx * inv_gt_[1] + gy * inv_gt_[2] - 0.5;
    y[i] = inv_gt_[3] + gx * inv_gt_[4] + gy * inv_gt_[5] - 0.5;
    // The raster spans [-0.5, w - 0.5] in centre coordinates. A point up to one more DEM pixel
    // beyond the edge is accepted and takes the edge value: real DEMs are often cut a fraction
    // of a pixel short of the image they come with, well inside the DEM's own resolution.
    inside[i] =
        ok[i] && x[i] >= -1.5 && y[i] >= -1.5 && x[i] <= width_ + 0.5 && y[i] <= height_ + 0.5;
    if (!inside[i]) {
      if (outside_is_error) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "(lat %.6f, lon %.6f)", lat[i], lon[i]);
        return common::InvalidArgument("the DEM '" + path_ + "' does not cover the image: " + buf +
                                       " lies outside it. Give a DEM that covers the whole "
                                       "raster, or none and --terrain-height");
      }
      continue;
    }
    minx = std::min(minx, x[i]), maxx = std::max(maxx, x[i]);
    miny = std::min(miny, y[i]), maxy = std::max(maxy, y[i]);
  }
  if (minx > maxx) return common::OkStatus();
  const int x0 = std::clamp(static_cast<int>(std::floor(minx)), 0, width_ - 1);
  const int y0 = std::clamp(static_cast<int>(std::floor(miny)), 0, height_ - 1);
  // (x1, y1 below are clamped the same way; at() clamps indices into the window.)
  const int x1 = std::clamp(static_cast<int>(std::floor(maxx)) + 1, 0, width_ - 1);
  const int y1 = std::clamp(static_cast<int>(std::floor(maxy)) + 1, 0, height_ - 1);
  const int ww = x1 - x0 + 1, wh = y1 - y0 + 1;
  std::vector<double> win(static_cast<size_t>(ww) * wh);
  if (ds_->GetRasterBand(1)->RasterIO(GF_Read, x0, y0, ww, wh, win.data(), ww, wh, GDT_Float64, 0,
                                      0) != CE_None) {
    return common::DataLoss("cannot read DEM '" + path_ + "': " + LastGdalError() +
                            " (the file may be truncated or corrupt)");
  }
  auto at = [&](int cx, int cy, double* v) {
    cx = std::clamp(cx, x0, x1);
    cy = std::clamp(cy, y0, y1);
    *v = win[static_cast<size_t>(cy - y0) * ww + (cx - x0)];
    return std::isfinite(*v) && !(has_nodata_ && *v == nodata_);
  };
  for (size_t i = 0; i < n; ++i) {
    if (!inside[i]) continue;
    const int cx = static_cast<int>(std::floor(x[i])), cy = static_cast<int>(std::floor(y[i]));
    const double tx = x[i] - cx, ty = y[i] - cy;
    double v00, v10, v01, v11;
    if (!at(cx, cy, &v00) || !at(cx + 1, cy, &v10) || !at(cx, cy + 1, &v01) ||
        !at(cx + 1, cy + 1, &v11)) {
      continue;
    }
    (*height)[i] =
        (1 - tx) * (1 - ty) * v00 + tx * (1 - ty) * v10 + (1 - tx) * ty * v01 + tx * ty * v11;
    (*valid)[i] = true;
  }
  return common::OkStatus();
}

}  // namespace navmark::geodata
