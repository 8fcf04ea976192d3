// The INS error filter against INS errors drawn from the model it assumes (a free inertial
// navigator's position, velocity and bias error per horizontal axis, a baro bias and
// Gauss-Markov error in height) and fixes with honest white errors: consistent (NEES inside the
// chi-square band over many seeds), better than the fixes alone, learning the attitude error.
// A state mixed from another hypothesis keeps only the map errors its model has. Coasting, wrong
// fixes and bad input are tested for it and for the bank the navigator uses alike
// (multiple_model_filter_test.cc).
#include "client/fusion/ins_error_filter.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <random>
#include <vector>

#include "support/synthetic_ins_flight.h"

namespace navmark::client::fusion {
namespace {

using testing_flight::Fly;
using testing_flight::InsErrors;
using testing_flight::kDt;
using testing_flight::kFixSigma;
using testing_flight::kStart;
using testing_flight::Step;

// The fixes here carry no map error (their errors are white and honest).
FusionOptions NoMapError() {
  FusionOptions o;
  o.map_sigma_m = 0;
  o.map_bias_sigma_m = 0;
  return o;
}

Eigen::Vector3d Error(const InsErrorFilter& f, const common::Geodetic& truth) {
  return common::LocalNed(truth).ToNed(f.position());
}

class Consistency : public ::testing::TestWithParam<bool> {};

// Without and with the attitude-induced fix error (turning: the attitude becomes observable).
TEST_P(Consistency, OverSeedsAndBetterThanTheFixes) {
  const bool turning = GetParam();
  constexpr int kSeeds = 40, kSteps = 120;
  std::vector<double> nees(kSteps, 0);
  double fused = 0, raw = 0;
  int inside_n = 0, inside_e = 0, counted = 0, refused = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    InsErrorFilter f(NoMapError());
    for (int k = 0; const Step& s : Fly(seed, kSteps, turning)) {
      ASSERT_TRUE(f.Predict(s.ins).ok());
      // The gate refuses an honest fix 0.1 % of the time (chi-square 3 at 99.9 %).
      refused += !f.Update(s.fix).used;
      const Eigen::Vector3d e = Error(f, s.truth);
      const Eigen::Matrix3d P = f.position_cov_ned();
      nees[size_t(k)] += e.dot(P.ldlt().solve(e)) / kSeeds;
      if (k >= 20) {
        fused += e.head<2>().norm();
        raw += common::LocalNed(s.truth).ToNed(s.fix.position).head<2>().norm();
        inside_n += std::abs(e.x()) < std::sqrt(P(0, 0));
        inside_e += std::abs(e.y()) < std::sqrt(P(1, 1));
        ++counted;
      }
      ++k;
    }
  }
  // The 95 % band of the mean of kSeeds chi-square(3) draws.
  const double lo = 2.28, hi = 3.82;  // chi2(0.025, 120) / 40, chi2(0.975, 120) / 40
  int in_band = 0;
  for (double v : nees) in_band += v >= lo && v <= hi;
  EXPECT_GE(in_band, int(0.9 * kSteps)) << "average NEES inside [" << lo << ", " << hi << "]";
  EXPECT_GE(double(inside_n) / counted, 0.60);
  EXPECT_LE(double(inside_n) / counted, 0.76);
  EXPECT_GE(double(inside_e) / counted, 0.60);
  EXPECT_LE(double(inside_e) / counted, 0.76);
  EXPECT_LE(refused, kSeeds * kSteps / 200) << "honest fixes refused";
  EXPECT_LT(fused, 0.7 * raw) << "fused " << fused / counted << " m, fixes " << raw / counted
                              << " m";
}

INSTANTIATE_TEST_SUITE_P(InsErrorFilter, Consistency, ::testing::Bool());

// Fixes honest at 0.25 m per axis (templates over their own year's map: 0.1-0.2 m): the
// filter weighs them as they are, not at a floor above their sigma (at 0.5 m it held 95 % of
// its errors inside 1 sigma and lagged the INS's growing error).
TEST(InsErrorFilter, WeighsDecimetreFixesAsTheyAre) {
  constexpr int kSeeds = 40, kSteps = 120;
  constexpr double kSigma = 0.25;
  ASSERT_LT(FusionOptions{}.min_fix_sigma_m, kSigma);
  double nees = 0, fused = 0, raw = 0;
  int inside = 0, counted = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    InsErrorFilter f(NoMapError());
    for (int k = 0; const Step& s : Fly(seed, kSteps, false, kSigma)) {
      ASSERT_TRUE(f.Predict(s.ins).ok());
      f.Update(s.fix);
      if (k++ < 20) continue;
      const Eigen::Vector3d e = Error(f, s.truth);
      const Eigen::Matrix3d P = f.position_cov_ned();
      nees += e.dot(P.ldlt().solve(e));
      fused += e.head<2>().norm();
      raw += common::LocalNed(s.truth).ToNed(s.fix.position).head<2>().norm();
      inside += (std::abs(e.x()) < std::sqrt(P(0, 0))) + (std::abs(e.y()) < std::sqrt(P(1, 1)));
      ++counted;
    }
  }
  EXPECT_GT(nees / counted, 2.5) << "3-D NEES";
  EXPECT_LT(nees / counted, 3.5) << "3-D NEES";
  EXPECT_GE(0.5 * inside / counted, 0.60);
  EXPECT_LE(0.5 * inside / counted, 0.76);
  EXPECT_LT(fused, 0.7 * raw) << "fused " << fused / counted << " m, fixes " << raw / counted;
}

// The map's error as the filter is told of it (2 m constant, 2.5 m wandering over 30 s), with
// fixes that carry it (`map_in_fixes`: drawn so under each fix) or not (the map is the
// flight's own year). Returns the mean horizontal error after the first 20 frames
// and the mean NEES over them.
std::pair<double, double> FlyWithMap(bool estimate_map, bool map_in_fixes) {
  constexpr int kSeeds = 30, kSteps = 120;
  double err = 0, nees = 0;
  int counted = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    FusionOptions o;
    o.estimate_map = estimate_map;
    InsErrorFilter f(o);
    std::vector<Step> flight = Fly(seed, kSteps);
    if (map_in_fixes) testing_flight::AddMapError(seed, o, &flight);
    for (int k = 0; const Step& s : flight) {
      EXPECT_TRUE(f.Predict(s.ins).ok());
      f.Update(s.fix);
      if (k++ < 20) continue;
      const Eigen::Vector3d e = Error(f, s.truth);
      err += e.head<2>().norm();
      nees += e.dot(f.position_cov_ned().ldlt().solve(e));
      ++counted;
    }
  }
  return {err / counted, nees / counted};
}

// Considered, not estimated, the map's error invents no offset where the map has none: the
// solution is better than the estimating filter's there, and where the map does wander it
// stays honest (its sigma keeps the map's error: the average NEES near 3).
TEST(InsErrorFilter, ConsidersTheMapsErrorWithoutInventingOne) {
  const auto [est_clean, est_clean_nees] = FlyWithMap(true, false);
  const auto [con_clean, con_clean_nees] = FlyWithMap(false, false);
  const auto [est_map, est_map_nees] = FlyWithMap(true, true);
  const auto [con_map, con_map_nees] = FlyWithMap(false, true);
  std::printf("map clean: estimate %.2f m (NEES %.2f), consider %.2f m (NEES %.2f)\n", est_clean,
              est_clean_nees, con_clean, con_clean_nees);
  std::printf("map wanders: estimate %.2f m (NEES %.2f), consider %.2f m (NEES %.2f)\n", est_map,
              est_map_nees, con_map, con_map_nees);
  EXPECT_LT(con_clean, est_clean);
  EXPECT_LT(con_map_nees, 4.0);
  EXPECT_GT(con_map_nees, 2.0);
}

// A map offset that does not wander (one year's registration against another, drawn with the
// filter's map bias sigma) is the same in every fix, so the fixes cannot tell it from the INS's
// own position error: without the bias state the filter, over 20 minutes, takes it for the
// INS's and its sigma shrinks below it (NEES far above 3); with it, the sigma keeps it (NEES
// near 3).
TEST(InsErrorFilter, KeepsAMapOffsetThatDoesNotWanderInItsSigma) {
  const auto nees_with = [](double bias_sigma) {
    constexpr int kSeeds = 30, kSteps = 600;  // 20 minutes
    double nees = 0;
    int counted = 0;
    for (int seed = 1; seed <= kSeeds; ++seed) {
      const FusionOptions drawn;  // the map's error in the fixes: the defaults' model
      FusionOptions o = drawn;
      o.map_bias_sigma_m = bias_sigma;
      std::vector<Step> flight = Fly(seed, kSteps, false, 0.5);
      testing_flight::AddMapError(seed, drawn, &flight);
      InsErrorFilter f(o);
      for (int k = 0; const Step& s : flight) {
        EXPECT_TRUE(f.Predict(s.ins).ok());
        f.Update(s.fix);
        if (k++ < 20) continue;
        const Eigen::Vector3d e = Error(f, s.truth);
        nees += e.dot(f.position_cov_ned().ldlt().solve(e));
        ++counted;
      }
    }
    return nees / counted;
  };
  const double without = nees_with(0), with = nees_with(2);
  std::printf(
      "a constant map offset of 2 m per axis: NEES %.2f without the bias state, %.2f with\n",
      without, with);
  // The 95 % band of the mean NEES of 30 honest flights is about 2.3-3.9 (their frames are
  // correlated, so the band is wider than the frames' count would make it).
  EXPECT_GT(without, 4.2) << "above the band";
  EXPECT_GT(with, 2.3);
  EXPECT_LT(with, 3.9);
}

// A state mixed from another hypothesis's (the bank's mixing) keeps only the map errors this
// filter's model has: with no constant map offset (or no wandering map error) in the model, its
// mean and every covariance entry of it are dropped and the rest is kept as given; with both,
// all is kept.
TEST(InsErrorFilter, AMixedStateKeepsOnlyTheMapErrorsItsModelHas) {
  constexpr int kN = InsErrorFilter::kN;
  constexpr int kMap = 11, kOffset = 13;  // map_n, map_e; map_bias_n, map_bias_e
  const InsErrorFilter::State x = InsErrorFilter::State::LinSpaced(1, kN);
  const InsErrorFilter::Covariance A = InsErrorFilter::Covariance::Random();
  const InsErrorFilter::Covariance P = A * A.transpose() + InsErrorFilter::Covariance::Identity();
  const Step first = Fly(5, 1, false, 0.5).front();
  const auto mixed = [&](const FusionOptions& o) {
    InsErrorFilter f(o);
    EXPECT_TRUE(f.Predict(first.ins).ok());
    f.SetMixedState(x, P);
    return f;
  };
  const InsErrorFilter with = mixed(FusionOptions{});
  EXPECT_EQ(with.state(), x);
  EXPECT_EQ(with.covariance(), P);
  for (const int gone : {kOffset, kMap}) {
    FusionOptions o;
    (gone == kOffset ? o.map_bias_sigma_m : o.map_sigma_m) = 0;
    const InsErrorFilter without = mixed(o);
    const auto dropped = [&](int i) { return i == gone || i == gone + 1; };
    for (int i = 0; i < kN; ++i) {
      EXPECT_EQ(without.state()(i), dropped(i) ? 0 : x(i)) << gone << ": " << i;
      for (int j = 0; j < kN; ++j) {
        EXPECT_EQ(without.covariance()(i, j), dropped(i) || dropped(j) ? 0 : P(i, j))
            << gone << ": " << i << ", " << j;
      }
    }
    EXPECT_LT(without.map_sigma().maxCoeff(), with.map_sigma().minCoeff()) << gone;
  }
}

// Fixes that carry the image's own attitude (its error white and honest, sigma_a per axis),
// the INS attitude error slowly drifting (tau 300 s, as navmark sim draws it): the filter
// knows the attitude error better than any one fix does, and its sigma says how well.
TEST(InsErrorFilter, LearnsTheAttitudeErrorFromFixesThatMeasureIt) {
  constexpr int kSeeds = 40, kSteps = 90;
  constexpr double kSigmaA = 0.05 * 3.14159265358979323846 / 180;
  FusionOptions o = NoMapError();
  o.ins.attitude_tau_s = 300;
  double sq = 0;
  int inside = 0, counted = 0, refused = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    InsErrors e(seed);
    e.s.attitude_tau_s = 300;
    std::mt19937_64 rng(seed * 11 + 3);
    std::normal_distribution<double> n(0, 1);
    InsErrorFilter f(o);
    for (int k = 0; k < kSteps; ++k) {
      if (k > 0) e.Step(kDt);
      const common::Geodetic truth = common::LocalNed(kStart).FromNed({0, 50 * kDt * k, 0});
      InsReading ins;
      ins.time_s = kDt * k;
      ins.position = common::LocalNed(truth).FromNed(e.ned());
      ins.cov_ned = Eigen::Vector3d(1e6, 1e6, 109).asDiagonal();
      ASSERT_TRUE(f.Predict(ins).ok());
      FixReading fix;
      fix.position = common::LocalNed(truth).FromNed(
          {kFixSigma * n(rng), kFixSigma * n(rng), kFixSigma * n(rng)});
      fix.measures_attitude = true;
      for (int i = 0; i < 3; ++i) fix.attitude_minus_ins[i] = -e.att[i] + kSigmaA * n(rng);
      fix.cov_pose.diagonal() << Eigen::Vector3d::Constant(kFixSigma * kFixSigma),
          Eigen::Vector3d::Constant(kSigmaA * kSigmaA);
      fix.cov_ned = fix.cov_pose.topLeftCorner<3, 3>();
      refused += !f.Update(fix).used;
      if (k >= 30) {
        for (int i = 0; i < 3; ++i) {
          const double err = f.attitude_error()[i] - e.att[i];
          sq += err * err;
          inside += std::abs(err) < f.attitude_sigma()[i];
          ++counted;
        }
      }
    }
  }
  const double rms = std::sqrt(sq / counted);
  EXPECT_LT(rms, 0.6 * kSigmaA) << "the solution's attitude error " << rms << " rad against one "
                                << "fix's " << kSigmaA;
  EXPECT_GE(double(inside) / counted, 0.55);
  EXPECT_LE(double(inside) / counted, 0.80);
  EXPECT_LE(refused, kSeeds * kSteps / 200) << "honest fixes refused";
}

TEST(InsErrorFilter, RefusesAFixWhoseAttitudeContradictsTheSolution) {
  InsErrorFilter f(NoMapError());
  const std::vector<Step> flight = Fly(4, 30);
  auto with_attitude = [](FixReading fix, double offset_rad) {
    fix.measures_attitude = true;
    fix.attitude_minus_ins = Eigen::Vector3d(offset_rad, 0, 0);
    fix.cov_pose.topLeftCorner<3, 3>() = fix.cov_ned;
    fix.cov_pose.bottomRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * 1e-6;  // 0.06 deg
    return fix;
  };
  for (int k = 0; k < 29; ++k) {
    ASSERT_TRUE(f.Predict(flight[size_t(k)].ins).ok());
    ASSERT_TRUE(f.Update(with_attitude(flight[size_t(k)].fix, 0)).used) << "step " << k;
  }
  ASSERT_TRUE(f.Predict(flight[29].ins).ok());
  // Where the position agrees and the attitude is 2 degrees off.
  const FixDecision d = f.Update(with_attitude(flight[29].fix, 0.035));
  EXPECT_FALSE(d.used);
  EXPECT_NE(d.reason.find("the attitude 2.0"), std::string::npos) << d.reason;
  // A pose covariance that is not one.
  FixReading bad = with_attitude(flight[29].fix, 0);
  bad.cov_pose(4, 4) = -1e-6;
  const FixDecision b = f.Update(bad);
  EXPECT_FALSE(b.used);
  EXPECT_NE(b.reason.find("pose covariance"), std::string::npos) << b.reason;
}

}  // namespace
}  // namespace navmark::client::fusion
