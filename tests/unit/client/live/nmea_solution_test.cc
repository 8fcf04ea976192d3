#include "client/live/nmea_solution.h"

#include <gtest/gtest.h>

#include <cmath>

namespace navmark::client::live {
namespace {

TimedIns Ins(double t, double lat, double lon) {
  TimedIns s;
  s.time_s = t;
  s.ins.lat_deg = lat;
  s.ins.lon_deg = lon;
  s.ins.height_m = 1000;
  s.ins.var_n_m2 = s.ins.var_e_m2 = 400;  // 20 m
  s.ins.var_d_m2 = 25;
  return s;
}

TEST(NmeaSolution, BeforeAnyFrameItIsTheInsWithItsOwnSigma) {
  const NmeaFix f = SolutionAt(std::nullopt, Ins(10, 45, 7), std::nullopt, 0.1, 1e9, {});
  EXPECT_TRUE(f.valid);
  EXPECT_EQ(f.lat_deg, 45);
  EXPECT_NEAR(f.sigma_n_m, 20, 1e-9);
  EXPECT_EQ(f.satellites, 10);
}

TEST(NmeaSolution, CarriesTheFramesCorrectionAndItsVelocityErrorForward) {
  // At the frame (t=10) the INS was 30 m north of the fused solution, and drifts north at
  // 1 m/s more: 2 s later the INS has moved on; the solution is the INS less 32 m north.
  SolutionSnapshot snap;
  snap.time_s = 10;
  snap.fused = {common::DegToRad(45.0), common::DegToRad(7.0), 1000};
  snap.ins = common::LocalNed(snap.fused).FromNed({30, 0, 0});
  snap.cov_ned = Eigen::Matrix3d::Identity() * 4;
  snap.velocity_error = {1, 0};
  snap.velocity_sigma = {0.5, 0.5};
  const common::Geodetic ins_now = common::LocalNed(snap.ins).FromNed({100, 50, 0});
  TimedIns now = Ins(12, common::RadToDeg(ins_now.lat), common::RadToDeg(ins_now.lon));
  now.ins.height_m = ins_now.height;
  const NmeaFix f = SolutionAt(snap, now, Ins(11, 45, 7), 0.05, 1e9, {});
  const common::Geodetic truth = common::LocalNed(snap.fused).FromNed({100 - 2, 50, 0});
  const Eigen::Vector3d miss = common::LocalNed(truth).ToNed(
      {common::DegToRad(f.lat_deg), common::DegToRad(f.lon_deg), f.msl_height_m});
  EXPECT_LT(std::hypot(miss.x(), miss.y()), 0.05) << miss.transpose();
  // sigma^2 = 4 + (0.5 * 2)^2.
  EXPECT_NEAR(f.sigma_n_m, std::sqrt(5.0), 1e-9);
  EXPECT_TRUE(f.valid);
}

TEST(NmeaSolution, SaysNoFixWhenStaleOrTooUncertain) {
  NmeaPolicy p;
  p.max_sigma_m = 15;
  EXPECT_FALSE(SolutionAt(std::nullopt, Ins(10, 45, 7), std::nullopt, 0.1, 1e9, p).valid);
  p.max_sigma_m = 50;
  p.stale_s = 1;
  const NmeaFix stale = SolutionAt(std::nullopt, Ins(10, 45, 7), std::nullopt, 1.5, 1e9, p);
  EXPECT_FALSE(stale.valid);
  EXPECT_EQ(stale.satellites, 0);
}

TEST(NmeaSolution, SpeedAndCourseFromTheLastTwoSamples) {
  const TimedIns a = Ins(0, 45, 7);
  const common::Geodetic b =
      common::LocalNed({common::DegToRad(45.0), common::DegToRad(7.0), 1000}).FromNed({0, -60, 0});
  const NmeaFix f = SolutionAt(
      std::nullopt, Ins(1, common::RadToDeg(b.lat), common::RadToDeg(b.lon)), a, 0, 1e9, {});
  EXPECT_NEAR(f.speed_mps, 60, 0.01);
  EXPECT_NEAR(std::fmod(f.course_deg + 360, 360), 270, 0.01);
}

}  // namespace
}  // namespace navmark::client::live
