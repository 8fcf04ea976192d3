// The calibration procedure's own decisions (calib/calibration_flight.h): when two passes'
// estimates have settled, and what it refuses before flying a pass. The passes themselves
// (locate, select, estimate, again) run end to end in tests/e2e/cli_ingest_test.sh through
// `navmark calibrate`.
#include "calib/calibration_flight.h"

#include <gtest/gtest.h>

namespace navmark::calib {
namespace {

CalibrationResult Estimate() {
  CalibrationResult r;
  r.camera = common::PinholeIntrinsics::Centred(640, 480, 400);
  r.mount = common::CameraMount::Downward(0);
  r.bias_ned[3] = Eigen::Vector3d(5, -8, 2);
  return r;
}

TEST(Settled, ATenthOfAPixelAndTenCentimetresAreTheLimits) {
  const CalibrationResult a = Estimate();
  EXPECT_TRUE(Settled(a, a));
  CalibrationResult b = a;
  b.camera.cx += 0.05;  // every image point moves 0.05 px
  EXPECT_TRUE(Settled(a, b));
  b.camera.cx += 0.1;
  EXPECT_FALSE(Settled(a, b));
  // The focal length moves the corners most: 0.1 % of 400 px moves a corner ~0.4 px.
  b = a;
  b.camera.fx *= 1.001;
  EXPECT_FALSE(Settled(a, b));
  b = a;
  b.bias_ned[3].x() += 0.05;
  EXPECT_TRUE(Settled(a, b));
  b.bias_ned[3].x() += 0.1;
  EXPECT_FALSE(Settled(a, b));
  b = a;
  b.bias_ned.clear();  // a source the other estimate lacks
  EXPECT_FALSE(Settled(a, b));
  b = a;
  b.mount.lever_arm_body.z() += 0.15;
  EXPECT_FALSE(Settled(a, b));
}

TEST(CalibrateFlight, RefusesNoFramesAndPassCountsOutOfRangeBeforeFlying) {
  const CalibrationResult a = Estimate();
  auto no_image = [](size_t) -> common::StatusOr<cv::Mat> {
    ADD_FAILURE() << "no frame should be read";
    return cv::Mat();
  };
  CalibrationFlightOptions o;
  auto empty = CalibrateFlight(nullptr, a.camera, a.mount, {}, no_image, {}, o);
  EXPECT_EQ(empty.status().code(), common::StatusCode::kInvalidArgument);
  const std::vector<CalibrationFrame> one(1);
  o.iterations = 0;
  auto none = CalibrateFlight(nullptr, a.camera, a.mount, one, no_image, {}, o);
  EXPECT_EQ(none.status().code(), common::StatusCode::kInvalidArgument);
  EXPECT_NE(none.status().message().find("1-100"), std::string::npos);
  o.iterations = 3;
  o.max_error_m = -1;
  EXPECT_EQ(CalibrateFlight(nullptr, a.camera, a.mount, one, no_image, {}, o).status().code(),
            common::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace navmark::calib
