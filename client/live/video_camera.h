// Frames from a camera through OpenCV's VideoCapture: a V4L2 device (/dev/video0, or its
// index), a GStreamer pipeline (any source with a '!', ending in appsink), or a video file,
// played at its own frame rate (for trying fly without a camera). A thread reads the camera
// continuously and keeps only the newest frame, so the navigator never works through a queue
// and the driver's buffer never fills; what it passed over is counted as dropped. A camera
// that stops delivering or vanishes is opened again every second until it comes back.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <thread>

#include "common/status.h"

namespace navmark::client::live {

struct CameraFrame {
  cv::Mat grey;          // 8-bit, one channel
  double arrival_s = 0;  // steady clock, seconds, when it was read
  int64_t index = 0;     // counted from the first frame the camera delivered
};

class VideoCamera {
 public:
  // UNAVAILABLE, saying what was tried, when the camera cannot be opened at all.
  static common::StatusOr<std::unique_ptr<VideoCamera>> Open(const std::string& spec);
  ~VideoCamera();
  VideoCamera(const VideoCamera&) = delete;
  VideoCamera& operator=(const VideoCamera&) = delete;

  // The newest frame read since the last call, waiting up to timeout_ms for one; the frames
  // read before it and passed over are added to *dropped.
  std::optional<CameraFrame> Newest(int timeout_ms, int64_t* dropped);
  // A video file has played to its end (a device or a pipeline never ends: it is reopened).
  bool ended() const { return ended_; }
  // How often the camera stopped delivering and was opened again.
  int64_t reopened() const { return reopened_; }
  const std::string& describe() const { return describe_; }

 private:
  VideoCamera() = default;
  void Run();

  std::string spec_, describe_;
  bool is_file_ = false;
  double file_fps_ = 0;
  std::unique_ptr<class CaptureHolder> capture_;
  std::thread reader_;
  std::atomic<bool> stop_{false}, ended_{false};
  std::atomic<int64_t> reopened_{0};
  std::mutex mu_;
  std::condition_variable cv_;
  std::optional<CameraFrame> newest_;
  int64_t passed_over_ = 0;
};

}  // namespace navmark::client::live
