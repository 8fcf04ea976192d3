// What a flight learns of its map, landmark by landmark: where each fix's pose puts the ground
// a landmark was matched at, against the landmark's stored place. Another year's imagery
// differs from the flight's in ways fixed to the ground (a field ploughed, a tree grown), so a
// template's match error repeats from frame to frame and biases every pose that uses it; the
// flight's earlier frames measure it. Each frame's landmarks are moved by their mean residual,
// shrunk by how much of it the sightings' own scatter explains, with the frame's mean move taken
// out: a residual is what the pose did not explain, and the offset all landmarks share is the
// pose's.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <unordered_map>

#include "client/match/landmarks.h"
#include "client/track/track_types.h"
#include "common/camera.h"

namespace navmark::client::track {

class LandmarkResiduals {
 public:
  // `max_landmarks`: those not seen for longest are forgotten beyond it (memory stays bounded
  // over a long flight; about 70 bytes each). `min_repeated`: landmarks seen at least twice
  // before the residuals' spread is trusted and anything is moved.
  explicit LandmarkResiduals(size_t max_landmarks = 200000, int min_repeated = 30)
      : max_landmarks_(max_landmarks), min_repeated_(min_repeated) {}
  // Moves the landmarks by their learned residuals (the frame's mean move taken out);
  // remembers what it moved for Learn.
  void Apply(match::Landmarks* landmarks);
  // The residuals of a fix's inliers, against the landmarks' stored places.
  void Learn(const TrackResult& fix, const common::PinholeIntrinsics& camera,
             const common::CameraMount& mount);
  size_t size() const { return sum_.size(); }
  // Per horizontal axis (m^2): a sighting's own scatter about its landmark's mean, and the
  // spread of the landmarks' true residuals (what repeats), by the method of moments; 0 until
  // min_repeated landmarks were seen twice.
  double sighting_variance() const;
  double landmark_variance() const;

 private:
  struct Sum {
    Eigen::Vector3d ecef = Eigen::Vector3d::Zero();  // of the residuals, ECEF, horizontal
    double squares = 0;                              // of their norms
    int n = 0;
    int64_t last_frame = 0;  // when it was last learned
  };
  // The flight's totals over its landmarks, kept as each one changes: the scatter about each
  // landmark's mean and its degrees of freedom; over those seen twice or more, their squared
  // means, 1 / n and their number.
  struct Totals {
    double within = 0, dof = 0, mean2 = 0, inv_n = 0, repeated = 0;
    void Add(const Sum& s, double sign);
  };
  // Forgets the landmarks not seen for longest until at most max_landmarks_ / 2 are left.
  void Forget();
  size_t max_landmarks_;
  int min_repeated_;
  int64_t frame_ = 0;
  Totals totals_;
  std::unordered_map<int64_t, Sum> sum_;
  std::unordered_map<int64_t, Eigen::Vector3d> applied_;  // this frame's moves
};

}  // namespace navmark::client::track
