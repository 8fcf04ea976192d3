// Fine tracking of one frame from the tile cache (dissertation ch. V): the tiles the INS
// prior's footprint (plus its uncertainty) covers, read from the cache alone; the landmarks'
// scale window (§5.5.5); the frame's j strongest keypoints not finer than the database; then
// track::TrackFrame. Template landmarks go to track::TrackFrameByTemplates with the frame.
#pragma once

#include <optional>
#include <vector>

#include "client/cache/cached_landmarks.h"
#include "client/cache/tile_cache.h"
#include "client/match/scale_filter.h"
#include "client/track/fine_tracker.h"
#include "client/track/landmark_residuals.h"
#include "client/track/template_tracker.h"
#include "common/camera.h"
#include "common/tiles.h"
#include "features/feature_detector.h"

namespace navmark::client::track {

struct LocatorOptions {
  TrackerOptions tracker;
  track::TemplateTrackerOptions templates;  // when the query's kind is template
  int zoom = 15;                            // of the preloaded tiles
  v1::TileQuery query;                      // as preloaded (kind, k, scale window, NavRank floor)
  int max_keypoints = 5000;                 // j
  int max_landmarks = 10000;                // k, best NavRank first over the tiles read
  bool scale_filter = true;                 // §5.5.5
  double min_keypoint_px = 12;              // BRISK's smallest keypoint
  // Each landmark moved by what the flight's earlier fixes learned of it (landmark_residuals.h).
  bool learn_residuals = true;
  // With learning on, the fixes' map sigma (TrackerOptions::map_sigma_m, the map's offset
  // shared under the footprint) once the flight has learned its landmarks' spread tau (what
  // repeats of their residuals, per axis): this many times tau; tracker.map_sigma_m until
  // then. 0: tracker.map_sigma_m throughout. Why and how it was measured: docs/aircraft.md,
  // "The map's error learned along the flight".
  double map_sigma_per_spread = 0.3;
};

struct LocateResult {
  TrackResult track;
  int tiles = 0, tiles_missing = 0;
  int landmarks = 0, keypoints = 0;
  double extract_ms = 0, load_ms = 0;
  double terrain_m = 0;  // the terrain height the frame was located over (the landmarks')
};

class OnboardLocator {
 public:
  OnboardLocator(cache::TileCache* cache, common::PinholeIntrinsics camera,
                 common::CameraMount mount, LocatorOptions options);
  // One frame's features (detected with the database's kind) from the prior. Errors only when
  // the cache cannot be read; a frame that cannot be fixed says why in track.reason.
  common::StatusOr<LocateResult> Locate(const features::FrameFeatures& features,
                                        const PosePrior& prior);
  // Cache entries that failed their checksum (cache/cached_landmarks.h: the rule).
  const std::vector<common::TileId>& damaged_tiles() const { return tiles_.damaged(); }
  const LocatorOptions& options() const { return o_; }
  // The map sigma the flight has learned (map_sigma_per_spread times its landmarks' spread;
  // m per axis), once it has; the fixes carry it.
  std::optional<double> learned_map_sigma() const;
  // The landmarks' spread the flight has learned (what repeats of their misses, m per axis),
  // once it has: the templates' noise floor follows it (TemplateNoiseFloor).
  std::optional<double> learned_spread() const;

 private:
  // How far from the aircraft the frame can see the ground (m): the image diagonal's ground
  // half-extent at `agl`, tilted by the mount, plus 3 sigma of the prior position.
  double FootprintReach(double agl, const PosePrior& prior) const;
  // The tracker's options with the map sigma the flight has learned (map_sigma_per_spread).
  TrackerOptions TrackerForThisFrame() const;
  // The landmarks of the tiles from `nw` to `se` within the scale window (with the filter on),
  // the best `max_landmarks` by NavRank; counts tiles into `out`, and the finest scale kept.
  common::StatusOr<match::Landmarks> GatherLandmarks(const common::TileId& nw,
                                                     const common::TileId& se, bool scale_filter,
                                                     const match::ScaleWindow& window,
                                                     LocateResult* out, double* db_min_scale);
  cache::CachedLandmarks tiles_;
  match::TemplateChannelCache template_channels_;
  LandmarkResiduals residuals_;
  common::PinholeIntrinsics camera_;
  common::CameraMount mount_;
  LocatorOptions o_;
};

}  // namespace navmark::client::track
