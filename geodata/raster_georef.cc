#include "geodata/raster_georef.h"

#include <cmath>

#include "common/geodesy.h"
#include "geodata/gdal_util.h"

namespace navmark::geodata {
using common::Status;
using common::StatusOr;

OGRSpatialReference Wgs84LonLat() {
  OGRSpatialReference srs;
  srs.importFromEPSG(4326);
  srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  return srs;
}

StatusOr<RasterGeoreference> RasterGeoreference::FromDataset(GDALDataset& ds,
                                                             const std::string& what) {
  QuietGdalErrors quiet;
  RasterGeoreference g;
  g.width_ = ds.GetRasterXSize();
  g.height_ = ds.GetRasterYSize();
  if (ds.GetGeoTransform(g.gt_.data()) != CE_None) {
    if (ds.GetGCPCount() > 0) {
      return common::InvalidArgument(
          what +
          " is georeferenced only by ground control points, which NavMark does not "
          "interpolate: orthorectify it first, e.g. `gdalwarp -t_srs EPSG:32614 in.tif "
          "out.tif`");
    }
    return common::InvalidArgument(what +
                                   " has no georeference (no geotransform): NavMark needs an "
                                   "orthoimage that says where each pixel is on the ground");
  }
  if (g.gt_[1] * g.gt_[5] - g.gt_[2] * g.gt_[4] == 0.0) {
    return common::InvalidArgument(what + " has a degenerate geotransform (zero pixel size)");
  }
  if (!GDALInvGeoTransform(g.gt_.data(), g.inv_gt_.data())) {
    return common::InvalidArgument(what + " has a geotransform that cannot be inverted");
  }
  const OGRSpatialReference* srs = ds.GetSpatialRef();
  if (srs == nullptr || srs->IsEmpty()) {
    return common::InvalidArgument(
        what +
        " has a geotransform but no coordinate reference system: assign one, e.g. "
        "`gdal_edit.py -a_srs EPSG:32614 file.tif`");
  }
  g.srs_ = std::make_shared<OGRSpatialReference>(*srs);
  g.srs_->SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  OGRSpatialReference wgs84 = Wgs84LonLat();
  g.to_wgs84_.reset(OGRCreateCoordinateTransformation(g.srs_.get(), &wgs84));
  g.from_wgs84_.reset(OGRCreateCoordinateTransformation(&wgs84, g.srs_.get()));
  if (!g.to_wgs84_ || !g.from_wgs84_) {
    return common::InvalidArgument(what + " has a coordinate reference system ('" + g.crs_name() +
                                   "') that PROJ cannot relate to WGS-84 (" + LastGdalError() +
                                   "): reproject it to a known CRS with gdalwarp");
  }
  // A CRS may construct but fail on every point (e.g. an engineering CRS): probe the centre.
  std::vector<double> x{g.width_ / 2.0}, y{g.height_ / 2.0};
  if (!g.PixelToLonLat(x, y).ok()) {
    return common::InvalidArgument(what + " has a coordinate reference system ('" + g.crs_name() +
                                   "') whose coordinates cannot be transformed to WGS-84");
  }
  return g;
}

Status RasterGeoreference::PixelToLonLat(std::vector<double>& x, std::vector<double>& y) const {
  for (size_t i = 0; i < x.size(); ++i) {
    const double px = x[i], py = y[i];
    x[i] = gt_[0] + px * gt_[1] + py * gt_[2];  // eq. 71
    y[i] = gt_[3] + px * gt_[4] + py * gt_[5];
  }
  std::vector<int> ok(x.size(), 0);
  if (!to_wgs84_->Transform(x.size(), x.data(), y.data(), nullptr, ok.data())) {
    for (size_t i = 0; i < ok.size(); ++i) {
      if (!ok[i] || !std::isfinite(x[i]) || !std::isfinite(y[i])) {
        return common::InvalidArgument("a pixel of the raster could not be placed on WGS-84 (" +
                                       LastGdalError() + ")");
      }
    }
  }
  for (size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) {
      return common::InvalidArgument("a pixel of the raster maps to a non-finite WGS-84 position");
    }
  }
  return common::OkStatus();
}

Status RasterGeoreference::LonLatToPixel(std::vector<double>& x, std::vector<double>& y) const {
  std::vector<int> ok(x.size(), 0);
  from_wgs84_->Transform(x.size(), x.data(), y.data(), nullptr, ok.data());
  for (size_t i = 0; i < x.size(); ++i) {
    if (!ok[i])
      return common::InvalidArgument("a WGS-84 position could not be put in the raster's CRS");
    const double gx = x[i], gy = y[i];
    x[i] = inv_gt_[0] + gx * inv_gt_[1] + gy * inv_gt_[2];  // eq. 72
    y[i] = inv_gt_[3] + gx * inv_gt_[4] + gy * inv_gt_[5];
  }
  return common::OkStatus();
}

Status RasterGeoreference::PlaceKeypoints(const std::vector<double>& px,
                                          const std::vector<double>& py,
                                          const std::vector<double>& angle_deg,
                                          std::vector<double>* lon, std::vector<double>* lat,
                                          std::vector<double>* azimuth_deg) const {
  const size_t n = px.size();
  std::vector<double> x(2 * n), y(2 * n);
  for (size_t i = 0; i < n; ++i) {
    const double a = common::DegToRad(angle_deg[i]);
    x[2 * i] = px[i], y[2 * i] = py[i];
    x[2 * i + 1] = px[i] + std::cos(a), y[2 * i + 1] = py[i] + std::sin(a);
  }
  NAVMARK_RETURN_IF_ERROR(PixelToLonLat(x, y));
  lon->resize(n), lat->resize(n), azimuth_deg->resize(n);
  using common::DegToRad;
  for (size_t i = 0; i < n; ++i) {
    (*lon)[i] = x[2 * i], (*lat)[i] = y[2 * i];
    const auto g = common::GeodesicInverse(DegToRad(y[2 * i]), DegToRad(x[2 * i]),
                                           DegToRad(y[2 * i + 1]), DegToRad(x[2 * i + 1]));
    double az = std::fmod(common::RadToDeg(g.azimuth1) + 360.0, 360.0);
    (*azimuth_deg)[i] = az >= 360.0 ? 0.0 : az;
  }
  return common::OkStatus();
}

StatusOr<double> RasterGeoreference::GsdAt(double px, double py) const {
  std::vector<double> x{px, px + 1.0, px}, y{py, py, py + 1.0};
  NAVMARK_RETURN_IF_ERROR(PixelToLonLat(x, y));
  using common::DegToRad;
  auto dist = [&](int j) {
    return common::GeodesicInverse(DegToRad(y[0]), DegToRad(x[0]), DegToRad(y[j]), DegToRad(x[j]))
        .distance_m;
  };
  const double g = std::sqrt(dist(1) * dist(2));
  if (!(g > 0) || !std::isfinite(g)) {
    return common::InvalidArgument("the raster's ground sample distance is not positive");
  }
  return g;
}

StatusOr<std::vector<std::pair<double, double>>> RasterGeoreference::Footprint(int per_edge) const {
  std::vector<double> x, y;
  const double w = width_, h = height_;
  for (int i = 0; i < per_edge; ++i) {
    const double t = static_cast<double>(i) / per_edge;
    x.push_back(t * w), y.push_back(0);
    x.push_back(w), y.push_back(t * h);
    x.push_back(w - t * w), y.push_back(h);
    x.push_back(0), y.push_back(h - t * h);
  }
  // Reorder into a ring: top edge, right edge, bottom edge, left edge.
  std::vector<double> rx, ry;
  for (int edge = 0; edge < 4; ++edge) {
    for (int i = 0; i < per_edge; ++i) {
      rx.push_back(x[i * 4 + edge]);
      ry.push_back(y[i * 4 + edge]);
    }
  }
  NAVMARK_RETURN_IF_ERROR(PixelToLonLat(rx, ry));
  std::vector<std::pair<double, double>> ring;
  for (size_t i = 0; i < rx.size(); ++i) ring.emplace_back(rx[i], ry[i]);
  ring.push_back(ring.front());
  return ring;
}

std::string RasterGeoreference::crs_name() const {
  const char* n = srs_ ? srs_->GetName() : nullptr;
  return n ? n : "unnamed CRS";
}

std::string RasterGeoreference::crs_wkt() const {
  if (!srs_) return "";
  char* wkt = nullptr;
  srs_->exportToWkt(&wkt);
  std::string out = wkt ? wkt : "";
  CPLFree(wkt);
  return out;
}

}  // namespace navmark::geodata
