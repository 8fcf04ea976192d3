// The INS error model against its own statistics: over many seeds the position, height and
// attitude errors have zero mean and the spread the model states, and the covariance each
// sample reports is that spread.
#include "sim/ins_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace navmark::sim {
namespace {

struct Stats {
  double mean = 0, sd = 0;
};
Stats Of(const std::vector<double>& v) {
  Stats s;
  for (double x : v) s.mean += x;
  s.mean /= v.size();
  for (double x : v) s.sd += (x - s.mean) * (x - s.mean);
  s.sd = std::sqrt(s.sd / (v.size() - 1));
  return s;
}

TrajectorySample Still(double t) {
  TrajectorySample s;
  s.t = t;
  s.position = {common::DegToRad(47), common::DegToRad(-99), 1500};
  s.attitude = {0.1, 0.05, 1.0};
  return s;
}

// The step matters for the discretisation: at 0.5 Hz the velocity terms dominate, at 150 s steps
// the within-step integral of the random walk does.
class InsModelStats : public ::testing::TestWithParam<double> {};

TEST_P(InsModelStats, ErrorsMatchTheModelOverManySeeds) {
  const double step = GetParam();
  InsErrorModel m;
  const int seeds = 1500;
  const std::vector<double> times = {0, 300, 900, 1800};
  // Samples at 2 Hz up to 30 min, checked at `times`.
  std::vector<std::vector<double>> north(times.size()), east(times.size()), down(times.size()),
      roll(times.size()), delta_n(times.size());
  std::vector<double> reported_var(times.size()), reported_dvar(times.size());
  for (int s = 0; s < seeds; ++s) {
    m.seed = 1000 + s;
    InsSimulator ins(m);
    size_t next = 0;
    Eigen::Vector3d prev_err = Eigen::Vector3d::Zero();
    for (int k = 0; next < times.size(); ++k) {
      const double t = k * step;
      const InsSolution sol = ins.Step(Still(t));
      if (std::abs(t - times[next]) < 1e-9) {
        north[next].push_back(sol.position_error_ned.x());
        east[next].push_back(sol.position_error_ned.y());
        down[next].push_back(sol.position_error_ned.z());
        roll[next].push_back(sol.attitude.roll - 0.1);
        delta_n[next].push_back(sol.position_error_ned.x() - prev_err.x());
        reported_var[next] = sol.position_cov_ned(0, 0);
        reported_dvar[next] = sol.delta_cov_ned(0, 0);
        EXPECT_EQ(sol.position_cov_ned(0, 0), sol.position_cov_ned(1, 1));
        ++next;
      }
      prev_err = sol.position_error_ned;
    }
  }
  for (size_t i = 0; i < times.size(); ++i) {
    const double sigma = std::sqrt(m.HorizontalVariance(times[i]));
    EXPECT_DOUBLE_EQ(reported_var[i], sigma * sigma);
    for (const auto* axis : {&north[i], &east[i]}) {
      const Stats st = Of(*axis);
      // Mean within 4 standard errors; spread within 4 standard errors of a sigma estimate
      // (sigma / sqrt(2 n)), about 7 %.
      EXPECT_NEAR(st.mean, 0, 4 * sigma / std::sqrt(seeds)) << "t=" << times[i];
      EXPECT_NEAR(st.sd, sigma, 4 * sigma / std::sqrt(2.0 * seeds)) << "t=" << times[i];
    }
    const Stats d = Of(down[i]);
    const double sv = std::sqrt(m.VerticalVariance());
    EXPECT_NEAR(d.mean, 0, 4 * sv / std::sqrt(seeds));
    EXPECT_NEAR(d.sd, sv, 4 * sv / std::sqrt(2.0 * seeds));
    const Stats r = Of(roll[i]);
    EXPECT_NEAR(r.sd, m.attitude_sigma_rad, 4 * m.attitude_sigma_rad / std::sqrt(2.0 * seeds));
    if (i > 0) {
      // The reported change covariance is the spread of the change over one step.
      const double sd = std::sqrt(reported_dvar[i]);
      EXPECT_NEAR(Of(delta_n[i]).sd, sd, 4 * sd / std::sqrt(2.0 * seeds)) << "t=" << times[i];
    }
  }
  // Kilometres after half an hour, as a tactical-grade INS in a GPS outage.
  EXPECT_GT(std::sqrt(m.HorizontalVariance(1800)), 500);
  EXPECT_LT(std::sqrt(m.HorizontalVariance(1800)), 5000);
}

INSTANTIATE_TEST_SUITE_P(Steps, InsModelStats, ::testing::Values(2.0, 150.0));

TEST(InsModel, RandomWalkAloneGrowsAsTimeToThreeHalves) {
  // Only the velocity random walk: Var p(t) = q t^3 / 3 exactly, sampled in one step.
  InsErrorModel m;
  m.initial_position_sigma_m = m.initial_velocity_sigma_mps = m.accel_bias_sigma_mps2 = 0;
  m.velocity_random_walk = 0.02;
  std::vector<double> e;
  for (int s = 0; s < 4000; ++s) {
    m.seed = 77 + s;
    InsSimulator ins(m);
    ins.Step(Still(0));
    e.push_back(ins.Step(Still(600)).position_error_ned.x());
  }
  const double sigma = std::sqrt(0.02 * 0.02 * 600.0 * 600 * 600 / 3);
  EXPECT_NEAR(Of(e).sd, sigma, 4 * sigma / std::sqrt(2.0 * 4000));
}

TEST(InsModel, SameSeedSameErrorsOtherSeedOthers) {
  InsErrorModel m;
  m.seed = 5;
  InsSimulator a(m), b(m);
  m.seed = 6;
  InsSimulator c(m);
  for (int k = 0; k < 100; ++k) {
    const auto sa = a.Step(Still(k)), sb = b.Step(Still(k)), sc = c.Step(Still(k));
    EXPECT_EQ(sa.position_error_ned, sb.position_error_ned);
    if (k == 99) {
      EXPECT_NE(sa.position_error_ned, sc.position_error_ned);
    }
  }
}

}  // namespace
}  // namespace navmark::sim
