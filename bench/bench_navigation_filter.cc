// The navigation solution's cost per frame: one INS sample and one fix through the single INS
// error filter and through the bank the navigator uses (client/fusion/multiple_model_filter.h:
// two members, mixed at every fix), on the same synthetic flight in one run, alternating, so
// that the ratio stands beside its baseline on a shared, noisy machine. The flight: an INS
// 1 km off drifting as a tactical unit does, fixes with 0.5 m white errors at 0.5 Hz.
//
//   build/bin/bench_navigation_filter [--frames 2000] [--repeats 9]
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

#include "client/fusion/multiple_model_filter.h"
#include "common/geodesy.h"

using namespace navmark;
using client::fusion::FixReading;
using client::fusion::FusionOptions;
using client::fusion::InsReading;

namespace {

struct Frame {
  InsReading ins;
  FixReading fix;
};

std::vector<Frame> Flight(int frames) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0, 1);
  const common::Geodetic start{0.82, -1.73, 1980};
  Eigen::Vector3d ins_error(1000 * n(rng), 1000 * n(rng), 10 * n(rng));
  Eigen::Vector2d v(0.05 * n(rng), 0.05 * n(rng));
  std::vector<Frame> out;
  for (int k = 0; k < frames; ++k) {
    const double dt = 2;
    v += 0.01 * std::sqrt(dt) * Eigen::Vector2d(n(rng), n(rng));
    ins_error.head<2>() += v * dt;
    const common::Geodetic truth = common::LocalNed(start).FromNed({0, 100.0 * k, 0});
    Frame f;
    f.ins.time_s = dt * k;
    f.ins.position = common::LocalNed(truth).FromNed(ins_error);
    f.ins.cov_ned = Eigen::Vector3d(1e6, 1e6, 109).asDiagonal();
    f.fix.position = common::LocalNed(truth).FromNed({0.5 * n(rng), 0.5 * n(rng), 0.5 * n(rng)});
    f.fix.cov_ned = Eigen::Matrix3d::Identity() * 0.25;
    out.push_back(f);
  }
  return out;
}

// Nanoseconds per frame (Predict + Update) over the flight; fixes used, to check the work.
template <class Filter>
std::pair<double, int> Run(const std::vector<Frame>& flight, const FusionOptions& o) {
  Filter f(o);
  const auto t0 = std::chrono::steady_clock::now();
  for (const Frame& fr : flight) {
    if (!f.Predict(fr.ins).ok()) std::abort();
    f.Update(fr.fix);
  }
  const double ns =
      std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
  return {ns / double(flight.size()), f.fixes_used()};
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "The navigation solution's cost per frame: the single INS error filter against the "
      "bank of map hypotheses, on the same flight"};
  int frames = 2000, repeats = 9;
  app.add_option("--frames", frames, "frames of the flight (0.5 Hz)")
      ->check(CLI::Range(10, 1000000))
      ->capture_default_str();
  app.add_option("--repeats", repeats, "runs of each, alternating; the median is reported")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  const std::vector<Frame> flight = Flight(frames);
  FusionOptions single;
  single.adapt_map = false;
  const FusionOptions bank;  // the navigator's default
  std::vector<double> a, b, c;
  int used_a = 0, used_b = 0, used_c = 0;
  for (int r = 0; r < repeats; ++r) {
    auto [ta, ua] = Run<client::fusion::InsErrorFilter>(flight, single);
    auto [tb, ub] = Run<client::fusion::MultipleModelFilter>(flight, single);
    auto [tc, uc] = Run<client::fusion::MultipleModelFilter>(flight, bank);
    a.push_back(ta), b.push_back(tb), c.push_back(tc);
    used_a = ua, used_b = ub, used_c = uc;
  }
  const double ma = Median(a), mb = Median(b), mc = Median(c);
  std::printf("%d frames, %d runs each (median), ns per frame (INS sample + fix):\n", frames,
              repeats);
  std::printf("  InsErrorFilter (baseline)          %8.0f ns  fixes used %d\n", ma, used_a);
  std::printf("  MultipleModelFilter, one member    %8.0f ns  %.2fx  fixes used %d\n", mb, mb / ma,
              used_b);
  std::printf("  MultipleModelFilter, two (default) %8.0f ns  %.2fx  fixes used %d\n", mc, mc / ma,
              used_c);
  return 0;
}
