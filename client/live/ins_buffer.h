// The INS samples received so far (the last `keep_s` seconds of them), shared between the
// thread that receives them and the navigator and NMEA threads that read them: the sample at
// a frame's time (interpolated between the two around it), the newest one, and what was
// refused on the way in.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <string>

#include "client/live/ins_line.h"
#include "common/status.h"

namespace navmark::client::live {

class InsBuffer {
 public:
  explicit InsBuffer(double keep_s = 30) : keep_s_(keep_s) {}

  // A parsed sample, arrived at `arrival_s` (steady clock). Refused, the buffer unchanged:
  // a time not after the newest sample's (out of order or repeated).
  common::Status Push(const TimedIns& sample, double arrival_s);
  // A line as it came off the link: parsed, then pushed. Refusals are counted (refused()).
  common::Status PushLine(const std::string& line, double arrival_s);

  // The INS solution at time t: waits up to wait_s for a sample at or after t, then
  // interpolates between the two around it (position, attitude, covariance; dvar the share of
  // the variance growth since `since_s`, the previous frame's time). When none came after t,
  // the newest sample if it is within max_hold_s of t. NOT_FOUND otherwise (no sample near t).
  common::StatusOr<InsSample> At(double t, double since_s, double wait_s, double max_hold_s);

  // The newest sample and its arrival time (steady clock), if any.
  std::optional<std::pair<TimedIns, double>> Newest() const;
  // The one before the newest (speed and course), if any.
  std::optional<TimedIns> BeforeNewest() const;
  int64_t received() const;
  int64_t refused() const;
  std::string last_refusal() const;

 private:
  double keep_s_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  struct Entry {
    TimedIns s;
    double arrival_s;
    double cum_dvar_n, cum_dvar_e, cum_dvar_d;  // dvar summed from the first sample
  };
  std::deque<Entry> q_;
  double cum_n_ = 0, cum_e_ = 0, cum_d_ = 0;
  int64_t received_ = 0, refused_ = 0;
  std::string last_refusal_;
};

}  // namespace navmark::client::live
