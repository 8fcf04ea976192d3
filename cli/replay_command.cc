// navmark-onboard replay FLIGHT --frames-to DIR --ins-to HOST:PORT [--speed N] [--ins-rate HZ]
// Plays a flight folder into the live mode as the aircraft would: the INS's lines to a UDP
// port and the frames into a folder (each renamed into place, named by its time), at the
// flight's own pace or N times faster, so that `fly` is tested without an aircraft.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "cli/commands.h"
#include "cli/track_flags.h"
#include "client/live/ins_line.h"
#include "client/live/udp.h"
#include "common/atomic_file.h"
#include "common/ins_sample.h"
#include "common/progress.h"
#include "flight/flight_folder.h"

namespace navmark::cli {
namespace fs = std::filesystem;
namespace live = client::live;

namespace {

struct ReplayFlags {
  std::string flight_dir, frames_to, ins_to = "127.0.0.1:10120";
  double speed = 1, ins_rate_hz = 0, lead_s = 1;
  int64_t max_frames = 0;
  bool quiet = false;
};

// The INS sample a fraction w of the way from frame a's to frame b's; its dvar the same
// fraction of b's (what the INS's position gained over that stretch).
live::TimedIns Between(const flight::FramePose& a, const flight::FramePose& b, double w,
                       double w_prev) {
  live::TimedIns s;
  s.time_s = a.time_s + (b.time_s - a.time_s) * w;
  client::InsSample& o = s.ins;
  o = common::Interpolate(a.ins, b.ins, w);
  o.dvar_n_m2 = b.ins.dvar_n_m2 * (w - w_prev);
  o.dvar_e_m2 = b.ins.dvar_e_m2 * (w - w_prev);
  o.dvar_d_m2 = b.ins.dvar_d_m2 * (w - w_prev);
  return s;
}

common::Status Replay(const ReplayFlags& f) {
  auto flight = flight::ReadFlight(f.flight_dir);
  if (!flight.ok()) return flight.status();
  if (!(f.speed > 0)) return Failure("--speed must be positive");
  std::error_code ec;
  if (!fs::is_directory(f.frames_to, ec)) {
    return Failure("the frame folder '" + f.frames_to +
                   "' does not exist: create it (the one `fly "
                   "--frames` watches)");
  }
  auto tx = live::UdpSender::Open(f.ins_to);
  if (!tx.ok()) return Failure(tx.status().message() + " (--ins-to)");
  const auto& frames = flight->frames;
  const int64_t n =
      f.max_frames > 0 ? std::min<int64_t>(f.max_frames, frames.size()) : int64_t(frames.size());
  if (n == 0) return Failure("the flight has no frames");
  using clock = std::chrono::steady_clock;
  // The first INS sample, then --lead seconds for `fly` to start its navigator.
  auto send = [&](const live::TimedIns& s) {
    if (auto st = tx->Send(live::FormatInsLine(s) + "\n"); !st.ok()) {
      std::fprintf(stderr, "warning: %s\n", st.message().c_str());
    }
  };
  live::TimedIns first{frames[0].time_s, frames[0].ins};
  first.ins.dvar_n_m2 = first.ins.dvar_e_m2 = first.ins.dvar_d_m2 = 0;
  send(first);
  std::this_thread::sleep_for(std::chrono::duration<double>(f.lead_s));
  const auto start = clock::now();
  auto at = [&](double t) {
    return start + std::chrono::duration_cast<clock::duration>(
                       std::chrono::duration<double>((t - frames[0].time_s) / f.speed));
  };
  std::unique_ptr<common::ProgressBar> bar;
  if (!f.quiet) bar = std::make_unique<common::ProgressBar>("replaying", n);
  int64_t late = 0;
  for (int64_t i = 0; i < n; ++i) {
    const flight::FramePose& p = frames[i];
    if (i > 0) {
      // The INS between the frames, at --ins-rate (the frame's own sample last).
      const double dt = p.time_s - frames[i - 1].time_s;
      const int steps = f.ins_rate_hz > 0 ? std::max(1, int(std::lround(dt * f.ins_rate_hz))) : 1;
      for (int k = 1; k <= steps; ++k) {
        const double w = double(k) / steps;
        live::TimedIns s = Between(frames[i - 1], p, w, double(k - 1) / steps);
        if (k == steps) s = {p.time_s, p.ins};
        std::this_thread::sleep_until(at(s.time_s));
        send(s);
      }
    }
    std::this_thread::sleep_until(at(p.time_s));
    if (clock::now() - at(p.time_s) > std::chrono::milliseconds(50)) ++late;
    // The frame, renamed into place under its time, as a camera's writer would.
    std::ifstream in(fs::path(f.flight_dir) / p.image, std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    char name[64];
    std::snprintf(name, sizeof name, "%.6f.png", p.time_s);
    const fs::path tmp = fs::path(f.frames_to) / (std::string(".") + name + ".tmp");
    {
      std::ofstream out(tmp, std::ios::binary);
      out << bytes.str();
    }
    fs::rename(tmp, fs::path(f.frames_to) / name, ec);
    if (ec) return Failure("cannot write a frame into '" + f.frames_to + "': " + ec.message());
    if (bar) bar->Update(i + 1, "t=" + std::to_string(int(p.time_s)) + " s");
  }
  if (bar) bar->Finish();
  std::printf("replayed %lld frames of %s at %gx into %s, INS to %s%s\n", static_cast<long long>(n),
              flight->info.name.c_str(), f.speed, f.frames_to.c_str(), f.ins_to.c_str(),
              late ? (", " + std::to_string(late) + " frames late by > 50 ms").c_str() : "");
  return common::OkStatus();
}

}  // namespace

void RegisterReplay(CLI::App& app, GlobalFlags&, Action& action) {
  static ReplayFlags f;
  CLI::App* cmd = app.add_subcommand(
      "replay", "play a flight folder into the live mode: frames into a folder, INS to UDP");
  cmd->footer(
      "Sends the flight's INS solution (poses.csv) as INS lines (docs/formats.md) to a UDP port\n"
      "and writes its frames into a folder, each renamed into place under its time, at the\n"
      "flight's pace (--speed 1) or faster. The first INS line goes --lead seconds before the\n"
      "first frame, for `fly` to start. With --ins-rate the INS lines come at that rate between\n"
      "the frames (interpolated), as a real INS streams them.\n\n"
      "Example:\n"
      "  navmark-onboard replay flights/pass --frames-to /tmp/camera --ins-to 127.0.0.1:10120 "
      "--speed 4");
  cmd->add_option("flight", f.flight_dir, "flight folder")->required();
  cmd->add_option("--frames-to", f.frames_to, "folder to write the frames into")->required();
  cmd->add_option("--ins-to", f.ins_to, "UDP HOST:PORT to send the INS lines to")
      ->capture_default_str();
  cmd->add_option("--speed", f.speed, "times the flight's own pace")->capture_default_str();
  cmd->add_option("--ins-rate", f.ins_rate_hz,
                  "INS lines per second between frames (0: one per frame)")
      ->capture_default_str();
  cmd->add_option("--lead", f.lead_s, "seconds between the first INS line and the first frame")
      ->capture_default_str();
  cmd->add_option("--frames", f.max_frames, "stop after this many frames");
  cmd->add_flag("-q,--quiet", f.quiet, "no progress bar");
  cmd->callback([&] { action = [&] { return Report(Replay(f)); }; });
}

}  // namespace navmark::cli
