// What a flight learns of its landmarks: a fix's inliers seen where the ground truly is, their
// stored places off by a known pattern; what repeats from frame to frame is learned, what does
// not is left, the offset every landmark shares is the pose's, and every residual is measured
// against the stored places.
#include "client/track/landmark_residuals.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include "common/camera_pose.h"
#include "common/geodesy.h"

namespace navmark::client::track {
namespace {

using common::DegToRad;

struct Scene {
  common::PinholeIntrinsics camera = common::PinholeIntrinsics::Centred(640, 480, 375);
  common::CameraMount mount = common::CameraMount::Downward();
  common::Geodetic body{DegToRad(46.95), DegToRad(-93.0), 1980};
  common::Attitude attitude{DegToRad(3), DegToRad(-2), DegToRad(40)};
  common::Geodetic ground{DegToRad(46.95), DegToRad(-93.0), 480};
  match::Landmarks stored;                 // where the map says the landmarks are
  std::vector<Eigen::Vector3d> error_ned;  // how far the ground truly is from there
};

// A grid of landmarks under the aircraft, each `pattern(i)` (north, east m) off its ground.
Scene MakeScene(const std::function<Eigen::Vector3d(int)>& pattern) {
  Scene s;
  const common::LocalNed ned(s.ground);
  int i = 0;
  for (int r = -3; r <= 3; ++r) {
    for (int c = -3; c <= 3; ++c, ++i) {
      s.stored.id.push_back(100 + i);
      s.stored.ecef.push_back(common::GeodeticToEcef(ned.FromNed({150.0 * r, 150.0 * c, 0})));
      s.error_ned.push_back(pattern(i));
    }
  }
  return s;
}

// The fix a frame of the true pose gives: each landmark seen where its ground truly is (plus
// `noise`, north and east m, when given), matched to the place `seen` holds for it.
TrackResult FixSeeing(const Scene& s, const match::Landmarks& seen,
                      const std::function<Eigen::Vector3d()>& noise = {}) {
  TrackResult t;
  t.fix = true;
  t.body = s.body;
  t.attitude = s.attitude;
  const common::CameraPose pose = common::CameraPoseFromBody(s.body, s.attitude, s.mount);
  for (size_t i = 0; i < s.stored.size(); ++i) {
    const common::LocalNed at(common::EcefToGeodetic(s.stored.ecef[i]));
    const Eigen::Vector3d off = s.error_ned[i] + (noise ? noise() : Eigen::Vector3d::Zero());
    const Eigen::Vector3d truth = common::GeodeticToEcef(at.FromNed(off));
    const auto px = common::ProjectEcef(pose, s.camera, truth);
    EXPECT_TRUE(px.has_value());
    t.inlier_ids.push_back(s.stored.id[i]);
    t.inlier_pixels.push_back(*px);
    t.inlier_ecef.push_back(seen.ecef[i]);
  }
  return t;
}

// How far `moved` lies from `stored`, north and east (m), landmark by landmark.
std::vector<Eigen::Vector3d> Moves(const match::Landmarks& stored, const match::Landmarks& moved) {
  std::vector<Eigen::Vector3d> out;
  for (size_t i = 0; i < stored.size(); ++i) {
    const common::LocalNed at(common::EcefToGeodetic(stored.ecef[i]));
    out.push_back(at.ToNed(common::EcefToGeodetic(moved.ecef[i])));
  }
  return out;
}

Eigen::Vector3d Pattern(int i) { return {2.0 * std::sin(1.3 * i), 1.5 * std::cos(0.7 * i), 0}; }

Eigen::Vector3d Mean(const std::vector<Eigen::Vector3d>& v) {
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (const auto& x : v) m += x;
  return m / double(v.size());
}

// Moves `seen` as the learner says and learns the frame that sees it.
void Frame(const Scene& s, LandmarkResiduals* learned, match::Landmarks* seen,
           const std::function<Eigen::Vector3d()>& noise = {}) {
  *seen = s.stored;
  learned->Apply(seen);
  learned->Learn(FixSeeing(s, *seen, noise), s.camera, s.mount);
}

TEST(LandmarkResiduals, MovesEachLandmarkByWhatRepeats) {
  const Scene s = MakeScene(Pattern);
  const Eigen::Vector3d mean = Mean(s.error_ned);
  LandmarkResiduals learned;
  match::Landmarks seen;
  Frame(s, &learned, &seen);
  // Nothing learned yet: nothing moved; one sighting each tells nothing of what repeats.
  for (size_t i = 0; i < s.stored.size(); ++i) EXPECT_EQ(seen.ecef[i], s.stored.ecef[i]);
  EXPECT_EQ(learned.size(), s.stored.size());
  EXPECT_EQ(learned.landmark_variance(), 0);
  Frame(s, &learned, &seen);
  // Seen twice, alike: all of it repeats.
  Frame(s, &learned, &seen);
  auto moves = Moves(s.stored, seen);
  for (size_t i = 0; i < moves.size(); ++i) {
    EXPECT_LT((moves[i] - (s.error_ned[i] - mean)).norm(), 0.01)
        << i << ": " << moves[i].transpose();
  }
  // That frame matched the moved places; it still learned against the stored ones, so the
  // sightings agree.
  EXPECT_LT(learned.sighting_variance(), 1e-4);
  double want = 0;
  for (const auto& e : s.error_ned) want += e.squaredNorm() / 2 / double(s.error_ned.size());
  EXPECT_NEAR(learned.landmark_variance(), want, 0.01 * want);
}

TEST(LandmarkResiduals, MovesLittleWhereNothingRepeats) {
  const Scene s = MakeScene([](int) { return Eigen::Vector3d::Zero(); });
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 1);
  auto noise = [&] { return Eigen::Vector3d(g(rng), g(rng), 0); };
  LandmarkResiduals learned;
  match::Landmarks seen;
  for (int f = 0; f < 6; ++f) Frame(s, &learned, &seen, noise);
  EXPECT_NEAR(learned.sighting_variance(), 1, 0.25);
  // The mean of six 1 m sightings is 0.58 m off per landmark; what is moved is far less.
  match::Landmarks moved = s.stored;
  learned.Apply(&moved);
  double sum = 0;
  for (const auto& m : Moves(s.stored, moved)) sum += m.norm();
  EXPECT_LT(sum / double(s.stored.size()), 0.2);
}

TEST(LandmarkResiduals, LeavesTheOffsetAllLandmarksShareToThePose) {
  const Scene s = MakeScene([](int) { return Eigen::Vector3d(3, -2, 0); });
  LandmarkResiduals learned;
  match::Landmarks seen;
  for (int f = 0; f < 3; ++f) Frame(s, &learned, &seen);
  EXPECT_GT(learned.landmark_variance(), 5);  // 3 m and 2 m repeat everywhere
  for (const auto& m : Moves(s.stored, seen)) EXPECT_LT(m.norm(), 0.01) << m.transpose();
}

TEST(LandmarkResiduals, LearnsNothingFromAFrameWithoutAFix) {
  const Scene s = MakeScene(Pattern);
  LandmarkResiduals learned;
  TrackResult refused = FixSeeing(s, s.stored);
  refused.fix = false;
  learned.Learn(refused, s.camera, s.mount);
  EXPECT_EQ(learned.size(), 0u);
}

TEST(LandmarkResiduals, ForgetsTheLandmarksNotSeenForLongestBeyondItsBound) {
  // 49 landmarks seen twice with errors three times the pattern, then 49 others.
  Scene a = MakeScene([](int i) -> Eigen::Vector3d { return 3 * Pattern(i); });
  Scene b = MakeScene(Pattern);
  for (auto& id : b.stored.id) id += 1000;
  LandmarkResiduals learned(60, 30);
  match::Landmarks seen;
  Frame(a, &learned, &seen);
  Frame(a, &learned, &seen);
  Frame(b, &learned, &seen);
  EXPECT_EQ(learned.size(), b.stored.size());  // a's forgotten: beyond 60, the newest 30+
  EXPECT_EQ(learned.landmark_variance(), 0);   // none seen twice now
  Frame(b, &learned, &seen);
  // What is learned is b's alone: a's left the totals with its landmarks.
  double want = 0;
  for (const auto& e : b.error_ned) want += e.squaredNorm() / 2 / double(b.error_ned.size());
  EXPECT_NEAR(learned.landmark_variance(), want, 0.01 * want);
}

}  // namespace
}  // namespace navmark::client::track
