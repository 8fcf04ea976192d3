#include "server/ingest/ingest.h"

#include <gdal_priv.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "common/geodesy.h"
#include "common/log.h"
#include "common/number_text.h"
#include "common/progress.h"
#include "common/stopwatch.h"
#include "common/tiles.h"
#include "digest/sha256.h"
#include "features/feature_detector.h"
#include "geodata/dem.h"
#include "geodata/gdal_util.h"
#include "geodata/geoid.h"
#include "geodata/image_source.h"
#include "geodata/raster_georef.h"
#include "server/ingest/block_grid.h"
#include "server/store/landmark_writer.h"
#include "server/store/reference_sources.h"

namespace navmark::server::ingest {
namespace fs = std::filesystem;
using common::Status;
using common::StatusOr;

namespace {

using common::ExactText;

// Bumped when ingestion would produce different landmarks from the same input.
constexpr int kIngestAlgorithmVersion = 1;  // 1: blocks with owned cores, twins dropped
// BRISK and ORB: 2, their keypoints where they are (features/feature_detector.cc: BRISK's
// pyramid padded to whole layers, ORB's levels mapped by pixel centres; 1 put them up to half a
// pixel and more left of and above).
constexpr int kBriskOrbIngestVersion = 2;
// Templates: 2, placed by their resampling's own scale (1 drifted up to a pixel across a block
// whose GSD was a hair off the template's). AKAZE's keypoints are as version 1 placed them.
constexpr int kTemplateIngestVersion = 2;

struct OpenedDataset {
  std::unique_ptr<GDALDataset> ds;
};

StatusOr<OpenedDataset> OpenRaster(const std::string& path) {
  GDALAllRegister();
  // Ingest reads; it must not leave .aux.xml statistics files beside the user's rasters
  // (GDAL's PAM would, when it computes band statistics).
  CPLSetConfigOption("GDAL_PAM_ENABLED", "NO");
  // Each block is read once (its overlap twice): a large block cache only grows memory.
  GDALSetCacheMax64(int64_t{64} << 20);
  geodata::QuietGdalErrors quiet;
  if (!fs::exists(path)) return common::NotFound("raster '" + path + "' does not exist");
  OpenedDataset o;
  o.ds.reset(static_cast<GDALDataset*>(
      GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr, nullptr)));
  if (!o.ds) {
    return common::InvalidArgument("cannot open '" + path +
                                   "' as a raster: " + geodata::LastGdalError() +
                                   " (is it an image GDAL can read, and complete?)");
  }
  return o;
}

// SHA-256 over every file of the dataset (a GeoTIFF is one; ENVI or VRT may be several).
StatusOr<std::string> DatasetFingerprint(GDALDataset& ds, const std::string& path) {
  digest::Sha256 h;
  char** files = ds.GetFileList();
  std::vector<std::string> list;
  for (char** f = files; f && *f; ++f) {
    // Sidecar statistics (PAM) describe the file, they are not its content.
    if (!std::string_view(*f).ends_with(".aux.xml")) list.emplace_back(*f);
  }
  CSLDestroy(files);
  if (list.empty()) list.push_back(path);
  std::sort(list.begin(), list.end());
  for (const auto& f : list) {
    NAVMARK_ASSIGN_OR_RETURN(auto sum, digest::Sha256File(f));
    h.Update(fs::path(f).filename().string());
    h.Update(sum);
  }
  return h.HexDigest();
}

std::string RingWkt(const std::vector<std::pair<double, double>>& ring) {
  std::string w = "POLYGON((";
  for (size_t i = 0; i < ring.size(); ++i) {
    w += (i ? "," : "") + ExactText(ring[i].first) + " " + ExactText(ring[i].second);
  }
  return w + "))";
}

// Drops keypoints the detector reported twice (BRISK does, from neighbouring layers): same
// place within 0.1 px, same size within 1 %, same angle within 1 degree. Twins are useless for
// navigation and harmful to matching: the 2-NN ratio test fails when d0 ~ d1. Keeps the
// stronger of each pair. `idx` indexes `kps`; returns the survivors.
std::vector<int> DropTwins(const std::vector<cv::KeyPoint>& kps, std::vector<int> idx) {
  std::sort(idx.begin(), idx.end(), [&](int a, int b) { return kps[a].pt.x < kps[b].pt.x; });
  std::vector<bool> dead(idx.size(), false);
  for (size_t i = 0; i < idx.size(); ++i) {
    if (dead[i]) continue;
    const cv::KeyPoint& a = kps[idx[i]];
    for (size_t j = i + 1; j < idx.size() && kps[idx[j]].pt.x - a.pt.x < 0.1f; ++j) {
      const cv::KeyPoint& b = kps[idx[j]];
      float dangle = std::abs(a.angle - b.angle);
      dangle = std::min(dangle, 360.0f - dangle);
      if (!dead[j] && std::abs(a.pt.y - b.pt.y) < 0.1f &&
          std::abs(a.size - b.size) < 0.01f * a.size && dangle < 1.0f) {
        if (b.response > a.response) {
          dead[i] = true;
          break;
        }
        dead[j] = true;
      }
    }
  }
  std::vector<int> out;
  for (size_t i = 0; i < idx.size(); ++i) {
    if (!dead[i]) out.push_back(idx[i]);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

double DefaultIngestThreshold(common::DescriptorKind kind) {
  return kind == common::DescriptorKind::kBrisk ? 10 : features::DefaultThreshold(kind);
}

int DefaultMaxPerTile(common::DescriptorKind kind) {
  return kind == common::DescriptorKind::kBrisk ? 600 : 0;
}

namespace {
double ThresholdOf(const IngestOptions& o) {
  return o.detector_threshold != 0 ? o.detector_threshold : DefaultIngestThreshold(o.kind);
}
int CapOf(const IngestOptions& o) {
  return o.max_per_tile >= 0 ? o.max_per_tile : DefaultMaxPerTile(o.kind);
}
}  // namespace

Status ValidateOptions(const IngestOptions& o) {
  if (o.raster.empty())
    return common::InvalidArgument("no raster given: name the orthoimage to ingest");
  if (o.block_size < 256 || o.block_size > 16384) {
    return common::InvalidArgument("block size " + std::to_string(o.block_size) +
                                   " px is outside 256-16384");
  }
  if (o.overlap < 32 || o.overlap > o.block_size / 2) {
    return common::InvalidArgument("overlap " + std::to_string(o.overlap) +
                                   " px must be at least 32 (a keypoint's neighbourhood) and at "
                                   "most half the block size");
  }
  for (double v : {o.georef_sigma_m, o.dem_sigma_m, o.terrain_sigma_m}) {
    if (!std::isfinite(v) || v < 0)
      return common::InvalidArgument("sigmas must be finite and >= 0");
  }
  if (!std::isfinite(o.terrain_height_m) || std::abs(o.terrain_height_m) > 10000) {
    return common::InvalidArgument("terrain height " + ExactText(o.terrain_height_m) +
                                   " m is not a plausible height above sea level");
  }
  if (!o.acquisition_date.empty()) {
    int y, m, d;
    if (std::sscanf(o.acquisition_date.c_str(), "%4d-%2d-%2d", &y, &m, &d) != 3 || m < 1 ||
        m > 12 || d < 1 || d > 31 || o.acquisition_date.size() != 10) {
      return common::InvalidArgument("acquisition date '" + o.acquisition_date +
                                     "' must be YYYY-MM-DD");
    }
  }
  if (o.kind == common::DescriptorKind::kTemplate) NAVMARK_RETURN_IF_ERROR(o.templates.Validate());
  NAVMARK_RETURN_IF_ERROR(features::ValidateThreshold(o.kind, o.detector_threshold));
  if (o.max_per_tile < -1 || o.max_per_tile > 10000000) {
    return common::InvalidArgument("--max-per-tile " + std::to_string(o.max_per_tile) +
                                   " must be 0 (no cap) or a count up to 10,000,000");
  }
  return o.thresholds.Validate();
}

namespace {

// Everything ingest reads, opened and checked before the database is touched.
struct Inputs {
  OpenedDataset raster;
  geodata::RasterGeoreference geo;
  geodata::ImageSource image;
  geodata::GeoidGrid geoid;
  std::unique_ptr<geodata::Dem> dem;
  std::string dem_sha;
  std::vector<std::pair<double, double>> ring;  // the footprint, (lon, lat)
};

StatusOr<Inputs> OpenInputs(const IngestOptions& o, IngestReport* rep) {
  NAVMARK_ASSIGN_OR_RETURN(auto raster, OpenRaster(o.raster));
  GDALDataset& ds = *raster.ds;
  NAVMARK_ASSIGN_OR_RETURN(auto geo,
                           geodata::RasterGeoreference::FromDataset(ds, "'" + o.raster + "'"));
  NAVMARK_ASSIGN_OR_RETURN(auto image,
                           geodata::ImageSource::Open(ds, o.band, "'" + o.raster + "'"));
  NAVMARK_ASSIGN_OR_RETURN(auto geoid, geodata::GeoidGrid::Load(o.geoid));
  Inputs in{std::move(raster), std::move(geo), std::move(image), std::move(geoid), nullptr, "", {}};
  if (!o.dem.empty()) {
    NAVMARK_ASSIGN_OR_RETURN(in.dem, geodata::Dem::Open(o.dem));
    NAVMARK_ASSIGN_OR_RETURN(in.dem_sha, digest::Sha256File(o.dem));
  }
  NAVMARK_ASSIGN_OR_RETURN(in.ring, in.geo.Footprint(16));
  if (in.dem) {
    // The DEM must cover the whole image.
    std::vector<double> lon, lat, h;
    std::vector<bool> valid;
    for (const auto& [x, y] : in.ring) lon.push_back(x), lat.push_back(y);
    NAVMARK_RETURN_IF_ERROR(in.dem->Sample(lon, lat, &h, &valid, /*outside_is_error=*/true));
  }
  rep->width = in.geo.width();
  rep->height = in.geo.height();
  rep->crs_name = in.geo.crs_name();
  rep->band_description = in.image.description();
  NAVMARK_ASSIGN_OR_RETURN(rep->gsd_m, in.geo.GsdAt(in.geo.width() / 2.0, in.geo.height() / 2.0));
  rep->height_source =
      in.dem ? "DEM " + o.dem + " + EGM96"
             : "constant terrain " + ExactText(o.terrain_height_m) + " m MSL + EGM96 (no DEM)";
  return in;
}

// The settings that make the landmarks what they are: with the content's fingerprint, the
// identity of a source (the same image with the same settings is not ingested twice).
std::string SettingsText(const IngestOptions& o, const Inputs& in, double gsd_m) {
  const bool dem = in.dem != nullptr;
  nlohmann::json settings = {
      {"algorithm_version",
       o.kind == common::DescriptorKind::kTemplate ? kTemplateIngestVersion
       : o.kind == common::DescriptorKind::kBrisk || o.kind == common::DescriptorKind::kOrb
           ? kBriskOrbIngestVersion
           : kIngestAlgorithmVersion},
      {"descriptor", std::string(common::Name(o.kind))},
      {"bands", in.image.bands()},
      {"block_size", o.block_size},
      {"overlap", o.overlap},
      {"dem_sha256", in.dem_sha},
      {"terrain_height_m", dem ? 0.0 : o.terrain_height_m},
      {"georef_sigma_m", o.georef_sigma_m},
      {"vertical_sigma_m", dem ? o.dem_sigma_m : o.terrain_sigma_m},
      {"geoid", fs::path(in.geoid.path()).filename().string()},
      {"navrank",
       {o.thresholds.tau_r0, o.thresholds.tau_r1, o.thresholds.tau_r2, o.thresholds.tau_max}},
      {"opencv", CV_VERSION},
  };
  // Only when set, so that a source ingested without them keeps its identity.
  // OpenCV's threshold and no cap are how sources were ingested before these settings existed.
  // (Templates have no threshold: ValidateThreshold refuses one, and theirs is 0.)
  if (ThresholdOf(o) != features::DefaultThreshold(o.kind)) {
    settings["detector_threshold"] = ThresholdOf(o);
  }
  if (CapOf(o) > 0) settings["max_per_tile"] = CapOf(o);
  if (!o.offset_ned.isZero()) {
    settings["offset_ned_m"] = {o.offset_ned.x(), o.offset_ned.y(), o.offset_ned.z()};
  }
  if (o.kind == common::DescriptorKind::kTemplate) {
    settings["template"] = {
        {"gsd_m", features::TemplateGsd(o.templates, gsd_m)},
        {"spacing_m", o.templates.spacing_m > 0 ? o.templates.spacing_m
                                                : features::kTemplateSide / 2 *
                                                      features::TemplateGsd(o.templates, gsd_m)},
        {"min_structure", o.templates.min_structure}};
  }
  return settings.dump();
}

// One block (§3.4): its keypoints, the ones it owns once each, placed on the ground with
// their heights (eq. 74) and staged in the writer. Adds its seconds to `extract_s`, `write_s`.
Status IngestBlock(const Block& b, const IngestOptions& o, const Inputs& in, int base_zoom,
                   features::FeatureDetector* detector, store::LandmarkWriter& writer,
                   IngestReport* rep, double* extract_s, double* write_s) {
  const common::Stopwatch t_ex;
  cv::Mat grey, mask, desc;
  std::vector<cv::KeyPoint> kps;
  NAVMARK_RETURN_IF_ERROR(in.image.Read(b.read, &grey, &mask));
  NAVMARK_ASSIGN_OR_RETURN(const double gsd, in.geo.GsdAt(b.core.x0 + b.core.width / 2.0,
                                                          b.core.y0 + b.core.height / 2.0));
  if (detector) {
    NAVMARK_RETURN_IF_ERROR(detector->DetectAndDescribe(grey, mask, &kps, &desc));
  } else {
    NAVMARK_RETURN_IF_ERROR(features::ExtractTemplates(grey, mask, gsd, o.templates, &kps, &desc)
                                .WithContext("'" + o.raster + "'"));
  }
  // Keep the keypoints this block owns, once each; positions in GDAL pixel coordinates.
  std::vector<int> owned;
  for (int i = 0; i < static_cast<int>(kps.size()); ++i) {
    if (b.Owns(b.read.x0 + kps[i].pt.x, b.read.y0 + kps[i].pt.y)) owned.push_back(i);
  }
  const std::vector<int> keep = DropTwins(kps, std::move(owned));
  std::vector<double> px, py, angle;
  for (int i : keep) {
    px.push_back(b.read.x0 + kps[i].pt.x + 0.5), py.push_back(b.read.y0 + kps[i].pt.y + 0.5);
    angle.push_back(kps[i].angle >= 0 ? kps[i].angle : 0.0);
  }
  const size_t n = keep.size();
  std::vector<double> lon, lat, orient, h(n, o.terrain_height_m);
  NAVMARK_RETURN_IF_ERROR(in.geo.PlaceKeypoints(px, py, angle, &lon, &lat, &orient));
  std::vector<bool> valid(n, true);
  if (in.dem) {
    NAVMARK_RETURN_IF_ERROR(in.dem->Sample(lon, lat, &h, &valid, /*outside_is_error=*/false));
  }
  const double sigma_h = std::hypot(0.5 * gsd, o.georef_sigma_m);
  const double sigma_v = in.dem ? o.dem_sigma_m : o.terrain_sigma_m;
  *extract_s += t_ex.Seconds();

  const common::Stopwatch t_wr;
  for (size_t k = 0; k < n; ++k) {
    if (!valid[k]) {
      ++rep->dropped_no_height;
      continue;
    }
    const cv::KeyPoint& kp = kps[keep[k]];
    double height = h[k] + in.geoid.Undulation(lat[k], lon[k]);  // eq. 74
    if (!o.offset_ned.isZero()) {
      const common::Geodetic p{common::DegToRad(lat[k]), common::DegToRad(lon[k]), height};
      const common::Geodetic q = common::LocalNed(p).FromNed(o.offset_ned);
      lat[k] = common::RadToDeg(q.lat);
      lon[k] = common::RadToDeg(q.lon);
      height = q.height;
    }
    auto tile = common::TileForLonLat(lon[k], lat[k], base_zoom);
    if (!tile.ok()) return tile.status().WithContext("a keypoint of '" + o.raster + "'");
    const double scale = std::max(kp.size * gsd, 1e-3);
    writer.Add({lon[k], lat[k], height, static_cast<float>(sigma_h), static_cast<float>(sigma_v),
                static_cast<int64_t>(common::PackTileId(*tile)), static_cast<float>(scale),
                static_cast<float>(orient[k]), kp.response, desc.ptr(keep[k])});
  }
  NAVMARK_RETURN_IF_ERROR(writer.MaybeFlush());
  *write_s += t_wr.Seconds();
  return common::OkStatus();
}

// The source's row in the store.
store::NewSource SourceRecord(const IngestOptions& o, const Inputs& in, double gsd_m,
                              const std::string& content_sha, const std::string& settings_text) {
  store::NewSource src;
  src.path = fs::absolute(o.raster).lexically_normal().string();
  src.content_sha256 = content_sha;
  src.settings_sha256 = digest::Sha256Hex(settings_text);
  src.settings_json = settings_text;
  src.kind = o.kind;
  src.crs_name = in.geo.crs_name();
  src.crs_wkt = in.geo.crs_wkt();
  src.gsd_m = gsd_m;
  src.width_px = in.geo.width();
  src.height_px = in.geo.height();
  src.footprint_wkt = RingWkt(in.ring);
  src.acquisition_date = o.acquisition_date;
  return src;
}

// The source's blocks: a template must fit in its block's overlap, as a keypoint's
// neighbourhood does.
std::vector<Block> SourceBlocks(const IngestOptions& o, const Inputs& in, double gsd_m) {
  const int overlap =
      o.kind == common::DescriptorKind::kTemplate
          ? std::max(o.overlap, int(std::ceil(features::kTemplateSide / 2.0 *
                                              features::TemplateGsd(o.templates, gsd_m) / gsd_m)) +
                                    8)
          : o.overlap;
  return MakeBlockGrid(in.geo.width(), in.geo.height(), std::max(o.block_size, 4 * overlap),
                       overlap);
}

// Every block's landmarks into the writer, the progress bar counting them.
Status IngestBlocks(const std::vector<Block>& blocks, const IngestOptions& o, const Inputs& in,
                    int base_zoom, store::LandmarkWriter& writer, common::ProgressBar* bar,
                    IngestReport* rep, double* extract_s, double* write_s) {
  // One template GSD for the whole source, however its blocks' GSD varies.
  IngestOptions block_options = o;
  block_options.templates.gsd_m = features::TemplateGsd(o.templates, rep->gsd_m);
  std::optional<features::FeatureDetector> detector;
  if (o.kind != common::DescriptorKind::kTemplate) {
    NAVMARK_ASSIGN_OR_RETURN(
        detector, features::FeatureDetector::Create(o.kind, o.block_size * o.block_size / 100,
                                                    ThresholdOf(o)));
  }
  for (size_t bi = 0; bi < blocks.size(); ++bi) {
    NAVMARK_RETURN_IF_ERROR(IngestBlock(blocks[bi], block_options, in, base_zoom,
                                        detector ? &*detector : nullptr, writer, rep, extract_s,
                                        write_s));
    bar->Update(static_cast<int64_t>(bi + 1), std::to_string(writer.staged()) + " landmarks");
    if (o.after_block) NAVMARK_RETURN_IF_ERROR(o.after_block(static_cast<int>(bi + 1)));
  }
  return common::OkStatus();
}

}  // namespace

StatusOr<IngestReport> Ingest(store::Connection& conn, const IngestOptions& o) {
  const common::Stopwatch t_start;
  NAVMARK_RETURN_IF_ERROR(ValidateOptions(o));
  IngestReport rep;
  NAVMARK_ASSIGN_OR_RETURN(const Inputs in, OpenInputs(o, &rep));
  NAVMARK_ASSIGN_OR_RETURN(const std::string content_sha,
                           DatasetFingerprint(*in.raster.ds, o.raster));
  const std::string settings_text = SettingsText(o, in, rep.gsd_m);
  const std::string settings_sha = digest::Sha256Hex(settings_text);
  auto existing = [&]() -> StatusOr<int> {
    NAVMARK_ASSIGN_OR_RETURN(auto found, store::FindSource(conn, content_sha, settings_sha));
    if (!found) return 0;
    rep.landmarks = found->landmarks;
    return found->id;
  };
  NAVMARK_ASSIGN_OR_RETURN(int prior, existing());
  if (prior) {
    rep.source_id = prior;
    rep.already_present = true;
    rep.total_seconds = t_start.Seconds();
    return rep;
  }
  NAVMARK_ASSIGN_OR_RETURN(const int base_zoom, store::BaseZoom(conn));

  // ---- One transaction for the whole source. ----
  store::Transaction tx(conn);
  NAVMARK_RETURN_IF_ERROR(tx.Begin());
  double write_s = 0, extract_s = 0;
  const common::Stopwatch t_sql;
  NAVMARK_ASSIGN_OR_RETURN(
      const std::optional<int> inserted,
      store::InsertSource(conn, SourceRecord(o, in, rep.gsd_m, content_sha, settings_text)));
  if (!inserted) {
    // Another ingest of the same source committed while we were getting ready.
    NAVMARK_RETURN_IF_ERROR(tx.Rollback());
    NAVMARK_ASSIGN_OR_RETURN(rep.source_id, existing());
    rep.already_present = true;
    rep.total_seconds = t_start.Seconds();
    return rep;
  }
  rep.source_id = *inserted;
  NAVMARK_ASSIGN_OR_RETURN(
      auto writer, store::LandmarkWriter::Begin(conn, rep.source_id, o.kind,
                                                {o.thresholds, o.rebuild_indexes_from, CapOf(o)}));
  write_s += t_sql.Seconds();

  const bool templates = o.kind == common::DescriptorKind::kTemplate;
  const auto blocks = SourceBlocks(o, in, rep.gsd_m);
  rep.blocks = static_cast<int>(blocks.size());
  common::ProgressBar bar("ingest " + fs::path(o.raster).filename().string(), rep.blocks,
                          o.progress ? stderr : nullptr);
  NAVMARK_RETURN_IF_ERROR(
      IngestBlocks(blocks, o, in, base_zoom, writer, &bar, &rep, &extract_s, &write_s));
  const common::Stopwatch t_fin;
  if (writer.staged() == 0) {
    return common::FailedPrecondition(
        std::string(templates ? "no template could be cut from '"
                              : "no keypoints were found in '") +
        o.raster + "' (" + in.image.description() +
        "): the image may be blank or masked out; try another band (--band) or detector");
  }
  NAVMARK_ASSIGN_OR_RETURN(const auto written, writer.Finish());
  rep.landmarks = written.landmarks;
  rep.dropped_by_cap = written.dropped_by_cap;
  rep.rescaled = written.rescaled;
  rep.max_response = written.max_response;
  rep.rebuilt_indexes = written.rebuilt_indexes;
  NAVMARK_RETURN_IF_ERROR(store::SetSourceLandmarkCount(conn, rep.source_id, rep.landmarks));
  NAVMARK_RETURN_IF_ERROR(tx.Commit());
  write_s += t_fin.Seconds();
  bar.Finish(std::to_string(rep.landmarks) + " landmarks");
  rep.extract_seconds = extract_s;
  rep.write_seconds = write_s;
  rep.total_seconds = t_start.Seconds();
  common::log::Info("ingest.done", {{"source", std::to_string(rep.source_id)},
                                    {"landmarks", std::to_string(rep.landmarks)},
                                    {"seconds", ExactText(rep.total_seconds)}});
  return rep;
}

}  // namespace navmark::server::ingest
