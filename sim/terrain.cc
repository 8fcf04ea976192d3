#include "sim/terrain.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/geodesy.h"
#include "common/number_text.h"
#include "geodata/dem.h"
#include "geodata/geoid.h"

namespace navmark::sim {
namespace {

constexpr double kA = 6378137.0;          // WGS-84 semi-major axis
constexpr double kB = 6356752.314245179;  // semi-minor axis
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Distance along the ray to the ellipsoid with semi-axes (a + h, b + h): close to the surface
// of geodetic height h (within metres), which is all the bracketing needs. Returns the nearer
// non-negative root, or nullopt when the ray misses.
std::optional<double> DistanceToHeight(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                       double h) {
  const Eigen::Vector3d s(1.0 / (kA + h), 1.0 / (kA + h), 1.0 / (kB + h));
  const Eigen::Vector3d os = o.cwiseProduct(s), ds = d.cwiseProduct(s);
  const double a = ds.squaredNorm(), b = 2 * os.dot(ds), c = os.squaredNorm() - 1;
  const double disc = b * b - 4 * a * c;
  if (disc < 0) return std::nullopt;
  const double sq = std::sqrt(disc);
  const double t0 = (-b - sq) / (2 * a), t1 = (-b + sq) / (2 * a);
  if (t0 >= 0) return t0;
  if (t1 >= 0) return 0.0;  // the origin is inside (below h): start where we are
  return std::nullopt;
}

}  // namespace

std::optional<common::Geodetic> Terrain::Intersect(const Eigen::Vector3d& o,
                                                   const Eigen::Vector3d& dir) const {
  const double top_h = MaxHeight() + 1, bottom_h = MinHeight() - 1;
  const auto d_top = DistanceToHeight(o, dir, top_h);
  if (!d_top) return std::nullopt;  // never comes down to the highest terrain
  // The ray may graze past the bottom surface without meeting it (looking above the horizon).
  const auto d_bottom_opt = DistanceToHeight(o, dir, bottom_h);
  double d_bottom;
  if (d_bottom_opt && *d_bottom_opt > *d_top) {
    d_bottom = *d_bottom_opt + 10;  // margin for the ellipsoid-vs-height-surface difference
  } else {
    d_bottom = *d_top + 2.0 * (MaxHeight() - MinHeight() + 100) / 0.01;  // very oblique
  }
  // f(d) = height of the ray point above the terrain; positive above, negative below.
  auto f = [&](double d, common::Geodetic* g) {
    *g = common::EcefToGeodetic(o + d * dir);
    const double t = HeightAt(common::RadToDeg(g->lat), common::RadToDeg(g->lon));
    return g->height - t;  // NaN if no data
  };
  common::Geodetic g;
  double a = std::max(0.0, *d_top - 10);
  double fa = f(a, &g);
  if (std::isnan(fa)) return std::nullopt;
  if (fa < 0) return std::nullopt;  // the camera is below the terrain
  // March at the sample spacing projected on the ray, so a hill in front is not jumped over.
  const Eigen::Vector3d up =
      common::GeodeticToEcef({g.lat, g.lon, 1.0}) - common::GeodeticToEcef({g.lat, g.lon, 0.0});
  const double horizontal = std::sqrt(std::max(1e-6, 1 - std::pow(dir.dot(up.normalized()), 2)));
  const double step =
      std::isfinite(SpacingM()) ? std::max(0.5, 0.5 * SpacingM() / horizontal) : (d_bottom - a);
  double b = a, fb = fa;
  bool bracketed = false;
  while (b < d_bottom) {
    const double nb = std::min(b + step, d_bottom);
    const double fnb = f(nb, &g);
    if (std::isnan(fnb)) return std::nullopt;
    if (fnb <= 0) {
      a = b;
      fa = fb;
      b = nb;
      fb = fnb;
      bracketed = true;
      break;
    }
    b = nb;
    fb = fnb;
  }
  if (!bracketed) return std::nullopt;
  if (fb == 0) return g;
  // Illinois variant of regula falsi: superlinear and never leaves the bracket.
  int side = 0;
  for (int i = 0; i < 60; ++i) {
    const double c = (a * fb - b * fa) / (fb - fa);
    const double fc = f(c, &g);
    if (std::isnan(fc)) return std::nullopt;
    if (std::abs(fc) < 1e-4 || std::abs(b - a) < 1e-6) return g;
    if (fc > 0) {
      a = c;
      fa = fc;
      if (side == +1) fb *= 0.5;
      side = +1;
    } else {
      b = c;
      fb = fc;
      if (side == -1) fa *= 0.5;
      side = -1;
    }
  }
  return g;
}

PlaneTerrain::PlaneTerrain(double msl, std::shared_ptr<const geodata::GeoidGrid> geoid)
    : msl_(msl), geoid_(std::move(geoid)) {}

double PlaneTerrain::HeightAt(double lat, double lon) const {
  return msl_ + geoid_->Undulation(lat, lon);
}
double PlaneTerrain::SpacingM() const { return std::numeric_limits<double>::infinity(); }
std::string PlaneTerrain::Describe() const {
  return "plane at " + common::ExactText(msl_) + " m above mean sea level (EGM96)";
}

common::StatusOr<std::unique_ptr<GridTerrain>> GridTerrain::FromDem(
    const std::string& path, std::shared_ptr<const geodata::GeoidGrid> geoid) {
  NAVMARK_ASSIGN_OR_RETURN(auto dem, geodata::Dem::Open(path));
  GDALDataset* ds = static_cast<GDALDataset*>(
      GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr, nullptr));
  if (!ds) return common::InvalidArgument("cannot open DEM '" + path + "'");
  double gt[6];
  ds->GetGeoTransform(gt);
  const int w = ds->GetRasterXSize(), h = ds->GetRasterYSize();
  OGRSpatialReference src(*ds->GetSpatialRef());
  src.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  GDALClose(ds);
  OGRSpatialReference wgs;
  wgs.SetWellKnownGeogCS("WGS84");
  wgs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  std::unique_ptr<OGRCoordinateTransformation> to_wgs(
      OGRCreateCoordinateTransformation(&src, &wgs));
  if (!to_wgs) return common::InvalidArgument("DEM '" + path + "': CRS not relatable to WGS-84");
  // The DEM's outline in lon/lat, and its pixel size in metres at the centre.
  std::vector<double> x, y;
  const int per = 32;
  for (int i = 0; i <= per; ++i) {
    for (int j = 0; j <= per; ++j) {
      if (i != 0 && i != per && j != 0 && j != per) continue;
      const double px = w * double(i) / per, py = h * double(j) / per;
      x.push_back(gt[0] + px * gt[1] + py * gt[2]);
      y.push_back(gt[3] + px * gt[4] + py * gt[5]);
    }
  }
  const double cpx = w / 2.0, cpy = h / 2.0;
  x.push_back(gt[0] + cpx * gt[1] + cpy * gt[2]);
  y.push_back(gt[3] + cpx * gt[4] + cpy * gt[5]);
  x.push_back(gt[0] + (cpx + 1) * gt[1] + cpy * gt[2]);
  y.push_back(gt[3] + (cpx + 1) * gt[4] + cpy * gt[5]);
  if (!to_wgs->Transform(x.size(), x.data(), y.data())) {
    return common::InvalidArgument("DEM '" + path + "': its corners do not map to WGS-84");
  }
  const size_t n = x.size();
  const auto step = common::GeodesicInverse(common::DegToRad(y[n - 2]), common::DegToRad(x[n - 2]),
                                            common::DegToRad(y[n - 1]), common::DegToRad(x[n - 1]));
  const double lon_min = *std::min_element(x.begin(), x.end() - 2);
  const double lon_max = *std::max_element(x.begin(), x.end() - 2);
  const double lat_min = *std::min_element(y.begin(), y.end() - 2);
  const double lat_max = *std::max_element(y.begin(), y.end() - 2);
  std::unique_ptr<GridTerrain> t(new GridTerrain());
  t->path_ = path;
  t->spacing_m_ = step.distance_m;
  const double lat_c = common::DegToRad((lat_min + lat_max) / 2);
  t->dlat_ = step.distance_m / common::kMetresPerDegree;
  t->dlon_ = step.distance_m / (common::kMetresPerDegree * std::max(0.05, std::cos(lat_c)));
  t->lat0_ = lat_min;
  t->lon0_ = lon_min;
  t->rows_ = static_cast<int>(std::ceil((lat_max - lat_min) / t->dlat_)) + 1;
  t->cols_ = static_cast<int>(std::ceil((lon_max - lon_min) / t->dlon_)) + 1;
  t->rows_ = std::max(t->rows_, 2);
  t->cols_ = std::max(t->cols_, 2);
  if (int64_t(t->rows_) * t->cols_ > (int64_t{1} << 28)) {
    return common::InvalidArgument("DEM '" + path + "' is too large to hold in memory (" +
                                   std::to_string(t->rows_) + " x " + std::to_string(t->cols_) +
                                   " nodes); crop it to the flight area first");
  }
  t->h_.assign(size_t(t->rows_) * t->cols_, std::numeric_limits<float>::quiet_NaN());
  t->min_h_ = 1e300;
  t->max_h_ = -1e300;
  std::vector<double> lon(t->cols_), lat(t->cols_), hv;
  std::vector<bool> valid;
  for (int r = 0; r < t->rows_; ++r) {
    for (int c = 0; c < t->cols_; ++c) {
      lon[c] = t->lon0_ + c * t->dlon_;
      lat[c] = t->lat0_ + r * t->dlat_;
    }
    NAVMARK_RETURN_IF_ERROR(dem->Sample(lon, lat, &hv, &valid, /*outside_is_error=*/false));
    for (int c = 0; c < t->cols_; ++c) {
      if (!valid[c]) continue;
      const double e = hv[c] + geoid->Undulation(lat[c], lon[c]);
      t->h_[size_t(r) * t->cols_ + c] = static_cast<float>(e);
      t->min_h_ = std::min(t->min_h_, e);
      t->max_h_ = std::max(t->max_h_, e);
    }
  }
  if (t->min_h_ > t->max_h_) return common::InvalidArgument("DEM '" + path + "' has no data");
  return t;
}

double GridTerrain::HeightAt(double lat, double lon) const {
  const double r = (lat - lat0_) / dlat_, c = (lon - lon0_) / dlon_;
  if (!(r >= 0 && c >= 0 && r <= rows_ - 1 && c <= cols_ - 1)) return kNaN;
  const int r0 = std::min(static_cast<int>(r), rows_ - 2),
            c0 = std::min(static_cast<int>(c), cols_ - 2);
  const double fr = r - r0, fc = c - c0;
  const float* p = &h_[size_t(r0) * cols_ + c0];
  const double top = p[0] + fc * (p[1] - p[0]);
  const double bottom = p[cols_] + fc * (p[cols_ + 1] - p[cols_]);
  return top + fr * (bottom - top);  // NaN propagates from any corner without data
}

std::string GridTerrain::Describe() const {
  return "DEM '" + path_ + "' + EGM96, resampled to " + common::ExactText(spacing_m_) + " m";
}

common::StatusOr<std::shared_ptr<const geodata::GeoidGrid>> LoadGeoid() {
  NAVMARK_ASSIGN_OR_RETURN(auto g, geodata::GeoidGrid::Load(""));
  return std::make_shared<const geodata::GeoidGrid>(std::move(g));
}

}  // namespace navmark::sim
