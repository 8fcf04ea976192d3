// navmark-camera as an integrator runs it: a video file (written by OpenCV's own MJPEG writer)
// stands for the camera; the grabber writes its frames grey into the folder fly watches, keeps
// only the newest --keep of them, and accounts for every frame it read.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>

#include "flight/frame_image.h"
#include "support/test_files.h"

namespace {
namespace fs = std::filesystem;

std::string RunCommand(const std::string& cmd, int* rc) {
  std::string out;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  char buf[512];
  while (p && std::fgets(buf, sizeof buf, p)) out += buf;
  *rc = p ? WEXITSTATUS(pclose(p)) : -1;
  return out;
}

TEST(CameraGrabber, WritesTheCamerasFramesIntoTheFolderAndKeepsItSmall) {
  navmark::testing::TempDir dir;
  const std::string video = dir.Path("camera.avi");
  {
    cv::VideoWriter w(video, cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25,
                      cv::Size(320, 240), true);
    ASSERT_TRUE(w.isOpened());
    for (int i = 0; i < 30; ++i) {
      cv::Mat f(240, 320, CV_8UC3, cv::Scalar(30, 60, 90));
      cv::circle(f, cv::Point(10 * i, 120), 12, cv::Scalar(255, 255, 255), cv::FILLED);
      w.write(f);
    }
  }
  const std::string to = dir.Path("frames");
  fs::create_directories(to);
  int rc = -1;
  const std::string out = RunCommand(
      std::string(NAVMARK_CAMERA_BINARY) + " --video " + video + " --to " + to + " --keep 5 -q",
      &rc);
  ASSERT_EQ(rc, 0) << out;
  long long written = -1, passed = -1;
  const auto at = out.find("navmark-camera: ", out.find('\n'));
  ASSERT_NE(at, std::string::npos) << out;
  ASSERT_EQ(std::sscanf(out.c_str() + at, "navmark-camera: %lld frames written, %lld passed over",
                        &written, &passed),
            2)
      << out;
  EXPECT_EQ(written + passed, 30) << "every frame of the camera written or counted: " << out;
  EXPECT_GE(written, 20) << "a PNG of 320x240 is written well within a frame at 25 fps";
  std::vector<fs::path> left;
  for (const auto& e : fs::directory_iterator(to)) left.push_back(e.path());
  ASSERT_EQ(left.size(), 5u) << "the newest --keep frames, nothing half-written";
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left.back().filename().string(), "frame-00000029.png") << "the last frame is kept";
  for (const auto& p : left) {
    auto grey = navmark::flight::ReadFrameGrey(p.string());
    ASSERT_TRUE(grey.ok()) << p << ": " << grey.status().ToString();
    EXPECT_EQ(grey->type(), CV_8UC1);
    EXPECT_EQ(grey->cols, 320);
    EXPECT_EQ(grey->rows, 240);
  }
  // The last frame's circle at x = 290, in grey.
  auto last = navmark::flight::ReadFrameGrey(left.back().string());
  ASSERT_TRUE(last.ok());
  EXPECT_GT(last->at<uint8_t>(120, 290), 200);
  EXPECT_LT(last->at<uint8_t>(120, 100), 100);
}

TEST(CameraGrabber, SaysWhatIsWrongWithItsArguments) {
  navmark::testing::TempDir dir;
  int rc = -1;
  std::string out = RunCommand(
      std::string(NAVMARK_CAMERA_BINARY) + " --video /dev/video99 --to " + dir.Path("nowhere"),
      &rc);
  EXPECT_EQ(rc, 1);
  EXPECT_NE(out.find("does not exist: create it"), std::string::npos) << out;
  fs::create_directories(dir.Path("f"));
  out = RunCommand(
      std::string(NAVMARK_CAMERA_BINARY) + " --video /dev/video99 --to " + dir.Path("f"), &rc);
  EXPECT_EQ(rc, 1);
  EXPECT_NE(out.find("cannot open the camera '/dev/video99'"), std::string::npos) << out;
}

}  // namespace
