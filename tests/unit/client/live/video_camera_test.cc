// The camera through OpenCV's videoio, tried on a video file (OpenCV's own MJPEG writer and
// reader, so no codec library is needed): it plays at the file's rate, gives the newest frame
// grey at the file's size, counts what a slow reader passed over, and says when it ended.
#include "client/live/video_camera.h"

#include <gtest/gtest.h>

#include <chrono>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <thread>

#include "support/test_files.h"

namespace navmark::client::live {
namespace {

// `frames` colour frames of 160x120 at `fps`, frame i with a bright square at x = 4 i.
std::string WriteVideo(const navmark::testing::TempDir& dir, int frames, double fps) {
  const std::string path = dir.Path("camera.avi");
  cv::VideoWriter w(path, cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps,
                    cv::Size(160, 120), true);
  EXPECT_TRUE(w.isOpened());
  for (int i = 0; i < frames; ++i) {
    cv::Mat f(120, 160, CV_8UC3, cv::Scalar(40, 40, 40));
    cv::rectangle(f, cv::Rect(4 * i, 50, 20, 20), cv::Scalar(250, 250, 250), cv::FILLED);
    w.write(f);
  }
  return path;
}

// The square's left edge: the centre of row 60's bright pixels, less half its width.
double SquareX(const cv::Mat& grey) {
  double sum = 0, n = 0;
  for (int x = 0; x < grey.cols; ++x) {
    if (grey.at<uint8_t>(60, x) > 150) sum += x, n += 1;
  }
  return n > 0 ? sum / n - 9.5 : -100;
}

TEST(VideoCamera, PlaysAFileAtItsRateAndGivesTheNewestFrameGrey) {
  navmark::testing::TempDir dir;
  const std::string path = WriteVideo(dir, 20, 20);
  auto cam = VideoCamera::Open(path);
  ASSERT_TRUE(cam.ok()) << cam.status().ToString();
  int64_t dropped = 0, got = 0, last_index = -1;
  const auto t0 = std::chrono::steady_clock::now();
  while (!(*cam)->ended() || got + dropped < 20) {
    auto f = (*cam)->Newest(200, &dropped);
    if (!f) {
      if ((*cam)->ended()) break;
      continue;
    }
    ++got;
    EXPECT_EQ(f->grey.type(), CV_8UC1);
    EXPECT_EQ(f->grey.cols, 160);
    EXPECT_EQ(f->grey.rows, 120);
    EXPECT_GT(f->index, last_index);
    last_index = f->index;
    // The frame it says it is: the square where frame `index` drew it (to JPEG's blur).
    EXPECT_NEAR(SquareX(f->grey), 4.0 * double(f->index), 1.5) << "frame " << f->index;
    // A slow navigator: the frames read meanwhile are passed over, not queued.
    std::this_thread::sleep_for(std::chrono::milliseconds(120));
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_TRUE((*cam)->ended());
  EXPECT_EQ(got + dropped, 20) << "every frame either taken or counted as dropped";
  EXPECT_GE(dropped, 8) << "at 120 ms a frame against 50 ms, more than half are passed over";
  EXPECT_GE(s, 0.9) << "20 frames at 20 fps take a second, not as fast as they decode";
  EXPECT_EQ(last_index, 19) << "the last frame is the newest one given";
}

TEST(VideoCamera, RefusesWhatIsNoCameraSayingWhatItWanted) {
  navmark::testing::TempDir dir;
  auto none = VideoCamera::Open(dir.Path("missing.avi"));
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("neither a device"), std::string::npos);
  const std::string junk = dir.Path("junk.avi");
  FILE* f = std::fopen(junk.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs("not a video", f);
  std::fclose(f);
  auto bad = VideoCamera::Open(junk);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("cannot open the camera"), std::string::npos);
}

}  // namespace
}  // namespace navmark::client::live
