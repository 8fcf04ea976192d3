// Fine tracking against template landmarks on rendered frames: templates cut from an
// orthoimage as ingest cuts them and placed on the ground they show (a textured plane: no
// GDAL, so the onboard-only build runs it); frames rendered from
// known poses, level and in a 25-degree bank, from the same image and from "another year" of
// it (fields whose brightness inverted, a gamma, blur and noise). The fix lands within the
// geometry's accuracy in every case, the recorder's sets are consistent, and a prior pointing
// at the wrong ground is refused.
#include "client/track/template_tracker.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <map>
#include <opencv2/imgproc.hpp>

#include "client/pose/pose_refinement.h"
#include "common/camera_pose.h"
#include "features/template_patch.h"
#include "support/plane_world.h"
#include "support/pose_prior.h"
#include "support/test_files.h"

namespace navmark::client::track {
namespace {

using common::DegToRad;

constexpr int kSide = 2200;    // orthoimage pixels, 2 m each: 4.4 km
constexpr double kGsd = 2;     // of the orthoimage
constexpr double kAgl = 1200;  // the camera's 4 m pixels at nadir
constexpr double kTerrain = 480;

// The orthoimage, kTerrain above the ellipsoid, and the same ground another year.
struct World {
  World(const cv::Mat& tex, const cv::Mat& other)
      : ortho(tex, kCorner, kGsd), other_year(other, kCorner, kGsd) {}
  static constexpr common::Geodetic kCorner{0.81943208, -1.62315620, kTerrain};  // 46.95 N, 93 W
  testing::PlaneWorld ortho, other_year;
  match::Landmarks templates;
};

// Another year of the same ground: a checkerboard of 300 m fields whose brightness inverted,
// and a gamma over all of it.
cv::Mat AnotherYear(const cv::Mat& img) {
  cv::Mat out = img.clone();
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      if (((x / 150) + (y / 150)) % 2 == 0) out.at<uint8_t>(y, x) = 255 - img.at<uint8_t>(y, x);
    }
  }
  cv::Mat f;
  out.convertTo(f, CV_32F, 1 / 255.0);
  cv::pow(f, 0.7, f);
  f.convertTo(out, CV_8U, 255);
  return out;
}

std::unique_ptr<World> MakeWorld() {
  const cv::Mat tex = testing::MakeTexture(kSide, kSide, 33);
  auto w = std::make_unique<World>(tex, AnotherYear(tex));
  // The database: 4 m templates of the first image, placed on the ground they show.
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  EXPECT_TRUE(features::ExtractTemplates(tex, cv::Mat(), kGsd, {}, &kps, &desc).ok());
  navmark::v1::LandmarkColumns cols;
  for (size_t i = 0; i < kps.size(); ++i) {
    const common::Geodetic g = w->ortho.Ground(kps[i].pt.x, kps[i].pt.y);
    cols.add_id(int64_t(i) + 1);
    cols.add_lon_deg(common::RadToDeg(g.lon));
    cols.add_lat_deg(common::RadToDeg(g.lat));
    cols.add_height_m(g.height);
    cols.add_abs_scale_m(float(kps[i].size * kGsd));
    cols.add_orientation_deg(0);
    cols.add_response(kps[i].response);
    cols.add_sigma_h_m(1);
    cols.add_sigma_v_m(1);
  }
  cols.set_descriptor_bytes(uint32_t(desc.cols));
  cols.mutable_descriptors()->assign(reinterpret_cast<const char*>(desc.data),
                                     desc.total() * desc.elemSize());
  EXPECT_TRUE(w->templates.Append(cols).ok());
  return w;
}

struct Frame : testing::PlaneView {
  cv::Mat grey;
};

Frame Render(const testing::PlaneWorld& ortho, double roll_deg, double yaw_deg) {
  // The camera's 4 m pixels see the mean of the 2 m texture under them (supersampled).
  Frame f{ortho.Look(common::PinholeIntrinsics::Centred(640, 480, 300), kSide / 2.0, kSide / 2.0,
                     kAgl, {DegToRad(roll_deg), DegToRad(-1.5), DegToRad(yaw_deg)}, 3),
          {}};
  f.grey = testing::PlaneWorld::Sensor(f.image, 0.7, 1.1, 2, 7, 90);
  return f;
}

PosePrior PriorOf(const Frame& f, Eigen::Vector3d offset_ned, double sigma_h) {
  return testing::PriorNear(f.truth, f.attitude, offset_ned, sigma_h);
}

class TemplateTracker : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { world_ = MakeWorld().release(); }
  static void TearDownTestSuite() { delete world_; }
  // The frame at heading 30 degrees and `roll`, over either year's image, rendered once for
  // every channel descriptor's test.
  static const Frame& FrameOf(bool other_year, double roll) {
    static std::map<std::pair<bool, double>, Frame> frames;
    auto it = frames.find({other_year, roll});
    if (it == frames.end()) {
      it = frames
               .emplace(std::make_pair(other_year, roll),
                        Render(other_year ? world_->other_year : world_->ortho, roll, 30))
               .first;
    }
    return it->second;
  }
  static World* world_;
};
World* TemplateTracker::world_ = nullptr;

// Either channel descriptor (features/channel_kind.h): CFOG, and the double-angle orientation
// offered to those who cannot use CFOG.
class TemplateTrackerChannels : public TemplateTracker,
                                public ::testing::WithParamInterface<features::ChannelKind> {};

TEST_P(TemplateTrackerChannels, FixesLevelAndBankedFramesOfBothYears) {
  ASSERT_GT(world_->templates.size(), 2000u);
  TemplateTrackerOptions to;
  to.channels = GetParam();
  for (const bool other_year : {false, true}) {
    for (const double roll : {2.0, 25.0}) {
      const Frame& f = FrameOf(other_year, roll);
      const std::string what = std::string(other_year ? "another year" : "same year") + ", roll " +
                               std::to_string(int(roll));
      const TrackResult r = TrackFrameByTemplates(f.grey, world_->templates, f.camera, f.mount,
                                                  PriorOf(f, {45, -35, 5}, 40), {}, to);
      ASSERT_TRUE(r.fix) << what << ": " << r.reason << " (" << r.candidates << " matches, "
                         << r.inliers << " inliers)";
      const Eigen::Vector3d e = common::LocalNed(f.truth).ToNed(r.body);
      // The attitude error (0.05 deg at 1.2-1.4 km: about 1.2 m) and a fraction of a 4 m pixel.
      EXPECT_LT(e.head<2>().norm(), 4.0) << what << ": error " << e.transpose();
      EXPECT_GE(r.inliers, 30) << what;
      EXPECT_EQ(int(r.inlier_ids.size()), r.inliers);
      EXPECT_EQ(int(r.inlier_ids.size() + r.outlier_ids.size()), r.candidates);
      std::vector<int64_t> q = r.queried;
      std::sort(q.begin(), q.end());
      for (int64_t id : r.inlier_ids) EXPECT_TRUE(std::binary_search(q.begin(), q.end(), id));
      // The covariance covers the error it claims to bound.
      EXPECT_LT(e.head<2>().norm(), 5 * std::sqrt(r.cov_ned(0, 0) + r.cov_ned(1, 1))) << what;
      // The image's noise re-stated at its residuals, down to the templates' own floor, not the
      // keypoints'.
      EXPECT_DOUBLE_EQ(r.noise_scale_applied,
                       std::clamp(r.noise_scale, to.min_noise_scale, pose::kMaxNoiseScale))
          << what;
      if (!other_year) {
        EXPECT_LT(r.noise_scale_applied, TrackerOptions{}.min_noise_scale) << what;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Kinds, TemplateTrackerChannels,
                         ::testing::Values(features::ChannelKind::kCfog,
                                           features::ChannelKind::kOrientation),
                         [](const auto& info) {
                           return std::string(features::ChannelKindName(info.param));
                         });

// An INS attitude degrees off (an AHRS's 2 deg sigma) rectifies the frame degrees off and
// lets the window's 3 sigma of it take in wrong peaks: the fix found there is matched again on
// the frame rectified with its own pose, inside its own uncertainty, and comes out with more
// inliers, nearer the truth in position and attitude; a prior the fix agrees with is not
// matched twice.
TEST_F(TemplateTracker, AnAttitudeDegreesOffIsMatchedAgainAtTheFixsOwnPose) {
  for (const bool other_year : {false, true}) {
    const Frame& f = FrameOf(other_year, 25.0);
    const std::string what = other_year ? "another year" : "same year";
    PosePrior prior = PriorOf(f, {45, -35, 5}, 40);
    prior.attitude.roll += DegToRad(2.5);
    prior.attitude.pitch -= DegToRad(3.0);
    prior.attitude.yaw += DegToRad(1.5);
    prior.attitude_sigma_rad = DegToRad(2);
    TrackerOptions once;
    once.rematch_attitude_deg = 0;
    const TrackResult a =
        TrackFrameByTemplates(f.grey, world_->templates, f.camera, f.mount, prior, once);
    const TrackResult b =
        TrackFrameByTemplates(f.grey, world_->templates, f.camera, f.mount, prior, {}, {});
    ASSERT_TRUE(a.fix && b.fix) << what << ": " << a.reason << " / " << b.reason;
    EXPECT_FALSE(a.rematched) << what;
    EXPECT_TRUE(b.rematched) << what;
    const auto attitude_error = [&](const TrackResult& r) {
      const Eigen::AngleAxisd d(common::BodyToNed(r.attitude).transpose() *
                                common::BodyToNed(f.attitude));
      return common::RadToDeg(std::abs(d.angle()));
    };
    const double ea = common::LocalNed(f.truth).ToNed(a.body).norm();
    const double eb = common::LocalNed(f.truth).ToNed(b.body).norm();
    // Measured: 18-20 inliers and 7.7 m, 0.36 deg once; 108-109 inliers and 0.15-0.28 m,
    // 0.01 deg again.
    const std::string numbers =
        what + ": once " + std::to_string(a.inliers) + " inliers, " + std::to_string(ea) + " m, " +
        std::to_string(attitude_error(a)) + " deg; again " + std::to_string(b.inliers) +
        " inliers, " + std::to_string(eb) + " m, " + std::to_string(attitude_error(b)) + " deg";
    EXPECT_GT(b.inliers, 2 * a.inliers) << numbers;
    EXPECT_LT(eb, 0.25 * ea) << numbers;
    EXPECT_LT(eb, 1.0) << numbers;
    EXPECT_LT(attitude_error(b), 0.5 * attitude_error(a)) << numbers;
    // Solved against the INS prior still: the attitude sigma is the image's with that prior.
    EXPECT_LT(b.attitude_sigma.maxCoeff(), prior.attitude_sigma_rad);
  }
  // An INS the fix agrees with: once.
  const Frame& f = FrameOf(false, 25.0);
  PosePrior prior = PriorOf(f, {5, -4, 2}, 10);
  prior.attitude_sigma_rad = DegToRad(0.1);
  const TrackResult r =
      TrackFrameByTemplates(f.grey, world_->templates, f.camera, f.mount, prior, {}, {});
  ASSERT_TRUE(r.fix) << r.reason;
  EXPECT_FALSE(r.rematched);
}

// The templates' noise floor follows what the flight learned of the map: a fifth of the stated
// noise over a map that agrees with the flight, the keypoints' half over another year's (its
// landmarks missed by metres) and until the flight has learned it.
TEST(TemplateNoiseFloor, RisesWithTheMapsLearnedError) {
  const TemplateTrackerOptions t;
  const double keypoints = TrackerOptions{}.min_noise_scale;
  ASSERT_LT(t.min_noise_scale, keypoints);
  EXPECT_DOUBLE_EQ(TemplateNoiseFloor(t, keypoints, std::nullopt), keypoints);
  EXPECT_DOUBLE_EQ(TemplateNoiseFloor(t, keypoints, 0.0), t.min_noise_scale);
  EXPECT_DOUBLE_EQ(TemplateNoiseFloor(t, keypoints, 0.5 * t.floor_spread_m),
                   0.5 * (t.min_noise_scale + keypoints));
  EXPECT_DOUBLE_EQ(TemplateNoiseFloor(t, keypoints, t.floor_spread_m), keypoints);
  EXPECT_DOUBLE_EQ(TemplateNoiseFloor(t, keypoints, 2 * t.floor_spread_m), keypoints);
  EXPECT_DOUBLE_EQ(TemplateNoiseFloor(t, keypoints, std::nan("")), keypoints);
}

TEST_F(TemplateTracker, WrongGroundOrNoTemplatesIsRefusedWithAReason) {
  const Frame f = Render(world_->ortho, 2, -60);
  // The INS believes it is 700 m away and is sure of it to 20 m.
  const TrackResult wrong = TrackFrameByTemplates(f.grey, world_->templates, f.camera, f.mount,
                                                  PriorOf(f, {700, 0, 0}, 20));
  EXPECT_FALSE(wrong.fix);
  EXPECT_FALSE(wrong.reason.empty());
  const TrackResult none = TrackFrameByTemplates(f.grey, match::Landmarks{}, f.camera, f.mount,
                                                 PriorOf(f, {0, 0, 0}, 20));
  EXPECT_FALSE(none.fix);
  EXPECT_EQ(none.reason, "no landmarks for this area");
  const TrackResult blind = TrackFrameByTemplates(cv::Mat(), world_->templates, f.camera, f.mount,
                                                  PriorOf(f, {0, 0, 0}, 20));
  EXPECT_EQ(blind.reason, "no frame image");
}

}  // namespace
}  // namespace navmark::client::track
