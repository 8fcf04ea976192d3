#include "sim/world.h"

#include <gdal_priv.h>
#include <ogr_spatialref.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <numbers>
#include <opencv2/core/utility.hpp>
#include <random>

#include "common/stopwatch.h"
#include "geodata/gdal_util.h"
#include "geodata/image_source.h"
#include "geodata/raster_georef.h"
#include "sim/mip_image.h"

namespace navmark::sim {
namespace fs = std::filesystem;

namespace {

struct Source {
  std::string path;
  std::vector<MipImage> bands;
  double gsd_m = 0;
  int width = 0, height = 0;
};

struct Patch {
  int source = 0;
  double cx = 0, cy = 0;        // centre in world pixels
  double sx = 0, sy = 0;        // centre in source pixels
  double scale = 1;             // source pixels per world pixel
  double cos_t = 1, sin_t = 0;  // rotation
  double mirror = 1;            // +1 or -1 (flip x)
  std::vector<float> weights;   // per band
  double gain = 1, gamma = 1;
  double shift = 0;  // brings the patch's mean grey to the world's
  // Elastic warp: two sinusoids per axis, d += a sin(k . d + phase).
  double wa[4] = {}, wkx[4] = {}, wky[4] = {}, wph[4] = {};
};

common::StatusOr<Source> LoadSource(const std::string& path) {
  geodata::QuietGdalErrors quiet;
  std::unique_ptr<GDALDataset> ds(static_cast<GDALDataset*>(
      GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr, nullptr)));
  if (!ds) return common::InvalidArgument("cannot open world source '" + path + "' as a raster");
  NAVMARK_ASSIGN_OR_RETURN(auto georef,
                           geodata::RasterGeoreference::FromDataset(*ds, "'" + path + "'"));
  Source s;
  s.path = path;
  s.width = ds->GetRasterXSize();
  s.height = ds->GetRasterYSize();
  if (int64_t(s.width) * s.height * ds->GetRasterCount() > (int64_t{1} << 31)) {
    return common::InvalidArgument("world source '" + path + "' is too large to hold; crop it");
  }
  NAVMARK_ASSIGN_OR_RETURN(s.gsd_m, georef.GsdAt(s.width / 2.0, s.height / 2.0));
  for (int b = 1; b <= ds->GetRasterCount(); ++b) {
    NAVMARK_ASSIGN_OR_RETURN(auto img, geodata::ImageSource::Open(*ds, b, "'" + path + "'"));
    cv::Mat grey, mask;
    NAVMARK_RETURN_IF_ERROR(img.Read({0, 0, s.width, s.height}, &grey, &mask));
    s.bands.emplace_back(grey, cv::countNonZero(mask) == int(mask.total()) ? cv::Mat() : mask);
  }
  return s;
}

int UtmEpsg(double lat, double lon) {
  const int zone = std::clamp(int(std::floor((lon + 180) / 6)) + 1, 1, 60);
  return (lat >= 0 ? 32600 : 32700) + zone;
}

}  // namespace

common::StatusOr<std::pair<double, double>> RasterCentreLatLon(const std::string& path) {
  GDALAllRegister();
  geodata::QuietGdalErrors quiet;
  std::unique_ptr<GDALDataset> ds(static_cast<GDALDataset*>(
      GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr, nullptr)));
  if (!ds) return common::InvalidArgument("cannot open '" + path + "' as a raster");
  NAVMARK_ASSIGN_OR_RETURN(auto georef,
                           geodata::RasterGeoreference::FromDataset(*ds, "'" + path + "'"));
  std::vector<double> x{ds->GetRasterXSize() / 2.0}, y{ds->GetRasterYSize() / 2.0};
  NAVMARK_RETURN_IF_ERROR(georef.PixelToLonLat(x, y));
  return std::pair{y[0], x[0]};
}

namespace {

common::Status ValidateWorld(const WorldOptions& o) {
  if (o.sources.empty()) return common::InvalidArgument("a world needs at least one --source");
  if (!(o.gsd_m > 0) || !(o.width_km > 0) || !(o.height_km > 0) || !(o.patch_m > 0)) {
    return common::InvalidArgument("world size, GSD and patch size must be positive");
  }
  if (!(o.min_scale > 0) || o.max_scale < o.min_scale) {
    return common::InvalidArgument("need 0 < --min-scale <= --max-scale");
  }
  if (std::abs(o.center_lat_deg) > 80) {
    return common::InvalidArgument(
        "the world is laid out in UTM: keep its centre within 80 deg of the equator");
  }
  if (o.out.empty()) return common::InvalidArgument("no output file given");
  if (fs::exists(o.out) && !o.overwrite) {
    return common::FailedPrecondition("'" + o.out +
                                      "' exists; choose another --out or pass --overwrite");
  }
  return common::OkStatus();
}

// The patch grid: spacing S world pixels, reach R = 0.7 S (a wide feather hides the seams),
// centres jittered by up to 0.05 S so every pixel lies well inside at least one patch; each
// patch a random piece of a random source, rotated, mirrored, scaled, warped and mixed.
common::StatusOr<std::vector<Patch>> LayOutPatches(const WorldOptions& o,
                                                   const std::vector<Source>& sources, double S,
                                                   double R, int gx, int gy) {
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<Patch> patches(size_t(gx) * gy);
  for (int j = 0; j < gy; ++j) {
    for (int i = 0; i < gx; ++i) {
      Patch& p = patches[size_t(j) * gx + i];
      p.cx = (i - 1 + 0.5) * S + (U(rng) - 0.5) * 0.1 * S;
      p.cy = (j - 1 + 0.5) * S + (U(rng) - 0.5) * 0.1 * S;
      p.source = int(U(rng) * sources.size()) % int(sources.size());
      const Source& src = sources[p.source];
      const double world_to_src = o.gsd_m / src.gsd_m;
      p.scale = world_to_src * (o.min_scale + U(rng) * (o.max_scale - o.min_scale));
      const double t = U(rng) * 2 * std::numbers::pi;
      p.cos_t = std::cos(t);
      p.sin_t = std::sin(t);
      p.mirror = U(rng) < 0.5 ? -1 : 1;
      // The patch's reach, rotated anywhere and warped, in source pixels.
      const double reach = (R * std::sqrt(2.0) + o.warp * S * 2) * p.scale + 4;
      if (2 * reach >= src.width || 2 * reach >= src.height) {
        return common::InvalidArgument(
            "world source '" + src.path + "' (" + std::to_string(src.width) + " x " +
            std::to_string(src.height) + " px) is too small for patches of " +
            std::to_string(int(o.patch_m)) + " m at its resolution; use a smaller --patch");
      }
      p.sx = reach + U(rng) * (src.width - 2 * reach);
      p.sy = reach + U(rng) * (src.height - 2 * reach);
      p.weights.resize(src.bands.size());
      double sum = 0;
      for (auto& w : p.weights) sum += (w = float(0.05 + U(rng)));
      for (auto& w : p.weights) w = float(w / sum);
      p.gain = 0.92 + 0.16 * U(rng);
      p.gamma = 0.9 + 0.2 * U(rng);
      for (int k = 0; k < 4; ++k) {
        p.wa[k] = o.warp * S * (0.5 + 0.5 * U(rng));
        const double wavelength = S * (0.4 + 1.2 * U(rng));
        const double dir = U(rng) * 2 * std::numbers::pi;
        p.wkx[k] = 2 * std::numbers::pi / wavelength * std::cos(dir);
        p.wky[k] = 2 * std::numbers::pi / wavelength * std::sin(dir);
        p.wph[k] = U(rng) * 2 * std::numbers::pi;
      }
    }
  }

  return patches;
}

// Mixed source value of patch p at offset (dx, dy) world pixels from its centre; NaN off data.
double SamplePatch(const std::vector<Source>& sources, const Patch& p, double dx, double dy) {
  // Elastic warp, then mirror, rotate and scale into the source.
  const double ux = dx + p.wa[0] * std::sin(p.wkx[0] * dx + p.wky[0] * dy + p.wph[0]) +
                    p.wa[1] * std::sin(p.wkx[1] * dx + p.wky[1] * dy + p.wph[1]);
  const double uy = dy + p.wa[2] * std::sin(p.wkx[2] * dx + p.wky[2] * dy + p.wph[2]) +
                    p.wa[3] * std::sin(p.wkx[3] * dx + p.wky[3] * dy + p.wph[3]);
  const double mx = p.mirror * ux;
  const double sx = p.sx + p.scale * (p.cos_t * mx - p.sin_t * uy);
  const double sy = p.sy + p.scale * (p.sin_t * mx + p.cos_t * uy);
  const Source& src = sources[p.source];
  double v = 0;
  for (size_t b = 0; b < src.bands.size(); ++b) {
    const float s = src.bands[b].Sample(sx, sy, p.scale);
    if (std::isnan(s)) return std::numeric_limits<double>::quiet_NaN();
    v += p.weights[b] * s;
  }
  return v;
}

// Patches differ in mean brightness (water, crops, band mix): shift each to the world's mean
// so the mosaic has no checkerboard of bright and dark squares.
void LevelBrightness(const std::vector<Source>& sources, double R, std::vector<Patch>* patches) {
  double total = 0;
  int counted = 0;
  for (Patch& p : *patches) {
    double sum = 0;
    int n = 0;
    for (int a = 0; a < 12; ++a) {
      for (int b = 0; b < 12; ++b) {
        const double v = SamplePatch(sources, p, (a - 5.5) / 6 * R * 0.8, (b - 5.5) / 6 * R * 0.8);
        if (std::isnan(v)) continue;
        sum += v;
        ++n;
      }
    }
    p.shift = n ? -sum / n : 0;
    if (n) {
      total += sum / n;
      ++counted;
    }
  }
  const double mean = counted ? total / counted : 128;
  for (Patch& p : *patches) p.shift += mean;
}

// The world pixel (x, y): the feathered blend of the patches that reach it.
uint8_t MosaicPixel(const std::vector<Source>& sources, const std::vector<Patch>& patches, double S,
                    double R, int gx, int gy, int x, double Y) {
  const int cj = int(std::floor(Y / S)) + 1;
  const double X = x;
  const int ci = int(std::floor(X / S)) + 1;
  double acc = 0, wsum = 0;
  for (int j = std::max(0, cj - 1); j <= std::min(gy - 1, cj + 1); ++j) {
    for (int i = std::max(0, ci - 1); i <= std::min(gx - 1, ci + 1); ++i) {
      const Patch& p = patches[size_t(j) * gx + i];
      const double dx = X - p.cx, dy = Y - p.cy;
      if (std::abs(dx) >= R || std::abs(dy) >= R) continue;
      const double cx = std::cos(std::numbers::pi / 2 * dx / R);
      const double cy = std::cos(std::numbers::pi / 2 * dy / R);
      const double w = cx * cx * cy * cy;
      if (w < 1e-6) continue;
      double v = SamplePatch(sources, p, dx, dy);
      if (std::isnan(v)) continue;
      v += p.shift;
      v = 255 * p.gain * std::pow(std::max(0.0, v) / 255, p.gamma);
      acc += w * v;
      wsum += w;
    }
  }
  return wsum > 0 ? cv::saturate_cast<uint8_t>(acc / wsum) : 0;
}

}  // namespace

common::StatusOr<WorldReport> MakeWorld(const WorldOptions& o,
                                        const std::function<void(int64_t, int64_t)>& progress) {
  const common::Stopwatch t0;
  GDALAllRegister();
  CPLSetConfigOption("GDAL_PAM_ENABLED", "NO");
  NAVMARK_RETURN_IF_ERROR(ValidateWorld(o));
  const int W = int(std::lround(o.width_km * 1000 / o.gsd_m));
  const int H = int(std::lround(o.height_km * 1000 / o.gsd_m));
  if (int64_t(W) * H > (int64_t{1} << 34)) return common::InvalidArgument("world too large");

  std::vector<Source> sources;
  for (const auto& p : o.sources) {
    NAVMARK_ASSIGN_OR_RETURN(auto s, LoadSource(p));
    sources.push_back(std::move(s));
  }
  const double S = o.patch_m / o.gsd_m, R = 0.7 * S;
  const int gx = int(std::ceil(W / S)) + 2, gy = int(std::ceil(H / S)) + 2;  // one ring beyond
  NAVMARK_ASSIGN_OR_RETURN(std::vector<Patch> patches, LayOutPatches(o, sources, S, R, gx, gy));
  LevelBrightness(sources, R, &patches);

  // Georeference: north-up UTM of the centre's zone.
  const int epsg = UtmEpsg(o.center_lat_deg, o.center_lon_deg);
  OGRSpatialReference utm, wgs;
  utm.importFromEPSG(epsg);
  wgs.SetWellKnownGeogCS("WGS84");
  wgs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  utm.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  std::unique_ptr<OGRCoordinateTransformation> tr(OGRCreateCoordinateTransformation(&wgs, &utm));
  double ex = o.center_lon_deg, ny = o.center_lat_deg;
  if (!tr || !tr->Transform(1, &ex, &ny))
    return common::Internal("cannot project the world centre");
  double gt[6] = {ex - W * o.gsd_m / 2, o.gsd_m, 0, ny + H * o.gsd_m / 2, 0, -o.gsd_m};

  const fs::path final_path = fs::absolute(o.out);
  const std::string tmp = final_path.string() + ".partial-" + std::to_string(::getpid()) + ".tif";
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  const char* opts[] = {"TILED=YES", "COMPRESS=DEFLATE", "PREDICTOR=2", "BIGTIFF=IF_SAFER",
                        nullptr};
  std::unique_ptr<GDALDataset> ds(
      drv->Create(tmp.c_str(), W, H, 1, GDT_Byte, const_cast<char**>(opts)));
  if (!ds) return common::Internal("cannot create '" + tmp + "': " + geodata::LastGdalError());
  struct Cleanup {
    std::string p;
    bool keep = false;
    ~Cleanup() {
      if (!keep) std::remove(p.c_str());
    }
  } cleanup{tmp};
  ds->SetGeoTransform(gt);
  ds->SetSpatialRef(&utm);
  GDALRasterBand* band = ds->GetRasterBand(1);

  const int strip = 256;
  cv::Mat rows(strip, W, CV_8U);
  for (int y0 = 0; y0 < H; y0 += strip) {
    const int n = std::min(strip, H - y0);
    cv::parallel_for_(cv::Range(0, n), [&](const cv::Range& r) {
      for (int yy = r.start; yy < r.end; ++yy) {
        uint8_t* out = rows.ptr<uint8_t>(yy);
        for (int x = 0; x < W; ++x)
          out[x] = MosaicPixel(sources, patches, S, R, gx, gy, x, y0 + yy);
      }
    });
    if (band->RasterIO(GF_Write, 0, y0, W, n, rows.data, W, n, GDT_Byte, 0, 0) != CE_None) {
      return common::Internal("cannot write '" + tmp +
                              "' (disk full?): " + geodata::LastGdalError());
    }
    if (progress) progress(y0 + n, H);
  }
  CPLErrorReset();
  GDALClose(GDALDataset::ToHandle(ds.release()));
  if (CPLGetLastErrorType() == CE_Failure) {
    return common::Internal("cannot finish '" + tmp + "': " + geodata::LastGdalError());
  }
  std::error_code ec;
  fs::rename(tmp, final_path, ec);
  if (ec) return common::Internal("cannot rename '" + tmp + "': " + ec.message());
  cleanup.keep = true;
  WorldReport rep;
  rep.width = W;
  rep.height = H;
  rep.patches = int(patches.size());
  rep.crs = "EPSG:" + std::to_string(epsg);
  rep.seconds = t0.Seconds();
  return rep;
}

}  // namespace navmark::sim
