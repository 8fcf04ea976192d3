// CalibrateCamera on synthetic calibration flights (support/calibration_flight.h).
#include "calib/calibrate_camera.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <set>

#include "common/attitude.h"
#include "common/camera_pose.h"
#include "support/calibration_flight.h"

namespace navmark::calib {
namespace {

using testing::CalibrationFlight;
using testing::CalibrationPath;
using testing::FlyCalibration;
using testing::SeedTruth;
using Path = CalibrationPath;
using Flight = CalibrationFlight;
common::PinholeIntrinsics Nominal() { return testing::NominalCamera(); }
Flight Fly(const testing::CalibrationTruth& t, Path path, int n, double noise, unsigned seed) {
  return FlyCalibration(t, path, n, noise, seed);
}

double MountAngleError(const common::CameraMount& a, const common::CameraMount& b) {
  return Eigen::AngleAxisd(a.R_cam_body.transpose() * b.R_cam_body).angle();
}

TEST(CalibrateCamera, RecoversTheSeedsCalibrationExactlyWithoutNoise) {
  const testing::CalibrationTruth t = SeedTruth();
  const Flight f = Fly(t, Path::kTurnsAndClimbs, 60, 0, 1);
  auto r = CalibrateCamera(Nominal(), common::CameraMount::Downward(0), f.frames, f.obs, {});
  ASSERT_TRUE(r.ok()) << r.status().message();
  for (const auto& h : r->held_parameters) ADD_FAILURE() << "held " << h.name << ": " << h.reason;
  EXPECT_NEAR(r->camera.fx, t.camera.fx, 0.05);
  EXPECT_NEAR(r->camera.fy, t.camera.fy, 0.05);
  EXPECT_NEAR(r->camera.cx, t.camera.cx, 0.05);
  EXPECT_NEAR(r->camera.cy, t.camera.cy, 0.05);
  EXPECT_NEAR(r->camera.k1, t.camera.k1, 1e-4);
  EXPECT_LT(MountAngleError(r->mount, t.mount), 1e-5);
  EXPECT_LT(r->mount.lever_arm_body.norm(), 0.01);
  for (int src : {1, 2}) {
    ASSERT_TRUE(r->bias_ned.count(src));
    EXPECT_LT((r->bias_ned.at(src) - t.bias.at(src)).norm(), 0.01) << "source " << src;
  }
  EXPECT_LT(r->rms_after_px, 1e-3);
  EXPECT_GT(r->rms_before_px, 20);  // the nominal camera was far off
  EXPECT_EQ(r->outliers, 0);
}

// With noise the estimates scatter around the truth as their own sigmas say: over several
// flights the normalised errors average near 0 (no bias) and stay within a few sigmas.
TEST(CalibrateCamera, IsUnbiasedWithNoise) {
  const testing::CalibrationTruth t = SeedTruth();
  const int runs = 6;
  double sum_fx = 0, sum_bn = 0, sum_be = 0;
  CalibrationOptions independent;
  independent.frame_correlated = false;  // the noise here is independent per inlier
  for (int run = 0; run < runs; ++run) {
    const Flight f = Fly(t, Path::kTurnsAndClimbs, 60, 1.0, 100 + run);
    auto r =
        CalibrateCamera(Nominal(), common::CameraMount::Downward(0), f.frames, f.obs, independent);
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_NEAR(r->pixel_sigma, 1.0, 0.15);
    const double zfx = (r->camera.fx - t.camera.fx) / r->sigma[kFx];
    const Eigen::Vector3d db = r->bias_ned.at(1) - t.bias.at(1);
    const double zbn = db.x() / std::sqrt(r->bias_cov.at(1)(0, 0));
    const double zbe = db.y() / std::sqrt(r->bias_cov.at(1)(1, 1));
    EXPECT_LT(std::abs(zfx), 4);
    EXPECT_LT(std::abs(zbn), 4);
    EXPECT_LT(std::abs(zbe), 4);
    EXPECT_LT(db.head<2>().norm(), 1.0);  // the goal: within 1 m horizontally
    sum_fx += zfx, sum_bn += zbn, sum_be += zbe;
  }
  // The mean of n unit normals has sigma 1/sqrt(n): 3 of those is a generous bound.
  const double bound = 3 / std::sqrt(double(runs));
  EXPECT_LT(std::abs(sum_fx / runs), bound);
  EXPECT_LT(std::abs(sum_bn / runs), bound);
  EXPECT_LT(std::abs(sum_be / runs), bound);
}

// Straight, level, one heading, one height: the lever arm cannot be told from the bias, nor
// the vertical bias from the focal length. They are held at nominal and said, not guessed.
TEST(CalibrateCamera, HoldsAndReportsWhatAStraightFlightCannotSee) {
  testing::CalibrationTruth t = SeedTruth();
  t.camera.k1 = 0;
  const Flight f = Fly(t, Path::kStraightLevel, 40, 0.5, 7);
  auto r = CalibrateCamera(Nominal(), common::CameraMount::Downward(0), f.frames, f.obs, {});
  ASSERT_TRUE(r.ok()) << r.status().message();
  std::set<std::string> held;
  for (const auto& h : r->held_parameters) {
    held.insert(h.name);
    EXPECT_NE(h.reason.find("not observed"), std::string::npos) << h.reason;
  }
  EXPECT_TRUE(held.count("lever_arm_x") || held.count("lever_arm_y") || held.count("lever_arm_z"))
      << "nothing of the lever arm was held";
  EXPECT_TRUE(r->held[kLeverX] || r->held[kLeverY] || r->held[kLeverZ]);
  for (int p = 0; p < kNumCameraParameters; ++p) {
    if (r->held[p]) {
      EXPECT_EQ(r->delta[p], 0) << CameraParameterName(p);
    }
  }
  // What it did estimate still explains the images.
  EXPECT_LT(r->rms_after_px, 1.0);
}

// By default a frame's inliers are one frame's worth of evidence: the sigmas are those of
// independent inliers times sqrt(inliers per frame), the estimate the same.
TEST(CalibrateCamera, CountsAFramesInliersAsOneFramesEvidence) {
  const testing::CalibrationTruth t = SeedTruth();
  const Flight f = Fly(t, Path::kTurnsAndClimbs, 60, 0.2, 9);
  CalibrationOptions correlated, independent;
  correlated.lever_arm = independent.lever_arm = false;  // the same parameters free in both
  independent.frame_correlated = false;
  auto a =
      CalibrateCamera(Nominal(), common::CameraMount::Downward(0), f.frames, f.obs, correlated);
  auto b =
      CalibrateCamera(Nominal(), common::CameraMount::Downward(0), f.frames, f.obs, independent);
  ASSERT_TRUE(a.ok() && b.ok());
  // Holding decisions depend on ratios and correlations, which the scale does not change.
  ASSERT_EQ(a->held_parameters.size(), b->held_parameters.size());
  for (size_t i = 0; i < a->held_parameters.size(); ++i)
    EXPECT_EQ(a->held_parameters[i].name, b->held_parameters[i].name);
  const double per_frame = std::sqrt(double(f.obs.size()) / 60);
  for (int p = 0; p < kNumCameraParameters; ++p) {
    if (a->held[p]) continue;
    EXPECT_GT(a->sigma[p], 0) << CameraParameterName(p);
    EXPECT_NEAR(a->sigma[p], b->sigma[p] * per_frame, 1e-6 * a->sigma[p]) << CameraParameterName(p);
    EXPECT_NEAR(a->delta[p], b->delta[p], 1e-9 + 1e-9 * std::abs(b->delta[p]));
  }
}

TEST(CalibrateCamera, RefusesAFlightTooShort) {
  const testing::CalibrationTruth t = SeedTruth();
  const Flight f = Fly(t, Path::kTurnsAndClimbs, 4, 0.5, 3);
  auto r = CalibrateCamera(Nominal(), common::CameraMount::Downward(0), f.frames, f.obs, {});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), common::StatusCode::kFailedPrecondition);
  EXPECT_NE(r.status().message().find("too short"), std::string::npos) << r.status().message();
}

TEST(CalibrateCamera, ProjectionMatchesTheObservationsUnderTheTruth) {
  const testing::CalibrationTruth t = SeedTruth();
  const Flight f = Fly(t, Path::kTurnsAndClimbs, 12, 0, 5);
  for (size_t i = 0; i < f.obs.size(); i += 37) {
    const Observation& ob = f.obs[i];
    auto p = ProjectWithCalibration(t.camera, t.mount, f.frames[ob.frame], ob.landmark_ecef,
                                    t.bias.at(ob.source_id));
    ASSERT_TRUE(p);
    EXPECT_LT((*p - ob.pixel).norm(),
              1e-3);  // bias frames at stored vs true point differ by 1e-5 px
  }
}

}  // namespace
}  // namespace navmark::calib
