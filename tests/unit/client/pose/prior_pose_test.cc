// The pose with the INS attitude as a soft prior, on synthetic correspondences: with the INS
// attitude 2 degrees off it finds the inliers the 3-DoF solver loses at the image's edges and
// the true attitude, and the refinement's attitude covariance (stated in rotation angles, not
// Ceres' half-angle tangent) holds the attitude errors as often as a Gaussian should.
#include "client/pose/prior_pose.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "client/pose/pose_refinement.h"
#include "client/pose/translation_pose.h"
#include "support/pose_scene.h"

namespace navmark::client::pose {
namespace {

using Scene = testing::PoseScene;

// A wide camera (80 degrees across) 1500 m above flat ground, as a survey aircraft flies it,
// `n` landmarks of which `outliers` are mismatched; pixel noise `px`.
Scene MakeScene(std::mt19937_64& rng, int n, int outliers, double px) {
  Scene s;
  s.camera = common::PinholeIntrinsics::Centred(640, 480, 375);
  std::uniform_real_distribution<double> U(-1, 1);
  std::normal_distribution<double> N(0, 1);
  const Eigen::Matrix3d R_cam_world = (Eigen::AngleAxisd(0.1 * U(rng), Eigen::Vector3d::UnitX()) *
                                       Eigen::AngleAxisd(0.1 * U(rng), Eigen::Vector3d::UnitY()) *
                                       Eigen::AngleAxisd(M_PI * U(rng), Eigen::Vector3d::UnitZ()))
                                          .toRotationMatrix();
  s.truth.R_world_cam = R_cam_world.transpose();
  s.truth.center = Eigen::Vector3d(50 * U(rng), 50 * U(rng), -1500);
  while (int(s.data.size()) < n) {
    Correspondence c;
    c.pixel = {320 + 315 * U(rng), 240 + 235 * U(rng)};
    const Eigen::Vector3d ray_w = s.truth.R_world_cam.transpose() * s.camera.Ray(c.pixel);
    const Eigen::Vector3d X = s.truth.center + (-s.truth.center.z() / ray_w.z()) * ray_w;
    const bool out = int(s.data.size()) < outliers;
    c.world = out ? X + Eigen::Vector3d(200 * U(rng), 200 * U(rng), 0) : X;
    c.world_cov = 1e-4 * Eigen::Matrix3d::Identity();
    c.pixel += px * Eigen::Vector2d(N(rng), N(rng));
    c.pixel_sigma = px;
    c.ray = s.camera.Ray(c.pixel);
    s.data.push_back(c);
    s.inlier.push_back(!out);
  }
  return s;
}

// The rotation vector w with R_a = exp([w]) R_b: the convention of RefineResult::rotation_cov.
Eigen::Vector3d RotationVector(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::AngleAxisd d(a * b.transpose());
  return d.angle() * d.axis();
}

int TrueInliers(const Scene& s, const std::vector<int>& in) {
  int k = 0;
  for (int i : in) k += s.inlier[size_t(i)];
  return k;
}

TEST(PriorPose, FindsTheInliersAnAttitudeErrorHides) {
  std::mt19937_64 rng(5);
  const double sigma = 2 * M_PI / 180;
  for (int trial = 0; trial < 5; ++trial) {
    const Scene s = MakeScene(rng, 250, 100, 0.5);
    // The INS's attitude 2 degrees off the truth.
    const Eigen::Matrix3d R_ins =
        Eigen::AngleAxisd(sigma, Eigen::Vector3d(1, -2, 0.5).normalized()).matrix() *
        s.truth.R_world_cam;
    RansacOptions o;
    o.threshold = 3;
    o.seed = uint64_t(trial) + 1;
    const auto held = EstimateTranslation(s.camera, s.data, R_ins, o);
    const auto est = EstimatePoseWithPrior(s.camera, s.data, R_ins, sigma, o);
    ASSERT_TRUE(est.found) << trial;
    // The held attitude explains the image's centre only; the prior's pose explains all of it.
    EXPECT_LT(TrueInliers(s, held.inliers), 100) << trial;
    EXPECT_GE(TrueInliers(s, est.inliers), 145) << trial;  // of 150
    EXPECT_LE(int(est.inliers.size()) - TrueInliers(s, est.inliers), 2) << trial;
    // The pose refined on them, as fine tracking does (solve_fix.cc): about 0.03 degree and
    // 0.5 m from 150 points at 0.5 px; a mismatch that lands within the threshold at the
    // image's edge can pull it by a few times that, as it does in one of these trials.
    std::vector<Correspondence> in;
    for (int i : est.inliers) in.push_back(s.data[size_t(i)]);
    RefineOptions ro;
    ro.rotation_prior_sigma_rad = sigma;
    ro.rotation_prior = R_ins;
    auto r = RefinePose(s.camera, in, est.model, ro);
    ASSERT_TRUE(r.ok()) << trial;
    EXPECT_LT(RotationVector(r->pose.R_world_cam, s.truth.R_world_cam).norm(), 0.15 * M_PI / 180)
        << trial;
    EXPECT_LT((r->pose.center - s.truth.center).norm(), 4.0) << trial;
    // Holding the INS attitude costs about 1500 m x 2 degrees.
    EXPECT_GT((held.model.center - s.truth.center).norm(), 20.0) << trial;
  }
}

TEST(PriorPose, AttitudeCovarianceHoldsTheErrors) {
  std::mt19937_64 rng(8);
  std::normal_distribution<double> N(0, 1);
  const double sigma = 0.5 * M_PI / 180;
  constexpr int kTrials = 150;
  Eigen::Vector3d within = Eigen::Vector3d::Zero();
  int centre_within = 0;
  for (int t = 0; t < kTrials; ++t) {
    const Scene s = MakeScene(rng, 60, 0, 1.0);
    const Eigen::Vector3d w(sigma * N(rng), sigma * N(rng), sigma * N(rng));
    const Eigen::Matrix3d R_ins =
        Eigen::AngleAxisd(w.norm(), w.normalized()).matrix() * s.truth.R_world_cam;
    RefineOptions o;
    o.rotation_prior_sigma_rad = sigma;
    o.rotation_prior = R_ins;
    Pose start = s.truth;
    start.R_world_cam = R_ins;
    auto r = RefinePose(s.camera, s.data, start, o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    const Eigen::Vector3d e = RotationVector(s.truth.R_world_cam, r->pose.R_world_cam);
    for (int k = 0; k < 3; ++k) within[k] += std::abs(e[k]) <= std::sqrt(r->rotation_cov(k, k));
    // The joint covariance: the centre's error in the centre's covariance (3-D, chi^2 at 68 %:
    // 3.53).
    const Eigen::Vector3d c = r->pose.center - s.truth.center;
    centre_within += c.dot(r->center_cov.ldlt().solve(c)) <= 3.53;
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(within[k] / kTrials, 0.58) << "axis " << k;
    EXPECT_LT(within[k] / kTrials, 0.78) << "axis " << k;
  }
  EXPECT_GT(double(centre_within) / kTrials, 0.58);
  EXPECT_LT(double(centre_within) / kTrials, 0.78);
}

}  // namespace
}  // namespace navmark::client::pose
