// The on-board fine-tracking loop for one frame: the tiles the INS prior's footprint (plus its
// uncertainty) covers, read from the tile cache alone; the landmarks' scale window (§5.5.5);
// BRISK keypoints of the frame, the j strongest after scale filtering; then TrackFrame.
#pragma once

#include <map>
#include <opencv2/core.hpp>
#include <vector>

#include "client/pose/fine_tracker.h"
#include "client/tile_cache.h"
#include "common/descriptor_kind.h"
#include "common/tiles.h"

namespace navmark::client::pose {

struct LocatorOptions {
  TrackerOptions tracker;
  int zoom = 15;                // of the preloaded tiles
  v1::TileQuery query;          // as preloaded (kind, k, scale window, NavRank floor)
  int max_keypoints = 5000;     // j
  int max_landmarks = 10000;    // k, best NavRank first over the tiles read
  bool scale_filter = true;     // §5.5.5
  double min_keypoint_px = 12;  // BRISK's smallest keypoint
};

struct LocateResult {
  TrackResult track;
  int tiles = 0, tiles_missing = 0;
  int landmarks = 0, keypoints = 0;
  double extract_ms = 0, load_ms = 0;
};

// A frame's keypoints and descriptors, by the detector the database was built with (BRISK,
// ORB or AKAZE, with ingest's settings), detected once and shared by the wide-area search and
// fine tracking.
struct FrameFeatures {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  double extract_ms = 0;
};
// SIFT is not matched on board (its descriptors are float): it returns no keypoints.
FrameFeatures DetectFeatures(const cv::Mat& grey,
                             common::DescriptorKind kind = common::DescriptorKind::kBrisk,
                             int max_features = 5000);

class OnboardLocator {
 public:
  OnboardLocator(TileCache* cache, common::PinholeIntrinsics camera, common::CameraMount mount,
                 LocatorOptions options);
  // `grey` is the 8-bit frame.
  common::StatusOr<LocateResult> Locate(const cv::Mat& grey, const PosePrior& prior);
  common::StatusOr<LocateResult> Locate(const FrameFeatures& features, const PosePrior& prior);

 private:
  common::StatusOr<const v1::LandmarkColumns*> Tile(const common::TileId& t);
  TileCache* cache_;
  common::PinholeIntrinsics camera_;
  common::CameraMount mount_;
  LocatorOptions o_;
  std::map<uint64_t, std::optional<v1::LandmarkColumns>> tiles_;  // decoded, by packed id
};

}  // namespace navmark::client::pose
