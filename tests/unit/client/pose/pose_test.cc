// The fine-tracking estimators on synthetic correspondences with a known pose: exact without
// noise, unbiased with noise, robust at 80 % outliers, 3-DoF and 6-DoF agreeing when the
// attitude is true, and a covariance that holds 68 % of the errors within 1 sigma only when
// the landmarks' own uncertainty is accounted for (eq. 89-91).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "client/pose/absolute_pose.h"
#include "client/pose/pose_refinement.h"
#include "client/pose/translation_pose.h"
#include "support/pose_scene.h"

namespace navmark::client::pose {
namespace {

using Scene = testing::PoseScene;

// A camera 1000 m above rolling ground (NED-like world: z down), looking down with a small
// attitude offset; `n` landmarks of which `outliers` are mismatched.
Scene MakeScene(std::mt19937_64& rng, int n, int outliers, double pixel_sigma, double world_sigma,
                double fov_deg = 50) {
  Scene s;
  s.camera.width = 1024;
  s.camera.height = 768;
  s.camera.fx = s.camera.fy = 512 / std::tan(fov_deg * M_PI / 360);
  s.camera.cx = 511.5;
  s.camera.cy = 383.5;
  std::uniform_real_distribution<double> U(-1, 1);
  std::normal_distribution<double> N(0, 1);
  // Camera: 1000 m up (z = -1000), looking down (camera z = world +z), yawed and tilted a bit.
  const Eigen::Matrix3d down = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d tilt = (Eigen::AngleAxisd(0.05 * U(rng), Eigen::Vector3d::UnitX()) *
                                Eigen::AngleAxisd(0.05 * U(rng), Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(M_PI * U(rng), Eigen::Vector3d::UnitZ()))
                                   .toRotationMatrix();
  s.truth.R_world_cam = (tilt * down).transpose();
  s.truth.center = Eigen::Vector3d(100 * U(rng), 100 * U(rng), -1000);
  while (int(s.data.size()) < n) {
    Correspondence c;
    c.pixel = {512 + 500 * U(rng), 384 + 370 * U(rng)};
    const Eigen::Vector3d ray_w = s.truth.R_world_cam.transpose() * s.camera.Ray(c.pixel);
    const double ground = 30 * std::sin(c.pixel.x() / 97.0);  // relief of +/- 30 m
    const double d = (ground - s.truth.center.z()) / ray_w.z();
    const Eigen::Vector3d X = s.truth.center + d * ray_w;
    const bool out = int(s.data.size()) < outliers;
    if (out) {
      c.world = X + Eigen::Vector3d(300 * U(rng), 300 * U(rng), 20 * U(rng));  // a wrong match
    } else {
      c.world = X;
    }
    // The database's error on the landmark, and the detector's on the keypoint.
    c.world_cov = world_sigma * world_sigma * Eigen::Vector3d(1, 1, 4).asDiagonal();
    c.world += world_sigma * Eigen::Vector3d(N(rng), N(rng), 2 * N(rng));
    c.pixel += pixel_sigma * Eigen::Vector2d(N(rng), N(rng));
    c.pixel_sigma = std::max(pixel_sigma, 1e-3);
    c.ray = s.camera.Ray(c.pixel);
    s.data.push_back(c);
    s.inlier.push_back(!out);
  }
  return s;
}

double AngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a * b.transpose()).angle();
}

TEST(Pose, ExactWithoutNoise) {
  std::mt19937_64 rng(1);
  const Scene s = MakeScene(rng, 60, 0, 0, 0);
  RansacOptions o;
  o.threshold = 1e-3;
  const auto six = EstimateAbsolutePose(s.camera, s.data, o);
  ASSERT_TRUE(six.found);
  EXPECT_EQ(six.inliers.size(), s.data.size());
  EXPECT_LT((six.model.center - s.truth.center).norm(), 1e-6);
  EXPECT_LT(AngleBetween(six.model.R_world_cam, s.truth.R_world_cam), 1e-9);
  const auto three = EstimateTranslation(s.camera, s.data, s.truth.R_world_cam, o);
  ASSERT_TRUE(three.found);
  EXPECT_LT((three.model.center - s.truth.center).norm(), 1e-6);
  // The 2-point solver alone, on two correspondences.
  TranslationEstimator est(s.camera, s.data, s.truth.R_world_cam);
  std::vector<Pose> models;
  est.Minimal({3, 17}, &models);
  ASSERT_EQ(models.size(), 1u);
  EXPECT_LT((models[0].center - s.truth.center).norm(), 1e-6);
}

TEST(Pose, RobustAtEightyPercentOutliers) {
  std::mt19937_64 rng(2);
  for (int trial = 0; trial < 5; ++trial) {
    const Scene s = MakeScene(rng, 250, 200, 0.7, 0);
    RansacOptions o;
    o.threshold = 3;
    o.seed = trial + 1;
    const auto six = EstimateAbsolutePose(s.camera, s.data, o);
    const auto three = EstimateTranslation(s.camera, s.data, s.truth.R_world_cam, o);
    for (const auto* r : {&six, &three}) {
      ASSERT_TRUE(r->found);
      int true_in = 0;
      for (int i : r->inliers) true_in += s.inlier[i];
      EXPECT_GE(true_in, 45) << "trial " << trial;                          // of 50 true inliers
      EXPECT_LE(int(r->inliers.size()) - true_in, 3) << "trial " << trial;  // few outliers kept
      EXPECT_LT((r->model.center - s.truth.center).norm(), 5) << "trial " << trial;
    }
  }
}

// Over many noisy scenes: refined errors are unbiased, and the reported covariance holds the
// errors 68 % of the time within 1 sigma per axis.
struct Consistency {
  Eigen::Vector3d mean_error = Eigen::Vector3d::Zero();
  Eigen::Vector3d within = Eigen::Vector3d::Zero();
  Eigen::Vector3d sigma = Eigen::Vector3d::Zero();
};

Consistency MeasureConsistency(bool fix_rotation, bool landmark_term, double world_sigma,
                               int trials) {
  std::mt19937_64 rng(fix_rotation ? 3 : 4);
  Consistency out;
  for (int t = 0; t < trials; ++t) {
    const Scene s = MakeScene(rng, 80, 0, 1.0, world_sigma);
    RefineOptions ro;
    ro.fix_rotation = fix_rotation;
    ro.landmark_uncertainty = landmark_term;
    Pose start = s.truth;
    start.center += Eigen::Vector3d(20, -15, 10);  // RANSAC-grade start
    auto r = RefinePose(s.camera, s.data, start, ro);
    EXPECT_TRUE(r.ok()) << r.status().ToString();
    if (!r.ok()) continue;
    const Eigen::Vector3d e = r->pose.center - s.truth.center;
    out.mean_error += e / trials;
    for (int k = 0; k < 3; ++k) {
      const double sd = std::sqrt(r->center_cov(k, k));
      out.within[k] += (std::abs(e[k]) <= sd) / double(trials);
      out.sigma[k] += sd / trials;
    }
  }
  return out;
}

TEST(Pose, UnbiasedWithAnHonestCovariance) {
  for (bool fix : {true, false}) {
    const Consistency c = MeasureConsistency(fix, true, 1.5, 300);
    for (int k = 0; k < 3; ++k) {
      // Mean error within 4 standard errors of zero.
      EXPECT_NEAR(c.mean_error[k], 0, 4 * c.sigma[k] / std::sqrt(300.0)) << (fix ? "3dof" : "6dof");
      EXPECT_GT(c.within[k], 0.6) << (fix ? "3dof" : "6dof") << " axis " << k;
      EXPECT_LT(c.within[k], 0.76) << (fix ? "3dof" : "6dof") << " axis " << k;
    }
  }
  // Without the landmark term the same errors are claimed far too precisely.
  const Consistency naive = MeasureConsistency(true, false, 1.5, 150);
  EXPECT_LT(naive.within.head<2>().mean(), 0.45);
}

TEST(Pose, ThreeAndSixDofAgreeWhenTheAttitudeIsTrue) {
  std::mt19937_64 rng(5);
  const Scene s = MakeScene(rng, 120, 0, 0.5, 0);
  RansacOptions o;
  const auto six = EstimateAbsolutePose(s.camera, s.data, o);
  const auto three = EstimateTranslation(s.camera, s.data, s.truth.R_world_cam, o);
  ASSERT_TRUE(six.found && three.found);
  RefineOptions r6, r3;
  r3.fix_rotation = true;
  auto a = RefinePose(s.camera, s.data, six.model, r6);
  auto b = RefinePose(s.camera, s.data, three.model, r3);
  ASSERT_TRUE(a.ok() && b.ok());
  const Eigen::Vector3d d = a->pose.center - b->pose.center;
  const Eigen::Matrix3d S = a->center_cov + b->center_cov;
  EXPECT_LT(std::sqrt(d.transpose() * S.inverse() * d), 4.0);  // within 4 sigma
  // And 3-DoF is the more precise of the two (known attitude).
  EXPECT_LT(b->center_cov.trace(), a->center_cov.trace());
}

// The attitude as a prior (MAP): a tight prior holds the starting rotation, a loose one lets
// the data move it to the true one, and one of the INS's size lands in between, closer to the
// truth than the prior was, with a rotation covariance no larger than the prior's.
TEST(Pose, RotationPriorWeighsTheStartAgainstTheData) {
  std::mt19937_64 rng(9);
  const Scene s = MakeScene(rng, 200, 0, 0.3, 0, 70);
  Pose start = s.truth;
  const double off = 0.004;  // rad, about 0.23 degree
  start.R_world_cam =
      s.truth.R_world_cam * Eigen::AngleAxisd(off, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  auto angle = [&](double sigma) {
    RefineOptions o;
    o.rotation_prior_sigma_rad = sigma;
    auto r = RefinePose(s.camera, s.data, start, o);
    EXPECT_TRUE(r.ok());
    if (r.ok()) {
      EXPECT_LE(std::sqrt(r->rotation_cov.trace() / 3), sigma * 1.0001) << sigma;
    }
    return r.ok() ? AngleBetween(r->pose.R_world_cam, s.truth.R_world_cam) : 1.0;
  };
  EXPECT_NEAR(angle(1e-7), off, 1e-4);  // held
  EXPECT_LT(angle(1.0), 3e-4);          // the data alone
  const double between = angle(0.0017);
  EXPECT_LT(between, 0.8 * off);
  EXPECT_GT(between, angle(1.0));
}

// Matches three times worse than stated (another year's imagery): at the stated noise the
// covariance holds a quarter of the errors within 1 sigma; scaled by the residuals' sigma
// factor it holds about 68 %, and the factor reads the true ratio. Matches as good as stated
// leave the covariance as it was.
TEST(Pose, ResidualsScaleANoiseStatedTooSmall) {
  std::mt19937_64 rng(11);
  const int trials = 200;
  Eigen::Vector3d within_stated = Eigen::Vector3d::Zero(), within_scaled = within_stated;
  double scale = 0;
  for (int t = 0; t < trials; ++t) {
    Scene s = MakeScene(rng, 80, 0, 3.0, 0);
    for (auto& c : s.data) c.pixel_sigma = 1.0;
    Pose start = s.truth;
    start.center += Eigen::Vector3d(20, -15, 10);
    RefineOptions stated, scaled;
    scaled.scale_noise_by_residuals = true;
    auto a = RefinePose(s.camera, s.data, start, stated);
    auto b = RefinePose(s.camera, s.data, start, scaled);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_DOUBLE_EQ(a->noise_scale_applied, 1.0);
    EXPECT_DOUBLE_EQ(b->noise_scale_applied, b->noise_scale);
    scale += b->noise_scale / trials;
    for (int k = 0; k < 3; ++k) {
      const double ea = std::abs(a->pose.center[k] - s.truth.center[k]);
      const double eb = std::abs(b->pose.center[k] - s.truth.center[k]);
      within_stated[k] += (ea <= std::sqrt(a->center_cov(k, k))) / double(trials);
      within_scaled[k] += (eb <= std::sqrt(b->center_cov(k, k))) / double(trials);
    }
  }
  EXPECT_NEAR(scale, 3.0, 0.2);
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(within_stated[k], 0.4) << k;
    EXPECT_GT(within_scaled[k], 0.6) << k;
    EXPECT_LT(within_scaled[k], 0.76) << k;
  }
  // As good as stated: the factor about 1, and the covariance as honest as before.
  Eigen::Vector3d within = Eigen::Vector3d::Zero();
  for (int t = 0; t < trials; ++t) {
    const Scene s = MakeScene(rng, 80, 0, 1.0, 0);
    RefineOptions scaled;
    scaled.scale_noise_by_residuals = true;
    auto r = RefinePose(s.camera, s.data, s.truth, scaled);
    ASSERT_TRUE(r.ok());
    EXPECT_NEAR(r->noise_scale, 1.0, 0.25);
    for (int k = 0; k < 3; ++k) {
      within[k] +=
          (std::abs(r->pose.center[k] - s.truth.center[k]) <= std::sqrt(r->center_cov(k, k))) /
          double(trials);
    }
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(within[k], 0.6) << k;
    EXPECT_LT(within[k], 0.76) << k;
  }
}

// Matches four times better than stated: the factor reads it, but the covariance shrinks only
// to the floor (half the stated noise), since residuals cannot show the errors that matches
// share.
TEST(Pose, ResidualsShrinkANoiseStatedTooLargeOnlyToTheFloor) {
  std::mt19937_64 rng(12);
  Scene s = MakeScene(rng, 120, 0, 0.25, 0);
  for (auto& c : s.data) c.pixel_sigma = 1.0;
  RefineOptions stated, scaled;
  scaled.scale_noise_by_residuals = true;
  auto a = RefinePose(s.camera, s.data, s.truth, stated);
  auto b = RefinePose(s.camera, s.data, s.truth, scaled);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_NEAR(b->noise_scale, 0.25, 0.05);
  EXPECT_DOUBLE_EQ(b->noise_scale_applied, kMinNoiseScale);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(b->center_cov(k, k) / a->center_cov(k, k), kMinNoiseScale * kMinNoiseScale, 0.01)
        << k;
  }
  // A floor of the matcher's own (the template tracker's): the covariance shrinks to it.
  RefineOptions lower = scaled;
  lower.min_noise_scale = 0.3;
  auto d = RefinePose(s.camera, s.data, s.truth, lower);
  ASSERT_TRUE(d.ok());
  EXPECT_DOUBLE_EQ(d->noise_scale_applied, 0.3);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(d->center_cov(k, k) / a->center_cov(k, k), 0.3 * 0.3, 0.01) << k;
  }
  // Too few correspondences for the factor: left as stated.
  Scene few = s;
  few.data.resize(20);
  auto c = RefinePose(few.camera, few.data, few.truth, scaled);
  ASSERT_TRUE(c.ok());
  EXPECT_DOUBLE_EQ(c->noise_scale_applied, 1.0);
}

// A quarter of the matches three pixels off (inside RANSAC's threshold, as another year's
// templates often are): under the Cauchy loss they add a third at most of the error they add
// to least squares' pose; on clean matches, with the noise scaled by the weighted residuals, its
// covariance still holds about 68 % within 1 sigma.
TEST(Pose, ACauchyLossKeepsMatchesAFewPixelsOffFromPullingThePose) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> U(0, 2 * M_PI);
  const int trials = 100;
  double ls = 0, robust = 0, clean = 0;
  Eigen::Vector3d within = Eigen::Vector3d::Zero();
  for (int t = 0; t < trials; ++t) {
    Scene s = MakeScene(rng, 100, 0, 0.5, 0);
    const Scene good = s;
    for (size_t i = 0; i < s.data.size() / 4; ++i) {
      const double a = U(rng);
      s.data[i].pixel += 3.0 * Eigen::Vector2d(std::cos(a), std::sin(a));
      s.data[i].ray = s.camera.Ray(s.data[i].pixel);
    }
    RefineOptions plain, cauchy;
    cauchy.cauchy_scale = 1;
    cauchy.scale_noise_by_residuals = true;
    auto a = RefinePose(s.camera, s.data, s.truth, plain);
    auto b = RefinePose(s.camera, s.data, s.truth, cauchy);
    auto c = RefinePose(good.camera, good.data, good.truth, cauchy);
    ASSERT_TRUE(a.ok() && b.ok() && c.ok());
    ls += (a->pose.center - s.truth.center).norm() / trials;
    robust += (b->pose.center - s.truth.center).norm() / trials;
    auto d = RefinePose(good.camera, good.data, good.truth, plain);
    ASSERT_TRUE(d.ok());
    clean += (d->pose.center - s.truth.center).norm() / trials;
    for (int k = 0; k < 3; ++k) {
      within[k] +=
          (std::abs(c->pose.center[k] - good.truth.center[k]) <= std::sqrt(c->center_cov(k, k))) /
          double(trials);
    }
  }
  // Of what the bad matches add to the clean matches' error, the loss leaves a third at most.
  EXPECT_LT(robust - clean, 0.35 * (ls - clean)) << robust << " and " << ls << ", clean " << clean;
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(within[k], 0.55) << k;
    EXPECT_LT(within[k], 0.8) << k;
  }
}

TEST(Pose, RefusesTooFewPoints) {
  std::mt19937_64 rng(6);
  const Scene s = MakeScene(rng, 2, 0, 0, 0);
  EXPECT_FALSE(RefinePose(s.camera, s.data, s.truth, {}).ok());
  EXPECT_FALSE(EstimateAbsolutePose(s.camera, s.data, {}).found);
}

}  // namespace
}  // namespace navmark::client::pose
