#include "client/live/frame_folder.h"

#include <poll.h>
#include <sys/inotify.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>

namespace navmark::client::live {
namespace {

double SteadyNow() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

bool IsFrameName(const std::string& name) {
  return !name.empty() && name[0] != '.' && name.size() > 4 &&
         name.compare(name.size() - 4, 4, ".png") == 0;
}

}  // namespace

std::optional<double> TimeFromFrameName(const std::string& name) {
  if (!IsFrameName(name)) return std::nullopt;
  const std::string stem = name.substr(0, name.size() - 4);
  int points = 0;
  for (char c : stem) {
    if (c == '.')
      ++points;
    else if (c < '0' || c > '9')
      return std::nullopt;
  }
  if (points > 1 || stem.empty() || stem == ".") return std::nullopt;
  const double t = std::strtod(stem.c_str(), nullptr);
  return std::isfinite(t) ? std::optional<double>(t) : std::nullopt;
}

common::StatusOr<FrameFolder> FrameFolder::Watch(const std::string& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    return common::NotFound("the frame folder '" + dir +
                            "' does not exist: create it, and point the camera's writer at it");
  }
  const int fd = inotify_init1(IN_NONBLOCK | IN_CLOEXEC);
  if (fd < 0) return common::Unavailable(std::string("inotify: ") + std::strerror(errno));
  // A frame is complete when it is renamed in (or, for a writer that does not rename, closed).
  if (inotify_add_watch(fd, dir.c_str(),
                        IN_MOVED_TO | IN_CLOSE_WRITE | IN_DELETE_SELF | IN_MOVE_SELF) < 0) {
    const std::string why = std::strerror(errno);
    close(fd);
    return common::Unavailable("cannot watch '" + dir + "': " + why);
  }
  return FrameFolder(dir, fd);
}

FrameFolder::FrameFolder(FrameFolder&& o) noexcept : dir_(std::move(o.dir_)), fd_(o.fd_) {
  o.fd_ = -1;
}

FrameFolder::~FrameFolder() {
  if (fd_ >= 0) close(fd_);
}

common::StatusOr<std::optional<FrameFile>> FrameFolder::Newest(int timeout_ms, int64_t* dropped) {
  pollfd p{fd_, POLLIN, 0};
  const int r = poll(&p, 1, timeout_ms);
  if (r < 0 && errno != EINTR)
    return common::Unavailable(std::string("poll: ") + std::strerror(errno));
  std::optional<FrameFile> newest;
  int64_t seen = 0;
  alignas(inotify_event) char buf[64 * 1024];
  while (true) {
    const ssize_t n = read(fd_, buf, sizeof buf);
    if (n <= 0) {
      if (n < 0 && errno != EAGAIN && errno != EINTR) {
        return common::Unavailable("reading the frame folder's events: " +
                                   std::string(std::strerror(errno)));
      }
      break;
    }
    const double now = SteadyNow();
    for (ssize_t off = 0; off < n;) {
      const auto* e = reinterpret_cast<const inotify_event*>(buf + off);
      off += ssize_t(sizeof(inotify_event) + e->len);
      if (e->mask & (IN_DELETE_SELF | IN_MOVE_SELF)) {
        return common::Unavailable("the frame folder '" + dir_ +
                                   "' was removed or moved: the camera's frames cannot arrive");
      }
      if (e->mask & IN_Q_OVERFLOW) continue;  // frames lost to the queue: newer ones follow
      if (!e->len) continue;
      const std::string name(e->name);
      if (!IsFrameName(name)) continue;
      FrameFile f;
      f.path = (std::filesystem::path(dir_) / name).string();
      f.arrival_s = now;
      if (auto t = TimeFromFrameName(name)) f.timed = true, f.time_s = *t;
      ++seen;
      // The newest by capture time when the names carry it, else by arrival.
      if (!newest || !f.timed || !newest->timed || f.time_s >= newest->time_s) newest = f;
    }
  }
  if (seen > 1 && dropped) *dropped += seen - 1;
  return newest;
}

}  // namespace navmark::client::live
