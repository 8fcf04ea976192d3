#include "common/progress.h"

#include <gtest/gtest.h>

namespace navmark::common {
namespace {

// The lazy bar is made at the first report (with the job's total), names its unit, and draws
// nothing when disabled or when the job never started.
TEST(LazyProgressBar, DrawsFromTheFirstReportOnlyWhenEnabled) {
  ::testing::internal::CaptureStderr();
  {
    LazyProgressBar bar("rendering", true, "frames");
    auto report = bar.Callback();
    report(3, 3);
    bar.Finish();
  }
  const std::string drawn = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(drawn.find("rendering"), std::string::npos) << drawn;
  EXPECT_NE(drawn.find("3 frames"), std::string::npos) << drawn;
  EXPECT_NE(drawn.find("100"), std::string::npos) << drawn;

  ::testing::internal::CaptureStderr();
  {
    LazyProgressBar quiet("upload", false, "batches");
    quiet.Callback()(1, 2);
    quiet.Finish();
    LazyProgressBar never("survey");
    never.Finish();
  }
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

}  // namespace
}  // namespace navmark::common
