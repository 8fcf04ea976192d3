#include "common/progress.h"

#include <unistd.h>

#include <algorithm>
#include <utility>

namespace navmark::common {

ProgressBar::ProgressBar(std::string label, int64_t total, std::FILE* out)
    : label_(std::move(label)), total_(std::max<int64_t>(total, 1)), out_(out) {
  tty_ = out_ != nullptr && isatty(fileno(out_));
  start_ = last_draw_ = std::chrono::steady_clock::now();
}

void ProgressBar::Update(int64_t done, const std::string& status) {
  done_ = std::min(done, total_);
  status_ = status;
  auto now = std::chrono::steady_clock::now();
  if (tty_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  Draw(false);
}

void ProgressBar::Finish(const std::string& status) {
  if (finished_) return;
  finished_ = true;
  done_ = total_;
  if (!status.empty()) status_ = status;
  Draw(true);
}

void ProgressBar::Draw(bool final) {
  if (out_ == nullptr) return;
  double frac = static_cast<double>(done_) / static_cast<double>(total_);
  double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (!tty_) {
    int decile = static_cast<int>(frac * 10.0);
    // 100 % is printed once, by Finish.
    if (!final && (decile == last_decile_ || decile >= 10)) return;
    last_decile_ = decile;
    std::fprintf(out_, "%s: %3d%% %s (%.1f s)\n", label_.c_str(), static_cast<int>(frac * 100),
                 status_.c_str(), elapsed);
    std::fflush(out_);
    return;
  }
  constexpr int kWidth = 30;
  int filled = static_cast<int>(frac * kWidth);
  std::string bar(filled, '#');
  bar.resize(kWidth, '-');
  std::string eta;
  if (frac > 0.02 && !final) {
    eta = " eta " + std::to_string(static_cast<int>(elapsed / frac - elapsed)) + " s";
  }
  std::fprintf(out_, "\r%s [%s] %3d%% %s%s\033[K", label_.c_str(), bar.c_str(),
               static_cast<int>(frac * 100), status_.c_str(), eta.c_str());
  if (final) std::fprintf(out_, " (%.1f s)\n", elapsed);
  std::fflush(out_);
}

LazyProgressBar::LazyProgressBar(std::string label, bool enabled, std::string unit)
    : label_(std::move(label)), unit_(std::move(unit)), enabled_(enabled) {}

std::function<void(int64_t, int64_t)> LazyProgressBar::Callback() {
  return [this](int64_t done, int64_t total) {
    if (!enabled_) return;
    if (!bar_) bar_ = std::make_unique<ProgressBar>(label_, total);
    bar_->Update(done, unit_.empty() ? std::string() : std::to_string(done) + " " + unit_);
  };
}

void LazyProgressBar::Finish() {
  if (bar_) bar_->Finish();
}

}  // namespace navmark::common
