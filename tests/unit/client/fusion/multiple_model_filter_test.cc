// The bank of map hypotheses against fixes whose map is good (white errors only) and fixes
// whose map wanders (a Gauss-Markov offset of the filter's map sigma and time under them): it
// follows the good map where there is one, without the offset a single map-estimating filter
// invents, and stays honest where the map is off; with one member it is that filter exactly.
// Over a map off by a constant only, the covariance with the flight's learned offset stays
// honest where the map-off member's loses the offset.
// Over a good map the mixture's own covariance is honest: the good map's member keeps no
// offset mixed into it from the map-off member's.
#include "client/fusion/multiple_model_filter.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <random>
#include <vector>

#include "support/synthetic_ins_flight.h"

namespace navmark::client::fusion {
namespace {

using testing_flight::Fly;
using testing_flight::kDt;
using testing_flight::Step;

constexpr double kSharpFix = 0.5;  // m per axis: a template fix at 1 m per pixel

// The flight's fixes, with the map's error under each (`map_off`, as the options model it) or
// without.
std::vector<Step> FlyOverMap(uint64_t seed, int steps, bool map_off, const FusionOptions& o) {
  std::vector<Step> flight = Fly(seed, steps, false, kSharpFix);
  if (map_off) testing_flight::AddMapError(seed, o, &flight);
  return flight;
}

struct Score {
  double error_m = 0;  // mean horizontal error after the first 20 frames
  double nees = 0;     // mean 3-D NEES over them
  double map_off = 0;  // mean probability that the map is off, over them
};

template <class Filter>
Score FlyBank(bool adapt, bool map_off) {
  constexpr int kSeeds = 30, kSteps = 120;
  Score s;
  int counted = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    FusionOptions o;
    o.adapt_map = adapt;
    Filter f(o);
    for (int k = 0; const Step& st : FlyOverMap(seed, kSteps, map_off, o)) {
      EXPECT_TRUE(f.Predict(st.ins).ok());
      f.Update(st.fix);
      if (k++ < 20) continue;
      const Eigen::Vector3d e = common::LocalNed(st.truth).ToNed(f.position());
      s.error_m += e.head<2>().norm();
      s.nees += e.dot(f.position_cov_ned().ldlt().solve(e));
      if constexpr (std::is_same_v<Filter, MultipleModelFilter>) {
        s.map_off += f.map_off_probability();
      }
      ++counted;
    }
  }
  s.error_m /= counted;
  s.nees /= counted;
  s.map_off /= counted;
  return s;
}

TEST(MultipleModelFilter, WithOneMemberIsThatFilterExactly) {
  FusionOptions o;
  o.adapt_map = false;
  InsErrorFilter single(o);
  MultipleModelFilter bank(o);
  for (const Step& s : Fly(3, 60, true)) {
    ASSERT_TRUE(single.Predict(s.ins).ok());
    ASSERT_TRUE(bank.Predict(s.ins).ok());
    const FixDecision a = single.Update(s.fix), b = bank.Update(s.fix);
    EXPECT_EQ(a.used, b.used);
    EXPECT_EQ(a.mahalanobis2, b.mahalanobis2);
    EXPECT_EQ(single.position().lat, bank.position().lat);
    EXPECT_EQ(single.position().lon, bank.position().lon);
    EXPECT_EQ(single.position_cov_ned(), bank.position_cov_ned());
  }
  EXPECT_EQ(bank.map_off_probability(), 1.0);
}

// Over a good map the bank follows it (the map-off hypothesis falls) and its error is below
// the single map-estimating filter's, which invents an offset from the fixes' noise; over a
// map that wanders it takes the map for off and is as good and as honest as that filter.
TEST(MultipleModelFilter, FollowsAGoodMapAndStaysHonestWhereTheMapIsOff) {
  const Score bank_good = FlyBank<MultipleModelFilter>(true, false);
  const Score single_good = FlyBank<MultipleModelFilter>(false, false);
  const Score bank_off = FlyBank<MultipleModelFilter>(true, true);
  const Score single_off = FlyBank<MultipleModelFilter>(false, true);
  std::printf("good map: bank %.2f m (NEES %.2f, map off %.2f), single %.2f m (NEES %.2f)\n",
              bank_good.error_m, bank_good.nees, bank_good.map_off, single_good.error_m,
              single_good.nees);
  std::printf("map off: bank %.2f m (NEES %.2f, map off %.2f), single %.2f m (NEES %.2f)\n",
              bank_off.error_m, bank_off.nees, bank_off.map_off, single_off.error_m,
              single_off.nees);
  EXPECT_LT(bank_good.map_off, 0.3);
  EXPECT_LT(bank_good.error_m, 0.8 * single_good.error_m);
  EXPECT_GT(bank_off.map_off, 0.7);
  EXPECT_LT(bank_off.error_m, 1.1 * single_off.error_m);
  EXPECT_GT(bank_off.nees, 1.5);
  EXPECT_LT(bank_off.nees, 4.5);
}

// A map off by a constant offset only (one year's registration against another, shared by
// every fix, no wander): each hypothesis explains it, the good map's as the INS's own error,
// so the bank follows the good map and the map-off member's covariance, mixed from it at
// every fix, loses the offset; the flight's learned offset considered beside the mixture's
// own covariance keeps the sigma honest. 30 flights of 5 minutes.
TEST(MultipleModelFilter, ALearnedSharedOffsetKeepsTheSigmaHonestOverAMapOffByAConstant) {
  constexpr int kSeeds = 30, kSteps = 150;
  constexpr double kOffset = 2;  // m per axis
  double nees_off_member = 0, nees_learned = 0, nees_learned_small = 0, map_off = 0;
  int counted = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    FusionOptions drawn;  // the map's error in the fixes: a constant offset only
    drawn.map_sigma_m = 1e-3;
    drawn.map_bias_sigma_m = kOffset;
    std::vector<Step> flight = Fly(seed, kSteps, false, kSharpFix);
    testing_flight::AddMapError(seed, drawn, &flight);
    MultipleModelFilter f{FusionOptions{}};
    for (int k = 0; const Step& st : flight) {
      ASSERT_TRUE(f.Predict(st.ins).ok());
      f.Update(st.fix);
      if (k++ < 20) continue;
      const Eigen::Vector3d e = common::LocalNed(st.truth).ToNed(f.position());
      nees_off_member += e.dot(f.position_cov_ned().ldlt().solve(e));
      nees_learned += e.dot(f.position_cov_ned_learned(kOffset).ldlt().solve(e));
      nees_learned_small += e.dot(f.position_cov_ned_learned(kOffset / 4).ldlt().solve(e));
      map_off += f.map_off_probability();
      ++counted;
    }
  }
  nees_off_member /= counted;
  nees_learned /= counted;
  nees_learned_small /= counted;
  map_off /= counted;
  std::printf(
      "a constant map offset of %.0f m per axis: map off %.2f, NEES %.2f with the map-off "
      "member's covariance, %.2f with the offset learned, %.2f with a quarter of it\n",
      kOffset, map_off, nees_off_member, nees_learned, nees_learned_small);
  EXPECT_LT(map_off, 0.3) << "the bank follows the good map";
  // The 95 % band of the mean NEES of 30 honest flights is about 2.3-3.9 (their frames are
  // correlated, so the band is wider than the frames' count would make it).
  EXPECT_GT(nees_off_member, 3.9) << "the map-off member's covariance lost the offset";
  EXPECT_GT(nees_learned, 2.3);
  EXPECT_LT(nees_learned, 3.9);
  EXPECT_GT(nees_learned_small, 3.9) << "the learned offset is what keeps it honest";

  // Over a map that is off and wanders (the defaults' model) the map-off member is the likelier
  // and carries the offset itself: considering it beside the good map's member only keeps the
  // sigma as honest as the member's own.
  double nees_wander = 0, nees_wander_learned = 0;
  counted = 0;
  for (int seed = 1; seed <= 20; ++seed) {
    const FusionOptions o;
    MultipleModelFilter f(o);
    for (int k = 0; const Step& st : FlyOverMap(seed, 100, true, o)) {
      ASSERT_TRUE(f.Predict(st.ins).ok());
      f.Update(st.fix);
      if (k++ < 20) continue;
      const Eigen::Vector3d e = common::LocalNed(st.truth).ToNed(f.position());
      nees_wander += e.dot(f.position_cov_ned().ldlt().solve(e));
      nees_wander_learned += e.dot(f.position_cov_ned_learned(o.map_bias_sigma_m).ldlt().solve(e));
      ++counted;
    }
  }
  nees_wander /= counted;
  nees_wander_learned /= counted;
  std::printf("a wandering map: NEES %.2f with the map-off member's covariance, %.2f learned\n",
              nees_wander, nees_wander_learned);
  EXPECT_GT(nees_wander_learned, 2.3);
  EXPECT_LT(nees_wander_learned, 3.9);
}

// Over a good map (its error the good map's member's model: Gauss-Markov with
// good_map_sigma_m, no constant offset) the mixture's own covariance is honest. At the start
// the map is off by prior, so the good map's member is mixed from the map-off member's state,
// a constant offset of metres among it; were that offset kept in the good map's member, no fix
// would ever take it out of its sigma (the fixes cannot tell it from the INS's own error) and the
// sigma would stay metres wide for the rest of the flight. 30 flights of 4 minutes.
TEST(MultipleModelFilter, OverAGoodMapTheMixturesCovarianceIsHonest) {
  constexpr int kSeeds = 30, kSteps = 120;
  double nees = 0, sigma = 0, map_off = 0;
  int counted = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const FusionOptions o;
    FusionOptions drawn = o;
    drawn.map_sigma_m = o.good_map_sigma_m;
    drawn.map_bias_sigma_m = 0;
    std::vector<Step> flight = Fly(seed, kSteps, false, kSharpFix);
    testing_flight::AddMapError(seed, drawn, &flight);
    MultipleModelFilter f(o);
    for (int k = 0; const Step& st : flight) {
      ASSERT_TRUE(f.Predict(st.ins).ok());
      f.Update(st.fix);
      if (k++ < 20) continue;
      const Eigen::Vector3d e = common::LocalNed(st.truth).ToNed(f.position());
      const Eigen::Matrix3d P = f.mixture_position_cov_ned();
      nees += e.dot(P.ldlt().solve(e));
      sigma += std::sqrt(P(0, 0));
      map_off += f.map_off_probability();
      ++counted;
    }
  }
  nees /= counted;
  sigma /= counted;
  map_off /= counted;
  std::printf("a good map: map off %.2f, the mixture's NEES %.2f, its north sigma %.2f m\n",
              map_off, nees, sigma);
  EXPECT_LT(map_off, 0.3);
  // The 95 % band of the mean NEES of 30 honest flights, as above.
  EXPECT_GT(nees, 2.3) << "the sigma kept an offset the good map does not have";
  EXPECT_LT(nees, 3.9);
}

// With one member the learned covariance is that filter's own: it carries its offset itself.
TEST(MultipleModelFilter, WithOneMemberTheLearnedCovarianceIsTheFiltersOwn) {
  FusionOptions o;
  o.adapt_map = false;
  MultipleModelFilter f(o);
  const std::vector<Step> flight = FlyOverMap(3, 30, true, o);
  for (const Step& st : flight) {
    ASSERT_TRUE(f.Predict(st.ins).ok());
    f.Update(st.fix);
  }
  EXPECT_EQ(f.position_cov_ned_learned(5), f.position_cov_ned());
  EXPECT_EQ(f.mixture_position_cov_ned(), f.position_cov_ned());
}

// A fix every member refuses (200 m off, claiming 2 m) changes neither the solution nor the
// hypotheses; a reset starts the hypotheses again from their prior.
TEST(MultipleModelFilter, ARefusedFixChangesNothingAndAResetStartsAgain) {
  FusionOptions o;
  MultipleModelFilter f(o);
  const std::vector<Step> flight = FlyOverMap(7, 40, false, o);
  for (int k = 0; k < 30; ++k) {
    ASSERT_TRUE(f.Predict(flight[size_t(k)].ins).ok());
    ASSERT_TRUE(f.Update(flight[size_t(k)].fix).used);
  }
  const double p = f.map_off_probability();
  EXPECT_LT(p, 0.5);
  const common::Geodetic before = f.position();
  const Eigen::Matrix3d cov = f.position_cov_ned();
  FixReading wrong = flight[29].fix;
  wrong.position = common::LocalNed(flight[29].truth).FromNed({0, 200, 0});
  wrong.cov_ned = Eigen::Matrix3d::Identity() * 4;
  const FixDecision d = f.Update(wrong);
  EXPECT_FALSE(d.used);
  EXPECT_NE(d.reason.find("Mahalanobis"), std::string::npos) << d.reason;
  EXPECT_EQ(f.map_off_probability(), p);
  EXPECT_EQ(f.position().lat, before.lat);
  EXPECT_EQ(f.position().lon, before.lon);
  EXPECT_EQ(f.position_cov_ned(), cov);
  EXPECT_EQ(f.fixes_refused(), 1);
  EXPECT_EQ(f.fixes_used(), 30);
  EXPECT_TRUE(f.Reset(flight[30].fix).used);
  EXPECT_DOUBLE_EQ(f.map_off_probability(), o.map_off_prior);
  EXPECT_LT(common::LocalNed(flight[30].truth).ToNed(f.position()).head<2>().norm(), 3);
}

// What the navigator needs of either filter, the single one (no map error: the fixes here
// carry none) and the bank it uses (its defaults): coasting through 60 s without a fix inside
// its sigma and taking the first fix after, refusing wrong fixes without being pulled, and
// refusing bad INS samples and fixes (out of order, NaN, not a covariance, a clock jump)
// while it keeps running.
template <class Filter>
Filter Made() {
  FusionOptions o;
  if constexpr (std::is_same_v<Filter, InsErrorFilter>) o.map_sigma_m = o.map_bias_sigma_m = 0;
  return Filter(o);
}

template <class Filter>
Eigen::Vector3d Error(const Filter& f, const common::Geodetic& truth) {
  return common::LocalNed(truth).ToNed(f.position());
}

template <class Filter>
class NavigationFilters : public ::testing::Test {};
using Filters = ::testing::Types<InsErrorFilter, MultipleModelFilter>;
TYPED_TEST_SUITE(NavigationFilters, Filters);

TYPED_TEST(NavigationFilters, CoastsWithinItsSigmaAndTakesTheFirstFixAfter) {
  const std::vector<Step> flight = Fly(5, 72);
  TypeParam f = Made<TypeParam>();
  // Fixes for 80 s, then 60 s without a usable frame (steps 40-69).
  for (int k = 0; k < 70; ++k) {
    ASSERT_TRUE(f.Predict(flight[size_t(k)].ins).ok());
    if (k < 40) {
      ASSERT_TRUE(f.Update(flight[size_t(k)].fix).used);
    }
  }
  const Eigen::Vector3d e = Error(f, flight[69].truth);
  const Eigen::Matrix3d P = f.position_cov_ned();
  EXPECT_LT(std::abs(e.x()), 3 * std::sqrt(P(0, 0)));
  EXPECT_LT(std::abs(e.y()), 3 * std::sqrt(P(1, 1)));
  const Eigen::Vector3d ins = common::LocalNed(flight[69].truth).ToNed(flight[69].ins.position);
  EXPECT_LT(e.head<2>().norm(), 0.1 * ins.head<2>().norm()) << "below the INS alone";
  EXPECT_GT(std::sqrt(P(0, 0)), std::sqrt(f.position_cov_ned()(0, 0)) * 0.99);
  // The first fix after the coast is taken.
  ASSERT_TRUE(f.Predict(flight[70].ins).ok());
  const FixDecision d = f.Update(flight[70].fix);
  EXPECT_TRUE(d.used) << d.reason;
  EXPECT_LT(std::sqrt(f.position_cov_ned()(0, 0)), std::sqrt(P(0, 0)));
}

TYPED_TEST(NavigationFilters, RefusesWrongFixesAndIsNotPulledByTenInARow) {
  const std::vector<Step> flight = Fly(9, 60);
  TypeParam f = Made<TypeParam>();
  for (int k = 0; k < 60; ++k) {
    ASSERT_TRUE(f.Predict(flight[size_t(k)].ins).ok());
    FixReading fix = flight[size_t(k)].fix;
    if (k >= 40 && k < 50) {
      // 200 m east of the truth, claiming 2 m.
      fix.position = common::LocalNed(flight[size_t(k)].truth).FromNed({0, 200, 0});
      fix.cov_ned = Eigen::Matrix3d::Identity() * 4;
    }
    const FixDecision d = f.Update(fix);
    if (k >= 40 && k < 50) {
      EXPECT_FALSE(d.used) << "step " << k;
      EXPECT_NE(d.reason.find("Mahalanobis"), std::string::npos) << d.reason;
      EXPECT_GT(d.mahalanobis2, 100);
      const Eigen::Vector3d e = Error(f, flight[size_t(k)].truth);
      EXPECT_LT(std::abs(e.y()), 3 * std::sqrt(f.position_cov_ned()(1, 1))) << "step " << k;
    } else {
      EXPECT_TRUE(d.used) << "step " << k << ": " << d.reason;
    }
  }
  EXPECT_EQ(f.fixes_refused(), 10);
  const Eigen::Vector3d end = Error(f, flight.back().truth);
  EXPECT_LT(end.head<2>().norm(), 10);
}

TYPED_TEST(NavigationFilters, RefusesBadSamplesAndKeepsRunning) {
  const std::vector<Step> flight = Fly(3, 12);
  TypeParam f = Made<TypeParam>();
  EXPECT_FALSE(f.Update(flight[0].fix).used) << "a fix before any INS sample";
  ASSERT_TRUE(f.Predict(flight[0].ins).ok());
  ASSERT_TRUE(f.Predict(flight[1].ins).ok());
  EXPECT_TRUE(f.Update(flight[1].fix).used);
  const common::Geodetic before = f.position();
  // Out of order.
  auto s = f.Predict(flight[0].ins);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("out of order"), std::string::npos) << s.message();
  // NaN.
  InsReading nan = flight[2].ins;
  nan.position.lat = std::nan("");
  s = f.Predict(nan);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("not a finite number"), std::string::npos) << s.message();
  // A covariance that is not one.
  InsReading neg = flight[2].ins;
  neg.cov_ned(0, 0) = -5;
  EXPECT_FALSE(f.Predict(neg).ok());
  EXPECT_DOUBLE_EQ(f.position().lat, before.lat) << "a refused sample leaves the state";
  // Samples resume.
  ASSERT_TRUE(f.Predict(flight[2].ins).ok());
  EXPECT_TRUE(f.Update(flight[2].fix).used);
  // A fix whose covariance is not positive definite.
  FixReading bad = flight[2].fix;
  bad.cov_ned(1, 1) = 0;
  bad.cov_ned(0, 0) = 0;
  bad.cov_ned(2, 2) = -1;
  const FixDecision d = f.Update(bad);
  EXPECT_FALSE(d.used);
  EXPECT_NE(d.reason.find("positive definite"), std::string::npos) << d.reason;
  // A clock that jumps an hour ahead and counts on from there: the jump is refused, the next
  // sample rejoins, and the solution is still right.
  InsReading jumped = flight[3].ins;
  jumped.time_s += 3600;
  s = f.Predict(jumped);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("clock jump"), std::string::npos) << s.message();
  for (int k = 4; k < 12; ++k) {
    InsReading r = flight[size_t(k)].ins;
    r.time_s += 3600;
    ASSERT_TRUE(f.Predict(r).ok()) << "step " << k;
    EXPECT_TRUE(f.Update(flight[size_t(k)].fix).used) << "step " << k;
  }
  const Eigen::Vector3d end = Error(f, flight.back().truth);
  EXPECT_LT(end.head<2>().norm(), 10);
}

}  // namespace
}  // namespace navmark::client::fusion
