// Elapsed wall time on the steady clock, for the per-stage timings that runs and reports
// print. The one timer of the project.
#pragma once

#include <chrono>

namespace navmark::common {

class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  void Restart() { start_ = std::chrono::steady_clock::now(); }
  double Ms() const { return std::chrono::duration<double, std::milli>(Elapsed()).count(); }
  double Seconds() const { return std::chrono::duration<double>(Elapsed()).count(); }

 private:
  std::chrono::steady_clock::duration Elapsed() const {
    return std::chrono::steady_clock::now() - start_;
  }
  std::chrono::steady_clock::time_point start_;
};

}  // namespace navmark::common
