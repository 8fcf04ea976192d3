#include "sim/orthoimage.h"

#include <gdal_priv.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "common/log.h"
#include "geodata/gdal_util.h"
#include "geodata/image_source.h"
#include "geodata/raster_georef.h"

namespace navmark::sim {
using geodata::RasterGeoreference;

Orthoimage::~Orthoimage() = default;

common::StatusOr<std::unique_ptr<Orthoimage>> Orthoimage::Open(const std::string& path, int band) {
  GDALAllRegister();
  CPLSetConfigOption("GDAL_PAM_ENABLED", "NO");
  geodata::QuietGdalErrors quiet;
  if (!std::filesystem::exists(path)) {
    return common::NotFound("orthoimage '" + path + "' does not exist");
  }
  std::unique_ptr<GDALDataset> ds(static_cast<GDALDataset*>(
      GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr, nullptr)));
  if (!ds) {
    return common::InvalidArgument("cannot open '" + path +
                                   "' as a raster: " + geodata::LastGdalError());
  }
  std::unique_ptr<Orthoimage> o(new Orthoimage());
  o->path_ = path;
  NAVMARK_ASSIGN_OR_RETURN(auto georef,
                           geodata::RasterGeoreference::FromDataset(*ds, "'" + path + "'"));
  o->georef_ = std::make_unique<geodata::RasterGeoreference>(std::move(georef));
  const int64_t pixels = int64_t(ds->GetRasterXSize()) * ds->GetRasterYSize();
  if (pixels > (int64_t{1} << 32)) {
    return common::InvalidArgument("orthoimage '" + path + "' has " + std::to_string(pixels) +
                                   " pixels; the simulator holds it in memory and takes at most "
                                   "4 Gpx: crop it to the flight area");
  }
  NAVMARK_ASSIGN_OR_RETURN(auto src, geodata::ImageSource::Open(*ds, band, "'" + path + "'"));
  o->band_description_ = src.description();
  cv::Mat grey, mask;
  NAVMARK_RETURN_IF_ERROR(
      src.Read({0, 0, ds->GetRasterXSize(), ds->GetRasterYSize()}, &grey, &mask));
  if (cv::countNonZero(mask) == static_cast<int>(mask.total())) mask.release();
  o->image_ = MipImage(grey, mask);
  NAVMARK_ASSIGN_OR_RETURN(
      o->gsd_m_, o->georef_->GsdAt(ds->GetRasterXSize() / 2.0, ds->GetRasterYSize() / 2.0));
  NAVMARK_RETURN_IF_ERROR(o->BuildTable(16));
  return o;
}

common::StatusOr<Eigen::Vector2d> Orthoimage::ExactPixelOf(double lat, double lon) const {
  std::vector<double> x{lon}, y{lat};
  NAVMARK_RETURN_IF_ERROR(georef_->LonLatToPixel(x, y));
  return Eigen::Vector2d(x[0] - 0.5, y[0] - 0.5);  // GDAL corner convention -> centres
}

common::StatusOr<Eigen::Vector2d> Orthoimage::LatLonOf(double col, double row) const {
  std::vector<double> x{col + 0.5}, y{row + 0.5};
  NAVMARK_RETURN_IF_ERROR(georef_->PixelToLonLat(x, y));
  return Eigen::Vector2d(y[0], x[0]);
}

common::Status Orthoimage::BuildTable(double spacing_px) {
  // The outline, padded by 8 % so that rays just off the image still map (they read no data).
  NAVMARK_ASSIGN_OR_RETURN(auto outline, georef_->Footprint(64));
  double lon_min = 1e300, lon_max = -1e300, lat_min = 1e300, lat_max = -1e300;
  for (auto [lon, lat] : outline) {
    lon_min = std::min(lon_min, lon);
    lon_max = std::max(lon_max, lon);
    lat_min = std::min(lat_min, lat);
    lat_max = std::max(lat_max, lat);
  }
  if (lon_max - lon_min > 180) {
    return common::InvalidArgument(
        "orthoimage '" + path_ + "' crosses the antimeridian; the simulator does not support that");
  }
  const double pad_lat = 0.08 * (lat_max - lat_min), pad_lon = 0.08 * (lon_max - lon_min);
  lat_min -= pad_lat;
  lat_max += pad_lat;
  lon_min -= pad_lon;
  lon_max += pad_lon;
  const double px = std::max(width(), height());
  for (int attempt = 0; attempt < 4; ++attempt, spacing_px /= 2) {
    const int n_lat = std::max(2, int(std::ceil(px / spacing_px * 1.16)) + 1);
    const int n_lon = n_lat;
    lat0_ = lat_min;
    lon0_ = lon_min;
    dlat_ = (lat_max - lat_min) / (n_lat - 1);
    dlon_ = (lon_max - lon_min) / (n_lon - 1);
    rows_ = n_lat;
    cols_ = n_lon;
    std::vector<double> x, y;
    x.reserve(size_t(rows_) * cols_);
    y.reserve(size_t(rows_) * cols_);
    for (int r = 0; r < rows_; ++r) {
      for (int c = 0; c < cols_; ++c) {
        x.push_back(lon0_ + c * dlon_);
        y.push_back(lat0_ + r * dlat_);
      }
    }
    NAVMARK_RETURN_IF_ERROR(georef_->LonLatToPixel(x, y));
    table_.resize(x.size());
    for (size_t i = 0; i < x.size(); ++i) table_[i] = {x[i] - 0.5, y[i] - 0.5};
    // Interpolation error at cell centres (where it is largest), on a sample of cells.
    std::vector<double> cx, cy;
    const int stride = std::max(1, rows_ / 24);
    for (int r = 0; r + 1 < rows_; r += stride) {
      for (int c = 0; c + 1 < cols_; c += stride) {
        cx.push_back(lon0_ + (c + 0.5) * dlon_);
        cy.push_back(lat0_ + (r + 0.5) * dlat_);
      }
    }
    std::vector<double> ex(cx), ey(cy);
    NAVMARK_RETURN_IF_ERROR(georef_->LonLatToPixel(ex, ey));
    table_error_px_ = 0;
    for (size_t i = 0; i < cx.size(); ++i) {
      const Eigen::Vector2d exact(ex[i] - 0.5, ey[i] - 0.5);
      table_error_px_ = std::max(table_error_px_, (PixelOf(cy[i], cx[i]) - exact).norm());
    }
    if (table_error_px_ < 0.01) break;
  }
  common::log::Debug("ortho_table", {{"path", path_},
                                     {"nodes", std::to_string(table_.size())},
                                     {"max_error_px", std::to_string(table_error_px_)}});
  return common::OkStatus();
}

Eigen::Vector2d Orthoimage::PixelOf(double lat, double lon) const {
  const double r = (lat - lat0_) / dlat_, c = (lon - lon0_) / dlon_;
  if (!(r >= 0 && c >= 0 && r <= rows_ - 1 && c <= cols_ - 1)) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan};
  }
  const int r0 = std::min(int(r), rows_ - 2), c0 = std::min(int(c), cols_ - 2);
  const double fr = r - r0, fc = c - c0;
  const Eigen::Vector2d* p = &table_[size_t(r0) * cols_ + c0];
  const Eigen::Vector2d top = p[0] + fc * (p[1] - p[0]);
  const Eigen::Vector2d bottom = p[cols_] + fc * (p[cols_ + 1] - p[cols_]);
  return top + fr * (bottom - top);
}

}  // namespace navmark::sim
