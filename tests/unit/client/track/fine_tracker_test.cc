// Fine tracking end to end on a rendered frame: landmarks detected in an orthoimage and placed
// on WGS-84 as ingest does (a textured plane: no GDAL, so the onboard-only build runs it), a frame
// rendered from a known pose with sensor noise, an INS prior tens of metres off. 3-DoF and 6-DoF
// fixes land within the accuracy the geometry allows; the recorder's sets are consistent; a prior
// pointing at the wrong ground is refused, with a reason.
#include "client/track/fine_tracker.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "client/match/keypoints.h"
#include "client/track/onboard_locator.h"
#include "common/camera_pose.h"
#include "features/feature_detector.h"
#include "support/plane_world.h"
#include "support/pose_prior.h"
#include "support/test_files.h"

namespace navmark::client::track {
namespace {

using common::DegToRad;

// A textured plane 480 m above the ellipsoid, 1 m per pixel (support/plane_world.h: no GDAL, so
// these tests run in the onboard-only build too), and the database made of it.
struct World {
  testing::PlaneWorld plane{
      testing::MakeTexture(2600, 2600, 21), {DegToRad(46.95), DegToRad(-93.0), 480}, 1.0};
  match::Landmarks landmarks;
};

// The database's keypoints, by ingest's detector; `raw_bytes` is the size ingest stores.
match::ImageKeypoints Detect(const cv::Mat& grey, size_t keep, common::DescriptorKind kind,
                             int* raw_bytes = nullptr) {
  auto det = features::FeatureDetector::Create(kind, 0);
  EXPECT_TRUE(det.ok());
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  EXPECT_TRUE(det->DetectAndDescribe(grey, cv::Mat(), &kps, &desc).ok());
  if (raw_bytes) *raw_bytes = desc.cols;
  return match::StrongestKeypoints(kps, desc, keep);
}

std::unique_ptr<World> MakeWorld(common::DescriptorKind kind = common::DescriptorKind::kBrisk) {
  auto w = std::make_unique<World>();
  // The database: the detector on the orthoimage, each keypoint placed on the ground it shows,
  // as ingest places it through the image's georeference.
  int raw_bytes = 0;
  const match::ImageKeypoints ref = Detect(w->plane.texture(), 20000, kind, &raw_bytes);
  navmark::v1::LandmarkColumns cols;
  for (size_t i = 0; i < ref.size(); ++i) {
    const common::Geodetic g = w->plane.Ground(ref.pixel[i].x(), ref.pixel[i].y());
    cols.add_id(int64_t(i) + 1);
    cols.add_lon_deg(common::RadToDeg(g.lon));
    cols.add_lat_deg(common::RadToDeg(g.lat));
    cols.add_height_m(g.height);
    cols.add_abs_scale_m(ref.size_px[i]);
    cols.add_orientation_deg(0);
    cols.add_response(ref.response[i]);
    cols.add_sigma_h_m(0.5);
    cols.add_sigma_v_m(1.0);
  }
  // As the store holds them: unpadded (AKAZE's are 61 bytes).
  cols.set_descriptor_bytes(uint32_t(raw_bytes));
  for (size_t i = 0; i < ref.size(); ++i) {
    cols.mutable_descriptors()->append(
        reinterpret_cast<const char*>(&ref.descriptors[i * size_t(ref.descriptor_bytes)]),
        size_t(raw_bytes));
  }
  EXPECT_TRUE(w->landmarks.Append(cols).ok());
  return w;
}

struct Frame : testing::PlaneView {
  match::ImageKeypoints keypoints;
};

Frame Render(const World& w, double yaw_deg,
             common::DescriptorKind kind = common::DescriptorKind::kBrisk) {
  // 1 m camera pixels from 800 m above the ground: the orthoimage's own resolution.
  Frame f{w.plane.Look(common::PinholeIntrinsics::Centred(800, 600, 800), 1300, 1300, 800,
                       {DegToRad(2), DegToRad(-1.5), DegToRad(yaw_deg)}),
          {}};
  // The frame's keypoints as the aircraft detects them, through a sensor's blur, gain, noise.
  auto ff =
      features::DetectFrameFeatures(testing::PlaneWorld::Sensor(f.image, 0.6, 1.1, 2, 5), kind);
  EXPECT_TRUE(ff.ok());
  f.keypoints = match::StrongestKeypoints(ff->keypoints, ff->descriptors, 5000);
  return f;
}

PosePrior PriorOf(const Frame& f, Eigen::Vector3d offset_ned, double sigma_h) {
  return testing::PriorNear(f.truth, f.attitude, offset_ned, sigma_h);
}

// A prior 7 m off (10 m sigma) with the true attitude and an attitude sigma of `sigma_deg`.
PosePrior NearPrior(const Frame& f, double sigma_deg) {
  PosePrior prior = PriorOf(f, {5, -4, 2}, 10);
  prior.attitude_sigma_rad = DegToRad(sigma_deg);
  return prior;
}

// A prior 32 m off (30 m sigma) whose attitude is off by roll, pitch, yaw degrees, its sigma
// `sigma_deg`.
PosePrior AttitudeOff(const Frame& f, double roll, double pitch, double yaw, double sigma_deg) {
  PosePrior prior = PriorOf(f, {25, -20, 5}, 30);
  prior.attitude = {f.attitude.roll + DegToRad(roll), f.attitude.pitch + DegToRad(pitch),
                    f.attitude.yaw + DegToRad(yaw)};
  prior.attitude_sigma_rad = DegToRad(sigma_deg);
  return prior;
}

class FineTracker : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { world_ = MakeWorld().release(); }
  static void TearDownTestSuite() { delete world_; }
  static World* world_;
};
World* FineTracker::world_ = nullptr;

TEST_F(FineTracker, FixesWithinTheGeometrysAccuracy) {
  const Frame f = Render(*world_, 30);
  ASSERT_GT(f.keypoints.size(), 300u);
  const PosePrior prior = PriorOf(f, {25, -20, 5}, 30);
  for (bool six : {false, true}) {
    TrackerOptions o;
    o.attitude = six ? AttitudeMode::kFree : AttitudeMode::kHold;
    const TrackResult r = TrackFrame(f.keypoints, world_->landmarks, f.camera, f.mount, prior, o);
    ASSERT_TRUE(r.fix) << (six ? "6-DoF: " : "3-DoF: ") << r.reason;
    const Eigen::Vector3d e = common::LocalNed(f.truth).ToNed(r.body);
    // 3-DoF: the attitude error (0.05 deg x 800 m = 0.7 m) plus a fraction of a 1 m pixel.
    // 6-DoF: worse, rotation and translation trade off.
    EXPECT_LT(e.head<2>().norm(), six ? 4.0 : 2.0)
        << (six ? "6-DoF" : "3-DoF") << " error " << e.transpose();
    EXPECT_LT(std::abs(e.z()), six ? 8.0 : 4.0);
    EXPECT_GE(r.inliers, 50);
    // The recorder's sets: inliers and outliers are disjoint, candidates, and among Q_t.
    EXPECT_EQ(int(r.inlier_ids.size()), r.inliers);
    EXPECT_EQ(int(r.inlier_ids.size() + r.outlier_ids.size()), r.candidates);
    std::vector<int64_t> q = r.queried;
    std::sort(q.begin(), q.end());
    for (int64_t id : r.inlier_ids) EXPECT_TRUE(std::binary_search(q.begin(), q.end(), id));
    for (int64_t id : r.outlier_ids) EXPECT_TRUE(std::binary_search(q.begin(), q.end(), id));
    // The reported sigma covers the attitude's share of the error: about 800 m x 0.1 deg.
    EXPECT_GT(std::sqrt(r.cov_ned(0, 0)), six ? 0.3 : 1.2);
    EXPECT_LT(std::sqrt(r.cov_ned(0, 0)), 5.0);
    if (six) {
      EXPECT_LT(std::abs(common::WrapPi(r.attitude.yaw - f.attitude.yaw)), DegToRad(0.5));
    }
  }
}

// The default estimates the attitude with the INS's as its prior: an INS 1.5 degrees off (its
// sigma saying so) costs the held 3-DoF fix about 800 m x 1.5 deg = 20 m; estimated, the fix
// keeps its accuracy and the attitude is found to within a tenth of a degree, with a sigma
// that covers its error and is a tenth of the INS's.
TEST_F(FineTracker, EstimatesTheAttitudeTheInsHasWrong) {
  const Frame f = Render(*world_, 30);
  const PosePrior prior = AttitudeOff(f, 1.2, -0.9, 1.0, 1.5);
  const TrackResult est = TrackFrame(f.keypoints, world_->landmarks, f.camera, f.mount, prior, {});
  TrackerOptions hold;
  hold.attitude = AttitudeMode::kHold;
  const TrackResult held =
      TrackFrame(f.keypoints, world_->landmarks, f.camera, f.mount, prior, hold);
  ASSERT_TRUE(est.fix) << est.reason;
  EXPECT_TRUE(est.attitude_estimated);
  const double e_est = common::LocalNed(f.truth).ToNed(est.body).head<2>().norm();
  EXPECT_LT(e_est, 3.0);
  if (held.fix) {
    EXPECT_GT(common::LocalNed(f.truth).ToNed(held.body).head<2>().norm(), 10.0);
  }
  const double d[] = {common::WrapPi(est.attitude.roll - f.attitude.roll),
                      common::WrapPi(est.attitude.pitch - f.attitude.pitch),
                      common::WrapPi(est.attitude.yaw - f.attitude.yaw)};
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(std::abs(d[k]), DegToRad(0.1)) << "axis " << k;
    EXPECT_GT(est.attitude_sigma[k], 0) << "axis " << k;
    EXPECT_LT(std::abs(d[k]), 4 * est.attitude_sigma[k]) << "axis " << k;
    // The image knows the attitude ten times better than this INS (the camera's 53 degrees
    // resolve roll and pitch less well than yaw).
    EXPECT_LT(est.attitude_sigma[k], 0.1 * prior.attitude_sigma_rad) << "axis " << k;
  }
}

// An AHRS's attitude, degrees off with a 2-degree sigma: the fix found in the prior's window
// (3 sigma of that attitude and the position: 124 px) is matched again where it puts the landmarks,
// inside its own uncertainty, and solved against the same prior. On this texture the wide window
// costs BRISK little (over the simulator's flights at 2 degrees the rematched frames were 0-27 %
// better, docs/aircraft.md); what must hold is that the second pass searches its own, far
// smaller window and loses nothing the first found. A prior the fix agrees with is matched
// once.
TEST_F(FineTracker, AnAttitudeDegreesOffIsMatchedAgainAtTheFixsOwnPose) {
  const Frame f = Render(*world_, 30);
  const PosePrior prior = AttitudeOff(f, 2.5, -3.0, 1.5, 2);
  TrackerOptions once;
  once.rematch_attitude_deg = 0;
  const TrackResult a = TrackFrame(f.keypoints, world_->landmarks, f.camera, f.mount, prior, once);
  const TrackResult b = TrackFrame(f.keypoints, world_->landmarks, f.camera, f.mount, prior, {});
  ASSERT_TRUE(a.fix && b.fix) << a.reason << " / " << b.reason;
  EXPECT_FALSE(a.rematched);
  EXPECT_TRUE(b.rematched);
  const double ea = common::LocalNed(f.truth).ToNed(a.body).norm();
  const double eb = common::LocalNed(f.truth).ToNed(b.body).norm();
  // Measured: 204 inliers and 0.43 m once, 200 and 0.59 m again, in a window of 8 px.
  const std::string numbers = "once " + std::to_string(a.inliers) + " inliers, " +
                              std::to_string(ea) + " m, window " +
                              std::to_string(a.search_radius_px) + " px; again " +
                              std::to_string(b.inliers) + " inliers, " + std::to_string(eb) +
                              " m, window " + std::to_string(b.search_radius_px) + " px";
  EXPECT_LT(b.search_radius_px, 0.3 * a.search_radius_px) << numbers;
  EXPECT_GE(b.inliers, 0.9 * a.inliers) << numbers;
  EXPECT_LT(eb, 1.0) << numbers;
  const TrackResult c =
      TrackFrame(f.keypoints, world_->landmarks, f.camera, f.mount, NearPrior(f, 0.1), {});
  ASSERT_TRUE(c.fix) << c.reason;
  EXPECT_FALSE(c.rematched);
}

// The fix's attitude Jacobian says how the INS attitude moves it (what the navigation filter
// is told): the INS attitude moved by 0.15 degree either way in roll, then in pitch, moves the
// estimated fix by -J times that (the central difference: half the fix's move from -0.15 to
// +0.15 degree), within a tenth of the move and the noise of re-matching (a step may change a
// few of the 213 inliers: +0.15 degree of roll alone changes 3, and the fix 0.125 m beyond
// the prediction, where -0.15 degree changes none).
TEST_F(FineTracker, AttitudeJacobianPredictsHowThePriorMovesTheFix) {
  const Frame f = Render(*world_, 30);
  const PosePrior prior = NearPrior(f, 0.2);
  const TrackResult a = TrackFrame(f.keypoints, world_->landmarks, f.camera, f.mount, prior, {});
  ASSERT_TRUE(a.fix) << a.reason;
  // Between holding (J the full lever of the depth) and ignoring it (J = 0).
  EXPECT_GT(a.attitude_jacobian.norm(), 10.0);
  for (int k = 0; k < 2; ++k) {
    const double step = DegToRad(0.15);
    PosePrior up = prior, down = prior;
    (k == 0 ? up.attitude.roll : up.attitude.pitch) += step;
    (k == 0 ? down.attitude.roll : down.attitude.pitch) -= step;
    const TrackResult b = TrackFrame(f.keypoints, world_->landmarks, f.camera, f.mount, up, {});
    const TrackResult c = TrackFrame(f.keypoints, world_->landmarks, f.camera, f.mount, down, {});
    ASSERT_TRUE(b.fix) << b.reason;
    ASSERT_TRUE(c.fix) << c.reason;
    const Eigen::Vector3d seen = 0.5 * common::LocalNed(c.body).ToNed(b.body);
    const Eigen::Vector3d predicted = -a.attitude_jacobian.col(k) * step;
    EXPECT_LT((seen - predicted).head<2>().norm(), 0.1 * predicted.head<2>().norm() + 0.1)
        << "axis " << k << ": moved " << seen.transpose() << ", predicted "
        << predicted.transpose();
    // The independent part of the covariance is what is left without the prior's share.
    EXPECT_LT(a.cov_ned_independent.trace(), a.cov_ned.trace());
  }
}

// The image's own measurement (the prior's information taken out) is what the image alone
// says: moving a tight INS attitude prior moves the fix by metres, and the image's own pose
// hardly at all; it agrees with a 6-DoF solve that ignores the INS within that solve's sigma.
TEST_F(FineTracker, ImageMeasurementDoesNotDependOnTheAttitudePrior) {
  const Frame f = Render(*world_, 30);
  const PosePrior prior = NearPrior(f, 0.05);
  const TrackResult a = TrackFrame(f.keypoints, world_->landmarks, f.camera, f.mount, prior, {});
  ASSERT_TRUE(a.fix) << a.reason;
  ASSERT_TRUE(a.image_measurement);
  // The image alone knows less than image and prior together.
  for (int k = 0; k < 3; ++k) {
    EXPECT_GE(a.image_cov(k, k), a.cov_ned(k, k) * 0.999) << "position axis " << k;
    EXPECT_GE(std::sqrt(a.image_cov(3 + k, 3 + k)), a.attitude_sigma[k] * 0.999) << "axis " << k;
  }
  auto image_attitude = [](const PosePrior& p, const TrackResult& r) -> Eigen::Vector3d {
    return Eigen::Vector3d(p.attitude.roll, p.attitude.pitch, p.attitude.yaw) +
           r.image_attitude_offset;
  };
  PosePrior moved = prior;
  const double step = DegToRad(0.1);
  moved.attitude.roll += step;
  moved.attitude.pitch -= step;
  const TrackResult b = TrackFrame(f.keypoints, world_->landmarks, f.camera, f.mount, moved, {});
  ASSERT_TRUE(b.fix && b.image_measurement) << b.reason;
  const double fix_moved = common::LocalNed(a.body).ToNed(b.body).head<2>().norm();
  const double image_moved = common::LocalNed(a.image_body).ToNed(b.image_body).head<2>().norm();
  EXPECT_GT(fix_moved, 1.0) << "the prior moves the fix";
  // What is left is the linearisation at the fix and re-weighting (a tenth of the move here,
  // a tenth of the image's own sigma).
  EXPECT_LT(image_moved, 0.25 * fix_moved) << "the image's own position moved";
  const Eigen::Vector3d da = image_attitude(moved, b) - image_attitude(prior, a);
  EXPECT_LT(da.cwiseAbs().maxCoeff(), 0.25 * step)
      << "the image's own attitude moved by " << da.transpose();
  TrackerOptions free;
  free.attitude = AttitudeMode::kFree;
  const TrackResult c = TrackFrame(f.keypoints, world_->landmarks, f.camera, f.mount, prior, free);
  ASSERT_TRUE(c.fix) << c.reason;
  const Eigen::Vector3d dp = common::LocalNed(c.body).ToNed(a.image_body);
  for (int k = 0; k < 2; ++k) {
    EXPECT_LT(std::abs(dp[k]), std::sqrt(c.cov_ned(k, k))) << "axis " << k;
  }
}

// The map's shared offset widens the reported covariance by its variance, north and east, and
// nothing that a filter carrying it as a state is fed; the fix itself does not move.
TEST_F(FineTracker, MapErrorWidensTheReportedCovarianceOnly) {
  const Frame f = Render(*world_, 30);
  const PosePrior prior = NearPrior(f, 0.2);
  const TrackResult a = TrackFrame(f.keypoints, world_->landmarks, f.camera, f.mount, prior, {});
  TrackerOptions with_map;
  with_map.map_sigma_m = 2;
  const TrackResult b =
      TrackFrame(f.keypoints, world_->landmarks, f.camera, f.mount, prior, with_map);
  ASSERT_TRUE(a.fix && b.fix) << a.reason << " / " << b.reason;
  EXPECT_LT(common::LocalNed(a.body).ToNed(b.body).norm(), 1e-9);
  EXPECT_NEAR(b.cov_ned(0, 0) - a.cov_ned(0, 0), 4, 1e-9);
  EXPECT_NEAR(b.cov_ned(1, 1) - a.cov_ned(1, 1), 4, 1e-9);
  EXPECT_NEAR(b.cov_ned(2, 2), a.cov_ned(2, 2), 1e-12);
  EXPECT_DOUBLE_EQ(b.map_var_m2, 4);
  EXPECT_TRUE((b.cov_ned_independent - a.cov_ned_independent).isZero(1e-12));
  EXPECT_TRUE((b.image_cov - a.image_cov).isZero(1e-12));
}

// An AKAZE database (61-byte MLDB descriptors, as the store holds them) tracks as well: the
// on-board detector matches ingest's, and both sides are padded to whole words.
TEST(FineTrackerAkaze, TracksAgainstAnAkazeDatabase) {
  const auto w = MakeWorld(common::DescriptorKind::kAkaze);
  EXPECT_EQ(w->landmarks.descriptor_bytes, 64);
  const Frame f = Render(*w, 30, common::DescriptorKind::kAkaze);
  ASSERT_GT(f.keypoints.size(), 300u);
  EXPECT_EQ(f.keypoints.descriptor_bytes, 64);
  const TrackResult r =
      TrackFrame(f.keypoints, w->landmarks, f.camera, f.mount, PriorOf(f, {25, -20, 5}, 30), {});
  ASSERT_TRUE(r.fix) << r.reason;
  EXPECT_LT(common::LocalNed(f.truth).ToNed(r.body).head<2>().norm(), 2.0);
  EXPECT_GE(r.inliers, 50);
}

TEST_F(FineTracker, WrongGroundIsRefusedWithAReason) {
  const Frame f = Render(*world_, -60);
  // The INS believes it is 600 m away and is sure of it to 20 m.
  const PosePrior prior = PriorOf(f, {600, 0, 0}, 20);
  const TrackResult r = TrackFrame(f.keypoints, world_->landmarks, f.camera, f.mount, prior, {});
  EXPECT_FALSE(r.fix);
  EXPECT_FALSE(r.reason.empty());
  // No landmarks at all.
  const TrackResult none =
      TrackFrame(f.keypoints, match::Landmarks{}, f.camera, f.mount, prior, {});
  EXPECT_FALSE(none.fix);
  EXPECT_NE(none.reason.find("no landmarks"), std::string::npos);
}

}  // namespace
}  // namespace navmark::client::track
