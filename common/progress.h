// A terminal progress bar for long jobs (ingest, preload). Redraws in place on a TTY; on a
// pipe or CI log it prints a line every 10 % instead, so logs stay short.
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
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

}  // namespace navmark::common
