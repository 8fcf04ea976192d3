// Trajectories fly where they are told: at the set speed and height, along the legs, with the
// bank a coordinated turn of their radius needs; CSV trajectories interpolate their rows.
#include "sim/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>

#include "support/raster_fixtures.h"

namespace navmark::sim {
namespace {

using common::DegToRad;
const common::Geodetic kCentre{DegToRad(46.9), DegToRad(-99.1), 1500};

double GroundSpeed(const Trajectory& tr, double t) {
  const auto a = tr.At(t), b = tr.At(t + 0.01);
  const auto g =
      common::GeodesicInverse(a.position.lat, a.position.lon, b.position.lat, b.position.lon);
  return g.distance_m / 0.01;
}

TEST(Trajectory, RacetrackFliesAtSpeedHeightAndBank) {
  FlightProfile p;
  p.speed_mps = 50;
  p.height_m = 1500;
  p.max_bank_rad = DegToRad(25);
  auto tr = PathTrajectory::Racetrack(kCentre, 3000, DegToRad(30), 2, p);
  ASSERT_TRUE(tr.ok()) << tr.status().ToString();
  const double R = p.TurnRadius();
  EXPECT_NEAR((*tr)->Length(), 2 * (2 * 3000 + 2 * std::numbers::pi * R), 1e-6);
  int turning = 0, straight = 0;
  for (double t = 0; t < (*tr)->Duration(); t += 7.3) {
    const auto s = (*tr)->At(t);
    EXPECT_DOUBLE_EQ(s.position.height, 1500);
    EXPECT_NEAR(GroundSpeed(**tr, t), 50, 0.05);
    EXPECT_NEAR(s.velocity_ned.norm(), 50, 1e-9);
    // Yaw follows the track.
    EXPECT_NEAR(std::atan2(s.velocity_ned.y(), s.velocity_ned.x()), s.attitude.yaw, 1e-9);
    if (std::abs(s.attitude.roll) > 0) {
      EXPECT_NEAR(s.attitude.roll, DegToRad(25), 1e-9);  // right turns only
      ++turning;
    } else {
      ++straight;
    }
  }
  EXPECT_GT(turning, 10);
  EXPECT_GT(straight, 10);
  // A lap ends where it began.
  const double lap = (*tr)->Duration() / 2;
  const auto a = (*tr)->At(0), b = (*tr)->At(lap);
  EXPECT_LT(common::GeodesicInverse(a.position.lat, a.position.lon, b.position.lat, b.position.lon)
                .distance_m,
            1e-3);
}

TEST(Trajectory, WaypointsAreFlownByWithFillets) {
  FlightProfile p;
  p.speed_mps = 60;
  auto tr = PathTrajectory::Waypoints(kCentre, {{0, 0}, {4000, 0}, {4000, 4000}}, p);
  ASSERT_TRUE(tr.ok()) << tr.status().ToString();
  const double R = p.TurnRadius();
  // Two legs shortened by R each, plus a quarter circle.
  EXPECT_NEAR((*tr)->Length(), 8000 - 2 * R + std::numbers::pi / 2 * R, 1e-6);
  // Starts heading north, ends heading east.
  EXPECT_NEAR((*tr)->At(0).attitude.yaw, 0, 1e-3);
  EXPECT_NEAR((*tr)->At((*tr)->Duration()).attitude.yaw, std::numbers::pi / 2, 2e-3);
  // Too tight a corner is refused with the reason.
  auto tight = PathTrajectory::Waypoints(kCentre, {{0, 0}, {300, 0}, {300, 300}}, p);
  ASSERT_FALSE(tight.ok());
  EXPECT_NE(tight.status().message().find("turn radius"), std::string::npos);
}

TEST(Trajectory, LawnmowerCoversLanesAndRefusesTightSpacing) {
  FlightProfile p;
  p.speed_mps = 40;
  p.max_bank_rad = DegToRad(30);
  auto tr = PathTrajectory::Lawnmower(kCentre, 3000, 5000, 1000, 0, p);
  ASSERT_TRUE(tr.ok()) << tr.status().ToString();
  // 4 lanes of 5 km and 3 half circles of radius 500 m.
  EXPECT_NEAR((*tr)->Length(), 4 * 5000 + 3 * std::numbers::pi * 500, 1e-6);
  auto bad = PathTrajectory::Lawnmower(kCentre, 3000, 5000, 100, 0, p);
  EXPECT_FALSE(bad.ok());
}

TEST(Trajectory, CsvInterpolatesAndRejectsBadRows) {
  testing::TempDir dir;
  {
    std::ofstream f(dir.Path("t.csv"));
    f << "time_s,lat_deg,lon_deg,height_m,roll_deg,pitch_deg,yaw_deg\n"
         "10,46.9,-99.1,1000,0,0,350\n"
         "20,46.91,-99.1,1100,10,2,10\n";
  }
  auto tr = CsvTrajectory::Read(dir.Path("t.csv"));
  ASSERT_TRUE(tr.ok()) << tr.status().ToString();
  EXPECT_DOUBLE_EQ((*tr)->Duration(), 10);
  const auto mid = (*tr)->At(5);
  EXPECT_NEAR(common::RadToDeg(mid.position.lat), 46.905, 1e-12);
  EXPECT_NEAR(mid.position.height, 1050, 1e-9);
  EXPECT_NEAR(common::RadToDeg(mid.attitude.yaw), 0, 1e-9);  // through north, not round
  EXPECT_NEAR(common::RadToDeg(mid.attitude.roll), 5, 1e-9);
  EXPECT_NEAR(mid.velocity_ned.x(), 1113.0 / 10, 2);  // 0.01 deg of latitude in 10 s
  {
    std::ofstream f(dir.Path("bad.csv"));
    f << "time_s,lat_deg,lon_deg,height_m,roll_deg,pitch_deg,yaw_deg\n"
         "10,46.9,-99.1,1000,0,0,350\n"
         "5,46.91,-99.1,1100,10,2,10\n";
  }
  auto bad = CsvTrajectory::Read(dir.Path("bad.csv"));
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("line 3"), std::string::npos);
  {
    std::ofstream f(dir.Path("nocol.csv"));
    f << "time_s,lat_deg,lon_deg\n1,2,3\n";
  }
  EXPECT_FALSE(CsvTrajectory::Read(dir.Path("nocol.csv")).ok());
}

}  // namespace
}  // namespace navmark::sim
