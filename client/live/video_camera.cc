#include "client/live/video_camera.h"

#include <chrono>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "common/log.h"

namespace navmark::client::live {
namespace {

double SteadyNow() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

bool AllDigits(const std::string& s) {
  return !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
}

// Opens the spec with the backend it names: an index or /dev/video* through V4L2, a pipeline
// through GStreamer, a file through FFmpeg or OpenCV's MJPEG reader.
bool OpenCapture(cv::VideoCapture& cap, const std::string& spec) {
  if (AllDigits(spec)) return cap.open(std::stoi(spec), cv::CAP_V4L2);
  if (spec.rfind("/dev/video", 0) == 0) return cap.open(spec, cv::CAP_V4L2);
  if (spec.find('!') != std::string::npos) return cap.open(spec, cv::CAP_GSTREAMER);
  // A file through FFmpeg, else OpenCV's own MJPEG reader; not through every backend in turn
  // (GStreamer's, tried on a file that is no video, loads its plugin registry and leaks it).
  return cap.open(spec, cv::CAP_FFMPEG) || cap.open(spec, cv::CAP_OPENCV_MJPEG);
}

}  // namespace

// Keeps videoio out of the header.
class CaptureHolder {
 public:
  cv::VideoCapture cap;
};

common::StatusOr<std::unique_ptr<VideoCamera>> VideoCamera::Open(const std::string& spec) {
  if (spec.empty()) return common::InvalidArgument("no camera given");
  std::unique_ptr<VideoCamera> c(new VideoCamera());
  c->spec_ = spec;
  c->capture_ = std::make_unique<CaptureHolder>();
  std::error_code ec;
  c->is_file_ =
      !AllDigits(spec) && spec.rfind("/dev/", 0) != 0 && spec.find('!') == std::string::npos;
  if (c->is_file_ && !std::filesystem::is_regular_file(spec, ec)) {
    return common::NotFound("camera '" + spec +
                            "' is neither a device (/dev/videoN or its index), a GStreamer "
                            "pipeline (with '!', ending in appsink) nor a video file");
  }
  if (!OpenCapture(c->capture_->cap, spec)) {
    return common::Unavailable(
        "cannot open the camera '" + spec +
        "': check that it exists and is not in use (v4l2-ctl --list-devices), or that the "
        "GStreamer pipeline runs on its own (gst-launch-1.0)");
  }
  c->describe_ = spec + " (" + c->capture_->cap.getBackendName() + ")";
  if (c->is_file_) {
    c->file_fps_ = c->capture_->cap.get(cv::CAP_PROP_FPS);
    if (!(c->file_fps_ > 0 && c->file_fps_ < 1000)) c->file_fps_ = 1;
  }
  c->reader_ = std::thread([p = c.get()] { p->Run(); });
  return c;
}

VideoCamera::~VideoCamera() {
  stop_ = true;
  if (reader_.joinable()) reader_.join();
}

void VideoCamera::Run() {
  cv::VideoCapture& cap = capture_->cap;
  cv::Mat frame, grey;
  const double start = SteadyNow();
  int64_t n = 0;
  while (!stop_) {
    if (is_file_) {
      // A file plays at its frame rate, as the camera it stands for would deliver it.
      const double due = start + double(n) / file_fps_;
      while (!stop_ && SteadyNow() < due) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    if (stop_) break;
    if (!cap.isOpened() || !cap.read(frame) || frame.empty()) {
      if (is_file_) {
        ended_ = true;
        cv_.notify_all();
        return;
      }
      // Stopped delivering, or gone (unplugged, its driver reset): opened again each second.
      common::log::Warn("camera_lost", {{"camera", spec_},
                                        {"what_to_do",
                                         "check its cable and driver; "
                                         "navigating on the INS meanwhile"}});
      cap.release();
      while (!stop_) {
        std::this_thread::sleep_for(std::chrono::seconds(1));
        if (OpenCapture(cap, spec_)) {
          ++reopened_;
          common::log::Info("camera_back", {{"camera", spec_}});
          break;
        }
      }
      continue;
    }
    if (frame.channels() == 3) {
      cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
    } else if (frame.channels() == 4) {
      cv::cvtColor(frame, grey, cv::COLOR_BGRA2GRAY);
    } else {
      grey = frame;
    }
    if (grey.depth() != CV_8U) grey.convertTo(grey, CV_8U);
    CameraFrame f;
    f.grey = grey.clone();
    f.arrival_s = SteadyNow();
    f.index = n++;
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (newest_) ++passed_over_;
      newest_ = std::move(f);
    }
    cv_.notify_all();
  }
}

std::optional<CameraFrame> VideoCamera::Newest(int timeout_ms, int64_t* dropped) {
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait_for(lock, std::chrono::milliseconds(timeout_ms),
               [&] { return newest_.has_value() || ended_.load(); });
  if (dropped) *dropped += passed_over_;
  passed_over_ = 0;
  std::optional<CameraFrame> out = std::move(newest_);
  newest_.reset();
  return out;
}

}  // namespace navmark::client::live
