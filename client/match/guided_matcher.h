// Guided matching (dissertation §5.2): each image keypoint is compared only with the landmarks
// whose projection under the prior pose falls within a radius of it, by Hamming 2-NN with
// Lowe's ratio test; a landmark claimed by several keypoints keeps its closest.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "client/match/landmarks.h"

namespace navmark::client::match {

struct GuidedMatchOptions {
  double radius_px = 8;        // search radius around each keypoint
  double ratio = 0.8;          // d0 < ratio * d1
  uint32_t max_hamming = 100;  // d0 at most this
  int width = 0, height = 0;   // image size (px): bounds of the projection grid
};

struct GuidedMatch {
  int32_t keypoint = -1, landmark = -1;  // landmark: index into the Landmarks
  uint32_t d0 = 0;
};

// `landmark[v]` (an index into `landmarks`) projects to `projected[v]`. The matches come in
// landmark order, so that a frame is matched the same way every time.
std::vector<GuidedMatch> MatchAroundProjections(const ImageKeypoints& keypoints,
                                                const Landmarks& landmarks,
                                                const std::vector<int32_t>& landmark,
                                                const std::vector<Eigen::Vector2d>& projected,
                                                const GuidedMatchOptions& options);

}  // namespace navmark::client::match
