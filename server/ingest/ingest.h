// Ingestion (§3.4): a georeferenced orthoimage (+ optional DEM) becomes landmarks in the store.
// One source is one transaction: an interrupted or failed ingest leaves nothing behind, and
// ingesting the same file with the same settings again is a no-op.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <optional>
#include <string>

#include "common/descriptor_kind.h"
#include "common/navrank.h"
#include "features/template_patch.h"
#include "server/store/connection.h"

namespace navmark::server::ingest {

struct IngestOptions {
  std::string raster;           // any GDAL-readable georeferenced raster
  std::string dem;              // optional; heights above MSL, any CRS
  double terrain_height_m = 0;  // MSL height used when there is no DEM
  common::DescriptorKind kind = common::DescriptorKind::kBrisk;
  features::TemplateOptions templates;  // for kind kTemplate
  // Density control: the detector's threshold sets how many keypoints are found, and
  // `max_per_tile` keeps only the strongest of each base tile, so busy ground does not crowd
  // the store while texture-poor ground keeps all it has. 0 and -1 take the kind's defaults
  // (DefaultIngestThreshold, DefaultMaxPerTile); a cap of 0 keeps every landmark.
  double detector_threshold = 0;
  int max_per_tile = -1;
  int band = 0;                  // 1-based; 0 = automatic (see ImageSource)
  int block_size = 2048;         // pixels per block side
  int overlap = 96;              // pixels read beyond each block edge
  double georef_sigma_m = 0;     // stated 1-sigma horizontal error of the orthoimage
  double dem_sigma_m = 5;        // 1-sigma vertical error of the DEM
  double terrain_sigma_m = 30;   // 1-sigma vertical error of the constant terrain height
  std::string geoid;             // empty: EGM96 from PROJ's data
  std::string acquisition_date;  // optional, YYYY-MM-DD
  // Added to every landmark's position (m north, east, down, in its local frame): a source whose
  // georeference is off by a known vector, to measure bias estimation against (§5.5.2).
  Eigen::Vector3d offset_ned = Eigen::Vector3d::Zero();
  common::NavRankThresholds thresholds;
  bool progress = false;                  // draw a progress bar on stderr
  int64_t rebuild_indexes_from = 100000;  // see store::WriterOptions
  // Called after each block is written to the staging table; a non-OK status aborts the
  // ingest (and rolls it back). Lets callers cancel, and tests inject faults.
  std::function<common::Status(int blocks_done)> after_block;
};

struct IngestReport {
  int source_id = 0;
  bool already_present = false;  // same content and settings were ingested before
  int64_t landmarks = 0;
  int64_t dropped_no_height = 0;  // keypoints where the DEM had no data
  int64_t dropped_by_cap = 0;     // weaker keypoints beyond max_per_tile in their base tile
  int blocks = 0;
  int width = 0, height = 0;
  double gsd_m = 0;
  double max_response = 0;       // r_max used for NavRank (eq. 80)
  int64_t rescaled = 0;          // landmarks of earlier sources re-ranked for a new r_max
  bool rebuilt_indexes = false;  // first large load: indexes built after the insert
  std::string crs_name, band_description, height_source;
  double extract_seconds = 0;  // reading, detection, geodesy
  double write_seconds = 0;    // COPY, insert into landmarks, commit
  double total_seconds = 0;
};

// Ingest's detection threshold for `kind`, chosen by measurement for BRISK (scripts/
// density_matrix.sh over every pair of NAIP years, docs/operator.md, "Density"): 10, a third of
// OpenCV's 30, which the 5 m imagery needs to give a tile enough landmarks. Other kinds: OpenCV's.
double DefaultIngestThreshold(common::DescriptorKind kind);
// Ingest's cap per base tile for `kind`: 600 for BRISK (with threshold 10 it kept 98 % of the
// uncapped fixes with 65 % of the landmarks); 0 (none) for the others.
int DefaultMaxPerTile(common::DescriptorKind kind);

// Checks the options a person typed before any work starts.
common::Status ValidateOptions(const IngestOptions& options);

common::StatusOr<IngestReport> Ingest(store::Connection& conn, const IngestOptions& options);

}  // namespace navmark::server::ingest
