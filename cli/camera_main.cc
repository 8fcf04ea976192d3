// navmark-camera --video DEVICE|PIPELINE|FILE --to DIR: the camera's grabber for the live mode.
// Reads a camera through OpenCV's videoio and writes each frame, grey, as a PNG renamed into
// the folder `navmark-onboard fly --frames DIR` watches (fly times it on arrival). Its own
// process because Debian's videoio brings GDAL and libpq along, which navmark-onboard does not
// link (client/live/CMakeLists.txt). Keeps only the newest --keep frames in the folder.
#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <deque>
#include <filesystem>

#include "client/live/video_camera.h"
#include "common/log.h"
#include "flight/frame_image.h"

namespace {
namespace fs = std::filesystem;
std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

int Fail(const std::string& message) {
  std::fprintf(stderr, "error: %s\n", message.c_str());
  return 1;
}

struct Flags {
  std::string video, to;
  int keep = 16;
  int64_t frames = 0;
  bool quiet = false;
};

int Grab(const Flags& f) {
  if (f.keep < 2)
    return Fail("--keep must be at least 2 (fly reads the newest while one is written)");
  std::error_code ec;
  if (!fs::is_directory(f.to, ec)) {
    return Fail("the frame folder '" + f.to +
                "' does not exist: create it (and give fly the same "
                "--frames)");
  }
  auto cam = navmark::client::live::VideoCamera::Open(f.video);
  if (!cam.ok()) return Fail(cam.status().message());
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  std::printf("navmark-camera: %s -> %s\n", (*cam)->describe().c_str(), f.to.c_str());
  std::fflush(stdout);
  std::deque<fs::path> written;
  int64_t n = 0, passed_over = 0, failed = 0;
  while (!g_stop && (f.frames <= 0 || n < f.frames)) {
    auto frame = (*cam)->Newest(500, &passed_over);
    if (!frame) {
      if ((*cam)->ended()) break;
      continue;
    }
    char name[48];
    std::snprintf(name, sizeof name, "frame-%08lld.png", static_cast<long long>(frame->index));
    const fs::path tmp = fs::path(f.to) / (std::string(".") + name + ".tmp");
    const fs::path dest = fs::path(f.to) / name;
    if (auto s = navmark::flight::WriteFrameGrey(tmp.string(), frame->grey); !s.ok()) {
      if (failed++ % 100 == 0) {
        navmark::common::log::Warn("frame_not_written",
                                   {{"error", s.message()}, {"what_to_do", "check the disk"}});
      }
      fs::remove(tmp, ec);
      continue;
    }
    fs::rename(tmp, dest, ec);
    if (ec) {
      fs::remove(tmp, ec);
      continue;
    }
    ++n;
    written.push_back(dest);
    // fly has taken or passed over all but the newest few: the folder does not grow.
    while (int(written.size()) > f.keep) {
      fs::remove(written.front(), ec);
      written.pop_front();
    }
    if (!f.quiet) {
      std::printf("\rnavmark-camera: %lld frames", static_cast<long long>(n));
      std::fflush(stdout);
    }
  }
  if (!f.quiet) std::printf("\n");
  std::printf(
      "navmark-camera: %lld frames written, %lld passed over (the writer was behind the "
      "camera), %lld not written, camera reopened %lld times\n",
      static_cast<long long>(n), static_cast<long long>(passed_over),
      static_cast<long long>(failed), static_cast<long long>((*cam)->reopened()));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "navmark-camera: a camera's frames into the folder navmark-onboard fly watches.\n"
      "\n"
      "Examples:\n"
      "  navmark-camera --video /dev/video0 --to /run/camera\n"
      "  navmark-camera --video 'v4l2src device=/dev/video2 ! videoconvert ! appsink' --to "
      "/run/camera\n"
      "  navmark-onboard fly --frames /run/camera --ins 0.0.0.0:10120 --nmea /dev/ttyUSB0 ...",
      "navmark-camera"};
  Flags f;
  app.add_option("--video", f.video,
                 "/dev/videoN (or N), a GStreamer pipeline ending in appsink, or a video file "
                 "(played at its frame rate)")
      ->required();
  app.add_option("--to", f.to, "the frame folder (fly's --frames)")->required();
  app.add_option("--keep", f.keep, "frames kept in the folder, the oldest deleted")
      ->capture_default_str();
  app.add_option("--frames", f.frames, "stop after this many frames (0: never)");
  app.add_flag("-q,--quiet", f.quiet, "no running count");
  app.footer(
      "Frames are written grey, each renamed into place as frame-NNNNNNNN.png; fly times them\n"
      "on arrival on the INS clock (docs/aircraft.md, \"Live\"). A camera that stops delivering\n"
      "is opened again every second; a video file ends the grabber at its end.");
  CLI11_PARSE(app, argc, argv);
  return Grab(f);
}
