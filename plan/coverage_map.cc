#include "plan/coverage_map.h"

#include <gdal_priv.h>
#include <gdal_utils.h>
#include <ogrsf_frmts.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "geodata/gdal_util.h"
#include "geodata/raster_georef.h"
#include "plan/ogr_ring.h"

namespace navmark::plan {
namespace fs = std::filesystem;
namespace {

struct DatasetCloser {
  void operator()(GDALDataset* d) const { GDALClose(d); }
};
using Dataset = std::unique_ptr<GDALDataset, DatasetCloser>;

common::Status GdalFailure(const std::string& what) {
  return common::Internal(what + ": " + geodata::LastGdalError());
}

common::Status AddField(OGRLayer* layer, const char* name, OGRFieldType type) {
  OGRFieldDefn f(name, type);
  if (layer->CreateField(&f) != OGRERR_NONE) return GdalFailure(std::string("field ") + name);
  return common::OkStatus();
}

common::Status AddFeature(OGRLayer* layer, OGRFeature& f) {
  if (layer->CreateFeature(&f) != OGRERR_NONE) return GdalFailure("writing a feature");
  return common::OkStatus();
}

common::Status WriteTiles(GDALDataset& ds, const CoverageLayers& in) {
  OGRSpatialReference srs = geodata::Wgs84LonLat();
  OGRLayer* l = ds.CreateLayer("tiles", &srs, wkbPolygon, nullptr);
  if (!l) return GdalFailure("creating the tiles layer");
  for (const char* n : {"z", "x", "y"}) NAVMARK_RETURN_IF_ERROR(AddField(l, n, OFTInteger));
  NAVMARK_RETURN_IF_ERROR(AddField(l, "tile", OFTString));
  NAVMARK_RETURN_IF_ERROR(AddField(l, "landmarks", OFTInteger64));
  NAVMARK_RETURN_IF_ERROR(AddField(l, "usable", OFTInteger));
  static const char* kBins[] = {"nr000_031", "nr032_063", "nr064_095", "nr096_127",
                                "nr128_159", "nr160_191", "nr192_223", "nr224_255"};
  for (const char* n : kBins) NAVMARK_RETURN_IF_ERROR(AddField(l, n, OFTInteger64));
  for (const auto& t : in.tiles) {
    OGRFeature f(l->GetLayerDefn());
    f.SetField("z", t.tile.z);
    f.SetField("x", static_cast<int>(t.tile.x));
    f.SetField("y", static_cast<int>(t.tile.y));
    f.SetField("tile", common::ToString(t.tile).c_str());
    f.SetField("landmarks", static_cast<GIntBig>(t.landmarks));
    f.SetField("usable", t.usable ? 1 : 0);
    for (int i = 0; i < 8; ++i) f.SetField(kBins[i], static_cast<GIntBig>(t.navrank_histogram[i]));
    const auto b = common::TileBounds(t.tile);
    OGRPolygon g = OgrPolygon({{b.min_lon, b.min_lat},
                               {b.max_lon, b.min_lat},
                               {b.max_lon, b.max_lat},
                               {b.min_lon, b.max_lat}});
    f.SetGeometry(&g);
    NAVMARK_RETURN_IF_ERROR(AddFeature(l, f));
  }
  return common::OkStatus();
}

common::Status WriteFootprints(GDALDataset& ds, const CoverageLayers& in) {
  OGRSpatialReference srs = geodata::Wgs84LonLat();
  OGRLayer* l = ds.CreateLayer("footprints", &srs, wkbPolygon, nullptr);
  if (!l) return GdalFailure("creating the footprints layer");
  NAVMARK_RETURN_IF_ERROR(AddField(l, "index", OFTInteger));
  NAVMARK_RETURN_IF_ERROR(AddField(l, "along_m", OFTReal));
  NAVMARK_RETURN_IF_ERROR(AddField(l, "landmarks", OFTReal));
  NAVMARK_RETURN_IF_ERROR(AddField(l, "blind", OFTInteger));
  for (const auto& fp : in.footprints) {
    OGRFeature f(l->GetLayerDefn());
    f.SetField("index", fp.index);
    f.SetField("along_m", fp.along_m);
    f.SetField("landmarks", std::round(fp.landmarks * 10) / 10);
    f.SetField("blind", fp.blind ? 1 : 0);
    OGRPolygon g = OgrPolygon({fp.corners.begin(), fp.corners.end()});
    f.SetGeometry(&g);
    NAVMARK_RETURN_IF_ERROR(AddFeature(l, f));
  }
  return common::OkStatus();
}

common::Status WriteCorridor(GDALDataset& ds, const CoverageLayers& in) {
  OGRSpatialReference srs = geodata::Wgs84LonLat();
  OGRLayer* l = ds.CreateLayer("corridor", &srs, wkbLineString, nullptr);
  if (!l) return GdalFailure("creating the corridor layer");
  OGRFeature f(l->GetLayerDefn());
  OGRLineString line;
  for (const auto& p : in.corridor) line.addPoint(p.first, p.second);
  f.SetGeometry(&line);
  return AddFeature(l, f);
}

// Creates `path` through a temporary name with `driver`, runs `fill`, and renames it in place.
template <typename Fill>
common::Status WriteDataset(const fs::path& path, const char* driver, Fill fill) {
  GDALAllRegister();
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName(driver);
  if (!drv) return common::FailedPrecondition(std::string("GDAL has no ") + driver + " driver");
  const fs::path tmp = path.string() + ".partial";
  std::error_code ec;
  fs::remove(tmp, ec);
  geodata::QuietGdalErrors quiet;
  {
    Dataset ds(drv->Create(tmp.c_str(), 0, 0, 0, GDT_Unknown, nullptr));
    if (!ds) return GdalFailure("cannot create " + path.string());
    if (auto s = fill(*ds); !s.ok()) {
      ds.reset();
      fs::remove(tmp, ec);
      return s;
    }
  }  // closed: everything is on disk
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    return common::Internal("cannot write " + path.string() + ": " + ec.message());
  }
  return common::OkStatus();
}

}  // namespace

common::Status WriteCoverageVector(const std::string& path_text, const CoverageLayers& in) {
  const fs::path path(path_text);
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  if (ext == ".gpkg") {
    return WriteDataset(path, "GPKG", [&](GDALDataset& ds) -> common::Status {
      NAVMARK_RETURN_IF_ERROR(WriteTiles(ds, in));
      if (!in.footprints.empty()) NAVMARK_RETURN_IF_ERROR(WriteFootprints(ds, in));
      if (in.corridor.size() >= 2) NAVMARK_RETURN_IF_ERROR(WriteCorridor(ds, in));
      return common::OkStatus();
    });
  }
  if (ext == ".geojson" || ext == ".json") {
    NAVMARK_RETURN_IF_ERROR(
        WriteDataset(path, "GeoJSON", [&](GDALDataset& ds) { return WriteTiles(ds, in); }));
    const fs::path stem = path.parent_path() / path.stem();
    if (!in.footprints.empty()) {
      NAVMARK_RETURN_IF_ERROR(
          WriteDataset(stem.string() + ".footprints.geojson", "GeoJSON",
                       [&](GDALDataset& ds) { return WriteFootprints(ds, in); }));
    }
    if (in.corridor.size() >= 2) {
      NAVMARK_RETURN_IF_ERROR(WriteDataset(stem.string() + ".corridor.geojson", "GeoJSON",
                                           [&](GDALDataset& ds) { return WriteCorridor(ds, in); }));
    }
    return common::OkStatus();
  }
  return common::InvalidArgument("coverage output '" + path_text +
                                 "' must end in .gpkg (GeoPackage) or .geojson (GeoJSON)");
}

namespace {

constexpr double kEarthRadius = 6378137.0;  // Web Mercator's sphere (EPSG:3857)

// Tile units at zoom z -> EPSG:3857 metres.
double MercatorX(double x, double n) {
  return x / n * 2 * std::numbers::pi * kEarthRadius - std::numbers::pi * kEarthRadius;
}
double MercatorY(double y, double n) {
  return std::numbers::pi * kEarthRadius - y / n * 2 * std::numbers::pi * kEarthRadius;
}

// The background raster warped to the map's extent and size (RGB, 8 bit), or an error.
common::StatusOr<cv::Mat> WarpBackground(const std::string& path, double x0, double y0, double x1,
                                         double y1, int w, int h) {
  GDALAllRegister();
  geodata::QuietGdalErrors quiet;
  Dataset src(static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_ReadOnly)));
  if (!src)
    return common::NotFound("cannot open background " + path + ": " + geodata::LastGdalError());
  const std::vector<std::string> args = {"-of",
                                         "MEM",
                                         "-t_srs",
                                         "EPSG:3857",
                                         "-te",
                                         std::to_string(x0),
                                         std::to_string(y1),
                                         std::to_string(x1),
                                         std::to_string(y0),
                                         "-ts",
                                         std::to_string(w),
                                         std::to_string(h),
                                         "-r",
                                         "average",
                                         "-ot",
                                         "Byte"};
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  std::unique_ptr<GDALWarpAppOptions, decltype(&GDALWarpAppOptionsFree)> opt(
      GDALWarpAppOptionsNew(argv.data(), nullptr), GDALWarpAppOptionsFree);
  GDALDatasetH in = src.get();
  int usage_error = 0;
  Dataset out(static_cast<GDALDataset*>(GDALWarp("", nullptr, 1, &in, opt.get(), &usage_error)));
  if (!out) return GdalFailure("warping the background " + path);
  const int bands = out->GetRasterCount();
  std::vector<cv::Mat> bgr(3);
  for (int c = 0; c < 3; ++c) {
    // One band: grey. Three or more (NAIP has four): the first three as RGB.
    GDALRasterBand* b = out->GetRasterBand(bands >= 3 ? c + 1 : 1);
    cv::Mat& ch = bgr[2 - c];  // OpenCV is BGR
    ch.create(h, w, CV_8UC1);
    if (b->RasterIO(GF_Read, 0, 0, w, h, ch.data, w, h, GDT_Byte, 0, 0, nullptr) != CE_None)
      return GdalFailure("reading the warped background");
  }
  cv::Mat img;
  cv::merge(bgr, img);
  return img;
}

}  // namespace

common::Status RenderCoveragePng(const std::string& path, const CoverageLayers& in,
                                 const std::string& background, int max_side_px) {
  if (in.tiles.empty()) return common::InvalidArgument("no tiles to draw");
  const int z = in.tiles.front().tile.z;
  const double n = std::ldexp(1.0, z);
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;  // tile units
  int64_t most = 1;
  for (const auto& t : in.tiles) {
    x0 = std::min<double>(x0, t.tile.x), x1 = std::max<double>(x1, t.tile.x + 1.0);
    y0 = std::min<double>(y0, t.tile.y), y1 = std::max<double>(y1, t.tile.y + 1.0);
    most = std::max(most, t.landmarks);
  }
  const double px = std::clamp(max_side_px / std::max(x1 - x0, y1 - y0), 1.0, 256.0);
  const int w = std::max(1, static_cast<int>(std::lround((x1 - x0) * px)));
  const int h = std::max(1, static_cast<int>(std::lround((y1 - y0) * px)));
  const int legend = 46;
  cv::Mat map(h, w, CV_8UC3, cv::Scalar(40, 40, 40));
  if (!background.empty()) {
    NAVMARK_ASSIGN_OR_RETURN(
        cv::Mat bg, WarpBackground(background, MercatorX(x0, n), MercatorY(y0, n), MercatorX(x1, n),
                                   MercatorY(y1, n), w, h));
    map = bg;
  }
  auto to_px = [&](const LonLat& p) {
    const auto [tx, ty] = common::TileCoordinates(p.first, p.second, z);
    return cv::Point2d((tx - x0) * px, (ty - y0) * px);
  };
  // Tiles: red below the usable count, green above it (brighter with more landmarks), grey
  // when empty; blended over the background.
  cv::Mat overlay = map.clone();
  for (const auto& t : in.tiles) {
    const cv::Rect r(static_cast<int>(std::lround((t.tile.x - x0) * px)),
                     static_cast<int>(std::lround((t.tile.y - y0) * px)),
                     std::max(1, static_cast<int>(std::lround(px))),
                     std::max(1, static_cast<int>(std::lround(px))));
    cv::Scalar colour(90, 90, 90);
    if (t.landmarks > 0 && !t.usable) colour = cv::Scalar(40, 40, 220);
    if (t.usable) {
      const double v =
          std::log1p(static_cast<double>(t.landmarks)) / std::log1p(static_cast<double>(most));
      colour = cv::Scalar(40, 110 + 145 * v, 40);
    }
    cv::rectangle(overlay, r, colour, cv::FILLED);
  }
  cv::addWeighted(overlay, background.empty() ? 1.0 : 0.45, map, background.empty() ? 0.0 : 0.55, 0,
                  map);
  if (px >= 6) {  // tile edges, when tiles are big enough to see them
    for (const auto& t : in.tiles) {
      const cv::Rect r(static_cast<int>(std::lround((t.tile.x - x0) * px)),
                       static_cast<int>(std::lround((t.tile.y - y0) * px)),
                       static_cast<int>(std::lround(px)), static_cast<int>(std::lround(px)));
      cv::rectangle(map, r, cv::Scalar(20, 20, 20), 1);
    }
  }
  const int aa = cv::LINE_AA;
  for (const auto& f : in.footprints) {
    std::vector<cv::Point> ring;
    for (const auto& c : f.corners) ring.push_back(to_px(c));
    cv::polylines(map, ring, true, f.blind ? cv::Scalar(0, 0, 255) : cv::Scalar(255, 255, 255),
                  f.blind ? 2 : 1, aa);
  }
  if (in.corridor.size() >= 2) {
    std::vector<cv::Point> line;
    for (const auto& p : in.corridor) line.push_back(to_px(p));
    cv::polylines(map, line, false, cv::Scalar(255, 200, 0), 2, aa);
  }
  // Legend below the map.
  cv::Mat out(h + legend, std::max(w, 620), CV_8UC3, cv::Scalar(255, 255, 255));
  map.copyTo(out(cv::Rect(0, 0, w, h)));
  int64_t blind_tiles = 0, blind_fp = 0;
  for (const auto& t : in.tiles) blind_tiles += !t.usable;
  for (const auto& f : in.footprints) blind_fp += f.blind;
  const std::string l1 = "z" + std::to_string(z) +
                         " tiles: green >= " + std::to_string(in.usable_count) +
                         " usable landmarks, red fewer, grey none";
  std::string l2 = std::to_string(blind_tiles) + " of " + std::to_string(in.tiles.size()) +
                   " tiles below the usable count";
  if (!in.footprints.empty()) {
    l2 += "; " + std::to_string(blind_fp) + " of " + std::to_string(in.footprints.size()) +
          " footprints blind (red outline)";
  }
  cv::putText(out, l1, {6, h + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, aa);
  cv::putText(out, l2, {6, h + 38}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, aa);
  const fs::path tmp = path + ".partial.png";
  if (!cv::imwrite(tmp.string(), out)) return common::Internal("cannot write " + path);
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) return common::Internal("cannot write " + path + ": " + ec.message());
  return common::OkStatus();
}

}  // namespace navmark::plan
