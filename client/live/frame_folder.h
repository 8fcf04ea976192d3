// Frames as a camera process writes them into a folder: each a PNG, renamed into place when
// complete (a name starting with '.' is a file still being written and is not read). A frame
// named by its capture time on the INS clock, in seconds ("12.500000.png", any digits and one
// point), carries that time; any other name is timed by its arrival. Watched with inotify, so
// an hour of frames costs nothing to look through.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "common/status.h"

namespace navmark::client::live {

struct FrameFile {
  std::string path;
  bool timed = false;    // the name carried the capture time
  double time_s = 0;     // when timed
  double arrival_s = 0;  // steady clock, seconds, when it was seen
};

class FrameFolder {
 public:
  // NOT_FOUND when the folder does not exist. Frames already in it are not read: the live
  // mode navigates from the frames that come.
  static common::StatusOr<FrameFolder> Watch(const std::string& dir);
  FrameFolder(FrameFolder&& o) noexcept;
  FrameFolder& operator=(FrameFolder&&) = delete;
  ~FrameFolder();
  // The newest frame that appeared since the last call, waiting up to timeout_ms for one; the
  // frames that appeared before it (and were passed over: the navigator takes the newest,
  // never a queue) are added to *dropped.
  common::StatusOr<std::optional<FrameFile>> Newest(int timeout_ms, int64_t* dropped);
  const std::string& dir() const { return dir_; }

 private:
  FrameFolder(std::string dir, int fd) : dir_(std::move(dir)), fd_(fd) {}
  std::string dir_;
  int fd_ = -1;
};

// The capture time a frame's name carries ("12.5.png" -> 12.5), or nullopt.
std::optional<double> TimeFromFrameName(const std::string& file_name);

}  // namespace navmark::client::live
