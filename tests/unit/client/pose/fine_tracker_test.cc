// Fine tracking end to end on a rendered frame: landmarks detected in an orthoimage and placed
// on WGS-84 as ingest does, a frame rendered from a known pose with sensor noise, an INS prior
// tens of metres off. 3-DoF and 6-DoF fixes land within the accuracy the geometry allows; the
// recorder's sets are consistent; a prior pointing at the wrong ground is refused, with a reason.
#include "client/pose/fine_tracker.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "client/match/keypoints.h"
#include "client/onboard_locator.h"
#include "common/camera_pose.h"
#include "features/feature_detector.h"
#include "geodata/raster_georef.h"
#include "sim/appearance.h"
#include "sim/renderer.h"
#include "support/pose_prior.h"
#include "support/raster_fixtures.h"

namespace navmark::client::pose {
namespace {

using common::DegToRad;

struct World {
  testing::TempDir dir;
  std::unique_ptr<sim::Orthoimage> ortho;
  std::unique_ptr<sim::Terrain> terrain;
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
  const cv::Mat tex = testing::MakeTexture(2600, 2600, 21);
  testing::GeoTiffSpec spec;
  spec.geotransform = {500000, 1, 0, 5200000, 0, -1};
  const std::string path = w->dir.Path("ortho.tif");
  EXPECT_TRUE(testing::WriteGeoTiff(path, tex, spec));
  auto o = sim::Orthoimage::Open(path);
  EXPECT_TRUE(o.ok());
  w->ortho = std::move(*o);
  auto geoid = sim::LoadGeoid();
  EXPECT_TRUE(geoid.ok());
  w->terrain = std::make_unique<sim::PlaneTerrain>(480, *geoid);
  // The database: BRISK on the orthoimage, placed through its georeference as ingest does.
  int raw_bytes = 0;
  const match::ImageKeypoints ref = Detect(tex, 20000, kind, &raw_bytes);
  GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_ReadOnly));
  auto georef = geodata::RasterGeoreference::FromDataset(*ds, "ortho");
  EXPECT_TRUE(georef.ok());
  std::vector<double> x, y;
  for (const auto& p : ref.pixel) {
    x.push_back(p.x() + 0.5);  // OpenCV pixel centres -> GDAL corner convention
    y.push_back(p.y() + 0.5);
  }
  EXPECT_TRUE(georef->PixelToLonLat(x, y).ok());
  GDALClose(ds);
  navmark::v1::LandmarkColumns cols;
  for (size_t i = 0; i < ref.size(); ++i) {
    cols.add_id(int64_t(i) + 1);
    cols.add_lon_deg(x[i]);
    cols.add_lat_deg(y[i]);
    cols.add_height_m(w->terrain->HeightAt(y[i], x[i]));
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

struct Frame {
  common::PinholeIntrinsics camera;
  common::CameraMount mount = common::CameraMount::Downward(0);
  common::Geodetic truth;
  common::Attitude attitude;
  match::ImageKeypoints keypoints;
};

Frame Render(const World& w, double yaw_deg,
             common::DescriptorKind kind = common::DescriptorKind::kBrisk) {
  Frame f;
  // 1 m camera pixels from 800 m above the ground: the orthoimage's own resolution.
  f.camera.width = 800;
  f.camera.height = 600;
  f.camera.fx = f.camera.fy = 800;
  f.camera.cx = 399.5;
  f.camera.cy = 299.5;
  auto c = w.ortho->LatLonOf(1300, 1300);
  f.truth = {DegToRad(c->x()), DegToRad(c->y()), w.terrain->HeightAt(c->x(), c->y()) + 800};
  f.attitude = {DegToRad(2), DegToRad(-1.5), DegToRad(yaw_deg)};
  sim::Renderer r(*w.ortho, *w.terrain, f.camera);
  const cv::Mat img = r.Render(common::CameraPoseFromBody(f.truth, f.attitude, f.mount));
  sim::Appearance a;
  a.blur_sigma_px = 0.6;
  a.noise_sigma = 2;
  a.gain = 1.1;
  // The frame's keypoints as the aircraft detects them.
  auto ff = features::DetectFrameFeatures(sim::ApplyAppearance(img, a, 5), kind);
  EXPECT_TRUE(ff.ok());
  f.keypoints = match::StrongestKeypoints(ff->keypoints, ff->descriptors, 5000);
  return f;
}

PosePrior PriorOf(const Frame& f, Eigen::Vector3d offset_ned, double sigma_h) {
  return testing::PriorNear(f.truth, f.attitude, offset_ned, sigma_h);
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
    o.six_dof = six;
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
}  // namespace navmark::client::pose
