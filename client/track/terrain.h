// The terrain height on board, where there is no DEM: the mean height of the cached landmarks
// around the aircraft (each landmark carries the height it was georeferenced at, §3.2). One
// rule for the wide-area search (the tiles of its extent) and for fine tracking (the tile under
// the aircraft, else the nearest ring of tiles that holds landmarks).
#pragma once

#include <optional>
#include <vector>

#include "client/cache/cached_landmarks.h"
#include "common/status.h"
#include "common/tiles.h"
#include "navmark/v1/tiles.pb.h"

namespace navmark::client::track {

// The mean height (m) of every landmark of `tiles` (null entries skipped); none when they hold
// no landmark.
std::optional<double> MeanLandmarkHeight(const std::vector<const v1::LandmarkColumns*>& tiles);

// The terrain under the aircraft: MeanLandmarkHeight of the tile `nadir`, or, where it holds
// none (water, a texture-poor field), of the nearest ring of tiles around it (up to
// `max_ring`) that holds some; none when no ring does. Errors only when the cache cannot be
// read.
common::StatusOr<std::optional<double>> TerrainUnder(cache::CachedLandmarks& tiles,
                                                     const common::TileId& nadir, int max_ring = 3);

}  // namespace navmark::client::track
