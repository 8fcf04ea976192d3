// navmark ingest RASTER [--dem DEM] ...
#include <cmath>
#include <cstdio>

#include "cli/commands.h"
#include "cli/home.h"
#include "server/ingest/ingest.h"
#include "server/store/migrations.h"

namespace navmark::cli {

namespace {

// --offset-ned N,E,D: metres, each finite, the whole under 10 km.
common::Status ParseOffset(const std::string& text, Eigen::Vector3d* out) {
  double n, e, d;
  char c1, c2, rest;
  if (std::sscanf(text.c_str(), "%lf %c %lf %c %lf %c", &n, &c1, &e, &c2, &d, &rest) != 5 ||
      c1 != ',' || c2 != ',' || !std::isfinite(n + e + d) || std::hypot(n, e, d) > 10000) {
    return Failure(
        "--offset-ned must be north,east,down in metres, each finite and the "
        "whole under 10 km (got '" +
        text + "')");
  }
  *out = {n, e, d};
  return common::OkStatus();
}

// What the ingest wrote.
void PrintReport(const server::ingest::IngestOptions& o, const server::ingest::IngestReport& rep) {
  const double n = static_cast<double>(rep.landmarks);
  std::printf("ingested %s as source #%d\n", o.raster.c_str(), rep.source_id);
  std::printf("  raster    : %d x %d px, %s, GSD %.2f m, %s\n", rep.width, rep.height,
              rep.crs_name.c_str(), rep.gsd_m, rep.band_description.c_str());
  std::printf("  heights   : %s\n", rep.height_source.c_str());
  std::printf("  landmarks : %lld %s in %d block(s)", static_cast<long long>(rep.landmarks),
              std::string(common::Name(o.kind)).c_str(), rep.blocks);
  if (rep.dropped_by_cap) {
    std::printf(", %lld weaker ones beyond --max-per-tile %d left out",
                static_cast<long long>(rep.dropped_by_cap),
                o.max_per_tile >= 0 ? o.max_per_tile : server::ingest::DefaultMaxPerTile(o.kind));
  }
  if (rep.dropped_no_height) {
    std::printf(", %lld dropped where the DEM has no data",
                static_cast<long long>(rep.dropped_no_height));
  }
  std::printf("\n  NavRank   : from response, r_max %.4g (eq. 80, tau_r1 %d .. tau_r2 %d)\n",
              rep.max_response, o.thresholds.tau_r1, o.thresholds.tau_r2);
  if (rep.rebuilt_indexes) {
    std::printf("              first load of an empty store: indexes built after the insert\n");
  }
  if (rep.rescaled) {
    std::printf("              %lld landmarks of earlier sources re-ranked for the new r_max\n",
                static_cast<long long>(rep.rescaled));
  }
  std::printf(
      "  time      : extract %.2f s (%.0f landmarks/s), write %.2f s (%.0f landmarks/s), "
      "total %.2f s\n",
      rep.extract_seconds, n / std::max(rep.extract_seconds, 1e-9), rep.write_seconds,
      n / std::max(rep.write_seconds, 1e-9), rep.total_seconds);
}

// The source into the database (migrated first), one transaction.
common::Status RunIngest(const server::ingest::IngestOptions& o, const std::string& db_url,
                         const std::string& home) {
  auto url = ResolveDatabase(db_url, home);
  if (!url.ok()) return url.status();
  auto conn = server::store::Connection::Open(*url);
  if (!conn.ok()) return conn.status();
  auto mig = server::store::ApplyMigrations(*conn, server::store::BuiltinMigrations());
  if (!mig.ok()) return mig.status();
  auto rep = server::ingest::Ingest(*conn, o);
  if (!rep.ok()) return Failure(rep.status().message() + "\nnothing was written to the database");
  if (rep->already_present) {
    std::printf(
        "already ingested with these settings as source #%d (%lld landmarks): nothing to do\n",
        rep->source_id, static_cast<long long>(rep->landmarks));
    return common::OkStatus();
  }
  PrintReport(o, *rep);
  return common::OkStatus();
}

}  // namespace

void RegisterIngest(CLI::App& app, GlobalFlags& g, Action& action) {
  static server::ingest::IngestOptions o;
  static std::string detector = "brisk", db_url, offset_ned;
  static bool quiet = false;
  CLI::App* cmd = app.add_subcommand(
      "ingest", "turn a georeferenced orthoimage into landmarks (dissertation §3.4)");
  cmd->footer(
      "Reads any GDAL raster in any CRS block by block, detects keypoints, places each on\n"
      "WGS-84 with its height (DEM + EGM96 undulation, eq. 74), absolute scale (size x GSD)\n"
      "and orientation (degrees clockwise from true north), ranks it by response (eq. 80)\n"
      "and writes the whole source in one transaction. Re-running with the same file and\n"
      "settings adds nothing.\n\n"
      "Density: BRISK is detected at threshold 10 (OpenCV's 30 finds ~160 landmarks per km^2\n"
      "in 5 m NAIP) and each base tile keeps its 600 strongest. Over every pair of NAIP\n"
      "years (NIR band, scripts/density_matrix.sh) this fixed 275 of 492 frames against 242\n"
      "at OpenCV's defaults, and NavRank's top 10 % kept 92 % of those fixes against 78 %,\n"
      "for 2.3 times the landmarks. --detector-threshold 30 --max-per-tile 0 ingests as\n"
      "before.\n\n"
      "Detectors: brisk (default), orb, akaze, sift. SURF is not available: it is in OpenCV's\n"
      "non-free module, which Debian's OpenCV does not build.\n"
      "template: 32 x 32 north-up patches at --template-gsd, one per --template-spacing\n"
      "square where the ground has 2-D structure. The aircraft rectifies each frame to the\n"
      "map with its INS attitude and height and correlates oriented gradients, which\n"
      "survive the change of crops and season between the database's year and the flight's.\n\n"
      "Examples:\n"
      "  navmark ingest L7_ETMs.tif --dem olinda_dem_utm25s.tif\n"
      "  navmark ingest naip_2012.tif --terrain-height 480 --detector akaze --date 2012-07-31\n"
      "  navmark ingest naip_2012.tif --terrain-height 480 --detector template --band 4\n"
      "  navmark ingest naip_2012.tif --terrain-height 480 --detector-threshold 10 "
      "--max-per-tile 1500\n"
      "  navmark ingest ortho.tif --db 'host=db.example dbname=navmark user=operator'");
  cmd->add_option("raster", o.raster, "orthoimage (GeoTIFF or any GDAL-readable raster)")
      ->required();
  cmd->add_option("--dem", o.dem, "elevation model, metres above mean sea level, any CRS");
  cmd->add_option("--terrain-height", o.terrain_height_m,
                  "terrain height (m above MSL) used when there is no DEM")
      ->capture_default_str();
  cmd->add_option("--detector", detector,
                  "brisk, orb, akaze, sift, or template (map patches matched by correlation of "
                  "oriented gradients on board: for imagery of another year or season)")
      ->capture_default_str();
  cmd->add_option("--detector-threshold", o.detector_threshold,
                  "detection threshold: BRISK/ORB FAST grey levels, AKAZE response, SIFT "
                  "contrast; lower finds more, weaker keypoints (default: brisk 10, measured; "
                  "orb 20, akaze 0.001, sift 0.04, OpenCV's)");
  cmd->add_option("--max-per-tile", o.max_per_tile,
                  "keep at most this many landmarks, the strongest, in each base tile (zoom 15, "
                  "about 0.7 km^2 at 47 deg N); 0: no cap (default: brisk 600, measured; others "
                  "none)");
  cmd->add_option("--template-gsd", o.templates.gsd_m,
                  "template pixel size, m, about the cameras' ground pixel (for --detector "
                  "template; default: the image's own, at least 4 m)");
  cmd->add_option("--template-spacing", o.templates.spacing_m,
                  "one template per square of this side, m (for --detector template; default: "
                  "half a template, 16 template pixels)");
  cmd->add_option("--band", o.band,
                  "band to detect on, from 1, or 'luminance' (of R,G,B; bands 1-3 when the "
                  "raster labels none) (default: luminance of labelled R,G,B bands, else band 1)")
      ->transform(LuminanceBand());
  cmd->add_option("--block-size", o.block_size, "pixels per block side")->capture_default_str();
  cmd->add_option("--overlap", o.overlap, "pixels read beyond each block edge")
      ->capture_default_str();
  cmd->add_option("--date", o.acquisition_date, "acquisition date of the imagery, YYYY-MM-DD");
  cmd->add_option("--georef-sigma", o.georef_sigma_m,
                  "1-sigma horizontal error of the orthoimage (m)")
      ->capture_default_str();
  cmd->add_option("--dem-sigma", o.dem_sigma_m, "1-sigma vertical error of the DEM (m)")
      ->capture_default_str();
  cmd->add_option("--terrain-sigma", o.terrain_sigma_m,
                  "1-sigma vertical error of --terrain-height (m)")
      ->capture_default_str();
  cmd->add_option("--geoid", o.geoid, "geoid grid (default: EGM96 egm96_15.gtx from PROJ's data)");
  cmd->add_option("--tau-r1", o.thresholds.tau_r1, "NavRank of the weakest keypoint (eq. 80)")
      ->capture_default_str();
  cmd->add_option("--tau-r2", o.thresholds.tau_r2, "NavRank of the strongest keypoint (eq. 80)")
      ->capture_default_str();
  cmd->add_option("--offset-ned", offset_ned,
                  "add N,E,D metres to every landmark's position: a source with a known bias, to "
                  "test a calibration flight's estimate of it (`navmark calibrate`)");
  cmd->add_option("--db", db_url, "libpq connection string (default: the embedded cluster)");
  cmd->add_flag("-q,--quiet", quiet, "no progress bar");
  cmd->callback([&] {
    action = Command([&]() -> common::Status {
      NAVMARK_ASSIGN_OR_RETURN(o.kind, common::ParseDescriptorKind(detector));
      o.progress = !quiet;
      if (!offset_ned.empty()) NAVMARK_RETURN_IF_ERROR(ParseOffset(offset_ned, &o.offset_ned));
      return RunIngest(o, db_url, g.home);
    });
  });
}

}  // namespace navmark::cli
