// The camera check against evidence drawn as a flight gives it: the INS's attitude error a
// slowly drifting offset of its sigma, the image's own noise, the baro's height error. A mount
// rotation or a focal length the INS cannot explain is named; what the INS can explain, or
// too few fixes, is not.
#include "client/camera_check.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace navmark::client {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180;

struct Flight {
  double ins_sigma_deg = 0.1;
  Eigen::Vector3d mount_deg = Eigen::Vector3d::Zero();  // the camera file's error
  double focal_error = 0;                               // true f / believed f - 1
  int fixes = 60;
  uint64_t seed = 1;
};

CameraCheck Fly(const Flight& fl) {
  std::mt19937_64 rng(fl.seed);
  std::normal_distribution<double> n(0, 1);
  CameraCheck check;
  // The INS's attitude error over the flight (minutes, shorter than its correlation time):
  // one draw of its sigma; its baro bias: one draw of 5 m.
  const Eigen::Vector3d ins_err(fl.ins_sigma_deg * kDeg * n(rng), fl.ins_sigma_deg * kDeg * n(rng),
                                fl.ins_sigma_deg * kDeg * n(rng));
  const double baro = 5 * n(rng);
  for (int i = 0; i < fl.fixes; ++i) {
    CameraEvidence e;
    e.has_attitude = true;
    e.image_attitude_sigma.setConstant(0.05 * kDeg);
    e.ins_attitude_sigma.setConstant(fl.ins_sigma_deg * kDeg);
    for (int k = 0; k < 3; ++k) {
      e.attitude_minus_ins[k] = -ins_err[k] + fl.mount_deg[k] * kDeg + 0.05 * kDeg * n(rng);
    }
    const double agl = 1500;
    e.ins_agl_m = agl + baro;
    e.ins_height_sigma_m = 5;
    // A focal length longer than believed puts the fix closer to the ground.
    e.fix_agl_m = agl / (1 + fl.focal_error) + 0.5 * n(rng);
    check.Add(e);
  }
  return check;
}

TEST(CameraCheck, SaysNothingOfACalibratedCamera) {
  int spoke = 0;
  for (uint64_t seed = 1; seed <= 50; ++seed) {
    Flight fl;
    fl.seed = seed;
    spoke += !Fly(fl).Finding().empty();
  }
  // 3 sigma per axis and the height: about 1 % of flights by chance.
  EXPECT_LE(spoke, 2);
}

TEST(CameraCheck, NamesAMountRotation) {
  Flight fl;
  fl.mount_deg = {0, 0.8, 0};
  const std::string f = Fly(fl).Finding();
  EXPECT_EQ(f.rfind("camera looks miscalibrated: run navmark calibrate", 0), 0u) << f;
  EXPECT_NE(f.find("pitch is +0.8"), std::string::npos) << f;
  EXPECT_EQ(f.find("roll"), std::string::npos) << f;
  EXPECT_NE(f.find("the median of 60 fixes"), std::string::npos) << f;
}

TEST(CameraCheck, NamesAFocalLength) {
  Flight fl;
  fl.focal_error = 0.03;
  const std::string f = Fly(fl).Finding();
  const std::string key = "height above the ground is ";
  const size_t at = f.find(key);
  ASSERT_NE(at, std::string::npos) << f;
  // -2.9 %, give or take the baro's 5 m in 1,500.
  EXPECT_NEAR(std::stod(f.substr(at + key.size())), -2.9, 1.0) << f;
  EXPECT_NE(f.find("focal length"), std::string::npos) << f;
}

TEST(CameraCheck, SaysNothingTheInsCouldExplainOrTooFewFixesShow) {
  Flight ahrs;  // an AHRS's 2 degrees hides a mount error of 1
  ahrs.ins_sigma_deg = 2;
  ahrs.mount_deg = {1, 0, 0};
  ahrs.seed = 3;
  EXPECT_EQ(Fly(ahrs).Finding(), "");
  Flight few;
  few.mount_deg = {1.5, 1.5, 1.5};
  few.fixes = 4;
  EXPECT_EQ(Fly(few).Finding(), "");
  few.fixes = 5;
  EXPECT_NE(Fly(few).Finding(), "");
}

// Two wrong fixes of seven (another place's ground, any attitude) do not make a finding, nor
// hide one.
TEST(CameraCheck, StandsAFewWrongFixes) {
  for (double mount : {0.0, 1.0}) {
    CameraCheck c;
    for (int i = 0; i < 7; ++i) {
      CameraEvidence e;
      e.has_attitude = true;
      e.image_attitude_sigma.setConstant(0.05 * kDeg);
      e.ins_attitude_sigma.setConstant(0.1 * kDeg);
      e.attitude_minus_ins = Eigen::Vector3d(mount, 0, 0) * kDeg;
      if (i < 2) e.attitude_minus_ins = Eigen::Vector3d(-5, 7, 20) * kDeg;
      e.ins_agl_m = 1500;
      e.ins_height_sigma_m = 5;
      e.fix_agl_m = i < 2 ? 700 : 1500;
      c.Add(e);
    }
    const std::string f = c.Finding();
    if (mount == 0) {
      EXPECT_EQ(f, "");
    } else {
      EXPECT_NE(f.find("roll is +1.00"), std::string::npos) << f;
      EXPECT_EQ(f.find("pitch"), std::string::npos) << f;
      EXPECT_EQ(f.find("height"), std::string::npos) << f;
    }
  }
}

TEST(CameraCheck, IgnoresEvidenceThatIsNotANumber) {
  CameraCheck c;
  CameraEvidence e;
  e.fix_agl_m = std::nan("");
  e.ins_agl_m = 1500;
  for (int i = 0; i < 20; ++i) c.Add(e);
  EXPECT_EQ(c.fixes(), 0);
  EXPECT_EQ(c.Finding(), "");
}

}  // namespace
}  // namespace navmark::client
