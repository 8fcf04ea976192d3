// A terminal progress bar for long jobs (ingest, preload). Redraws in place on a TTY; on a
// pipe or CI log it prints a line every 10 % instead, so logs stay short.
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>

namespace navmark::common {

class ProgressBar {
 public:
  ProgressBar(std::string label, int64_t total, std::FILE* out = stderr);
  // Sets the number of units done and a short status text (e.g. "12,345 landmarks").
  void Update(int64_t done, const std::string& status = "");
  // Draws 100 % and ends the line.
  void Finish(const std::string& status = "");

 private:
  void Draw(bool final);
  std::string label_;
  int64_t total_;
  int64_t done_ = 0;
  std::string status_;
  std::FILE* out_;
  bool tty_;
  int last_decile_ = -1;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

// A bar for a job that reports (done, total) through a callback and learns its total only
// once it starts: made at the first report, so a job that fails before any work draws none.
// `unit` (e.g. "frames") adds "12 frames" beside the bar; `enabled` false draws nothing.
class LazyProgressBar {
 public:
  explicit LazyProgressBar(std::string label, bool enabled = true, std::string unit = "");
  // The callback to hand the job; it refers to this bar, which must outlive the job.
  std::function<void(int64_t done, int64_t total)> Callback();
  void Finish();

 private:
  std::string label_, unit_;
  bool enabled_;
  std::unique_ptr<ProgressBar> bar_;
};

}  // namespace navmark::common
