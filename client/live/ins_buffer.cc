#include "client/live/ins_buffer.h"

#include <chrono>
#include <cmath>

namespace navmark::client::live {
namespace {

double Lerp(double a, double b, double w) { return a + (b - a) * w; }

}  // namespace

common::Status InsBuffer::Push(const TimedIns& s, double arrival_s) {
  std::lock_guard<std::mutex> l(mu_);
  if (!q_.empty() && !(s.time_s > q_.back().s.time_s)) {
    ++refused_;
    last_refusal_ = "INS sample at t=" + std::to_string(s.time_s) +
                    " s is not after the last one (t=" + std::to_string(q_.back().s.time_s) +
                    " s): out of order or repeated, skipped";
    return common::InvalidArgument(last_refusal_);
  }
  cum_n_ += s.ins.dvar_n_m2;
  cum_e_ += s.ins.dvar_e_m2;
  cum_d_ += s.ins.dvar_d_m2;
  q_.push_back({s, arrival_s, cum_n_, cum_e_, cum_d_});
  ++received_;
  while (q_.size() > 2 && q_.back().s.time_s - q_.front().s.time_s > keep_s_) q_.pop_front();
  cv_.notify_all();
  return common::OkStatus();
}

common::Status InsBuffer::PushLine(const std::string& line, double arrival_s) {
  auto s = ParseInsLine(line);
  if (!s.ok()) {
    std::lock_guard<std::mutex> l(mu_);
    ++refused_;
    last_refusal_ = s.status().message();
    return s.status();
  }
  return Push(*s, arrival_s);
}

common::StatusOr<InsSample> InsBuffer::At(double t, double since_s, double wait_s,
                                          double max_hold_s) {
  std::unique_lock<std::mutex> l(mu_);
  cv_.wait_for(l, std::chrono::duration<double>(std::max(wait_s, 0.0)),
               [&] { return !q_.empty() && q_.back().s.time_s >= t; });
  if (q_.empty()) return common::NotFound("no INS sample has arrived: is the INS sending?");
  // The cumulative dvar at a time, interpolated the same way.
  auto cum_at = [&](double tt, double* n, double* e, double* d) {
    if (tt <= q_.front().s.time_s) {
      *n = q_.front().cum_dvar_n, *e = q_.front().cum_dvar_e, *d = q_.front().cum_dvar_d;
      return;
    }
    for (size_t i = 1; i < q_.size(); ++i) {
      if (q_[i].s.time_s >= tt) {
        const Entry &a = q_[i - 1], &b = q_[i];
        const double w = (tt - a.s.time_s) / (b.s.time_s - a.s.time_s);
        *n = Lerp(a.cum_dvar_n, b.cum_dvar_n, w);
        *e = Lerp(a.cum_dvar_e, b.cum_dvar_e, w);
        *d = Lerp(a.cum_dvar_d, b.cum_dvar_d, w);
        return;
      }
    }
    *n = q_.back().cum_dvar_n, *e = q_.back().cum_dvar_e, *d = q_.back().cum_dvar_d;
  };
  InsSample out;
  if (q_.back().s.time_s < t) {
    if (t - q_.back().s.time_s > max_hold_s) {
      return common::NotFound("no INS sample within " + std::to_string(max_hold_s) +
                              " s of the frame's time t=" + std::to_string(t) +
                              " s (the newest is at t=" + std::to_string(q_.back().s.time_s) +
                              " s): is the INS's clock the frames' clock?");
    }
    out = q_.back().s.ins;
  } else if (q_.front().s.time_s >= t) {
    if (q_.front().s.time_s - t > max_hold_s) {
      return common::NotFound("the frame's time t=" + std::to_string(t) +
                              " s is older than every INS sample kept");
    }
    out = q_.front().s.ins;
  } else {
    size_t i = 1;
    while (q_[i].s.time_s < t) ++i;
    const InsSample &a = q_[i - 1].s.ins, &b = q_[i].s.ins;
    const double w = (t - q_[i - 1].s.time_s) / (q_[i].s.time_s - q_[i - 1].s.time_s);
    out = common::Interpolate(a, b, w);
  }
  // The variance the INS position gained since the previous frame: the samples' own dvar,
  // summed over what lies between. With one sample per frame it is that sample's.
  if (std::isfinite(since_s)) {
    double n0, e0, d0, n1, e1, d1;
    cum_at(since_s, &n0, &e0, &d0);
    cum_at(t, &n1, &e1, &d1);
    out.dvar_n_m2 = std::max(n1 - n0, 0.0);
    out.dvar_e_m2 = std::max(e1 - e0, 0.0);
    out.dvar_d_m2 = std::max(d1 - d0, 0.0);
  } else {
    out.dvar_n_m2 = out.dvar_e_m2 = out.dvar_d_m2 = 0;
  }
  return out;
}

std::optional<std::pair<TimedIns, double>> InsBuffer::Newest() const {
  std::lock_guard<std::mutex> l(mu_);
  if (q_.empty()) return std::nullopt;
  return std::make_pair(q_.back().s, q_.back().arrival_s);
}

std::optional<TimedIns> InsBuffer::BeforeNewest() const {
  std::lock_guard<std::mutex> l(mu_);
  if (q_.size() < 2) return std::nullopt;
  return q_[q_.size() - 2].s;
}

int64_t InsBuffer::received() const {
  std::lock_guard<std::mutex> l(mu_);
  return received_;
}
int64_t InsBuffer::refused() const {
  std::lock_guard<std::mutex> l(mu_);
  return refused_;
}
std::string InsBuffer::last_refusal() const {
  std::lock_guard<std::mutex> l(mu_);
  return last_refusal_;
}

}  // namespace navmark::client::live
