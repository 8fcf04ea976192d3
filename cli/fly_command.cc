// navmark-onboard fly --frames DIR --ins HOST:PORT|DEVICE --nmea SINK --out RUN [tracking flags]
// Live on board: INS lines from a UDP port or a serial device, frames as a camera writes them into
// a folder, the navigator and its navigation solution on each frame as it comes (the newest one:
// when the navigator falls behind the camera it drops frames, never queues them), and the solution
// out as NMEA 0183 to the autopilot. Writes the run folder `locate` writes (and live.csv) when
// it stops: SIGINT or SIGTERM, or --idle-exit with nothing arriving.
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "cli/commands.h"
#include "cli/nav_flags.h"
#include "cli/run_rows.h"
#include "cli/track_flags.h"
#include "client/live/frame_folder.h"
#include "client/live/ins_buffer.h"
#include "client/live/ins_link.h"
#include "client/live/nmea_sink.h"
#include "client/live/nmea_solution.h"
#include "client/navigator.h"
#include "common/atomic_file.h"
#include "common/log.h"
#include "flight/camera_file.h"
#include "flight/flight_folder.h"
#include "flight/frame_image.h"
#include "flight/run_folder.h"

namespace navmark::cli {
namespace fs = std::filesystem;
namespace live = client::live;

namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

double SteadyNow() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
double UtcNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

struct FlyFlags {
  TrackFlags track;
  NavFlags nav;
  std::string frames_dir, ins = "127.0.0.1:10120", nmea = "udp:127.0.0.1:10110", out, like;
  std::string name = "live";
  double nmea_rate_hz = 5, idle_exit_s = 0, camera_stall_s = 5;
  double utc_epoch = -1;  // Unix time of the INS clock's zero; < 0: from the first sample
  live::NmeaPolicy nmea_policy;
  int nmea_baud = 115200, ins_baud = 115200;
  bool overwrite = false, quiet = false;
};

// One frame's live figures (live.csv).
struct LiveRow {
  int64_t frame = 0;
  double time_s = 0;
  int64_t dropped_before = 0;  // frames passed over since the previous one processed
  double ins_wait_ms = 0, process_ms = 0;
  double latency_ms = -1;  // the frame's arrival to its NMEA sentence written
  std::string note;        // why it was not navigated ("" when it was)
  double arrival_s = 0;    // steady clock (not written)
};

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(q * double(v.size() - 1) + 0.5))];
}

// The NMEA thread's view of the navigator: the last frame's solution, and the frame whose
// sentence is still to be timed.
struct Shared {
  std::mutex mu;
  std::condition_variable cv;
  std::optional<live::SolutionSnapshot> snapshot;
  bool fresh = false;  // a new snapshot: send now
  int64_t fresh_frame = -1;
  double fresh_arrival_s = 0;
  std::map<int64_t, double> latency_ms;  // frame -> arrival to sentence
  int64_t sentences = 0, invalid = 0;
};

void NmeaLoop(const FlyFlags& f, live::InsBuffer& ins, live::NmeaSink& sink, Shared& sh,
              std::atomic<bool>& done, double utc_epoch) {
  const auto period = std::chrono::duration<double>(1.0 / f.nmea_rate_hz);
  int64_t errors = 0;
  while (!done) {
    std::optional<live::SolutionSnapshot> snap;
    int64_t frame = -1;
    double arrival = 0;
    {
      std::unique_lock<std::mutex> l(sh.mu);
      sh.cv.wait_for(l, period, [&] { return sh.fresh || done.load(); });
      snap = sh.snapshot;
      if (sh.fresh) frame = sh.fresh_frame, arrival = sh.fresh_arrival_s;
      sh.fresh = false;
    }
    auto newest = ins.Newest();
    if (!newest) continue;  // nothing to say before the INS has spoken
    const double age = SteadyNow() - newest->second;
    const live::NmeaFix fix = live::SolutionAt(snap, newest->first, ins.BeforeNewest(), age,
                                               utc_epoch + newest->first.time_s, f.nmea_policy);
    const std::string text = live::Gga(fix) + live::Rmc(fix) + live::Gst(fix);
    if (auto s = sink.Write(text); !s.ok() && errors++ % 100 == 0) {
      common::log::Warn("nmea_write_failed", {{"sink", sink.describe()}, {"error", s.message()}});
    }
    std::lock_guard<std::mutex> l(sh.mu);
    ++sh.sentences;
    sh.invalid += !fix.valid;
    if (frame >= 0) sh.latency_ms[frame] = (SteadyNow() - arrival) * 1e3;
  }
}

// live.csv, a row at a time: a navigated frame's row waits (briefly) for its NMEA sentence's
// latency, which the NMEA thread measures; the latencies are kept for the percentiles alone.
class LiveLog {
 public:
  common::Status Open(const std::string& path) {
    file_ = std::fopen(path.c_str(), "w");
    if (!file_) return common::Internal("cannot write '" + path + "': " + std::strerror(errno));
    std::fputs("frame,time_s,dropped_before,ins_wait_ms,process_ms,latency_ms,note\n", file_);
    std::fflush(file_);
    return common::OkStatus();
  }
  ~LiveLog() {
    if (file_) std::fclose(file_);
  }
  void Push(LiveRow row) { pending_.push_back(std::move(row)); }
  // Writes the rows whose latency is known (or that waited 2 s for it, or all of them).
  void Flush(Shared& sh, bool all) {
    const double now = SteadyNow();
    std::lock_guard<std::mutex> l(sh.mu);
    while (!pending_.empty()) {
      LiveRow& r = pending_.front();
      if (r.note.empty()) {
        auto it = sh.latency_ms.find(r.frame);
        if (it != sh.latency_ms.end()) {
          r.latency_ms = it->second;
          latencies_.push_back(it->second);
          sh.latency_ms.erase(it);
        } else if (!all && now - r.arrival_s < 2) {
          break;
        }
      }
      char b[256];
      std::snprintf(b, sizeof b, "%lld,%.6f,%lld,%.3f,%.3f,%.3f,", static_cast<long long>(r.frame),
                    r.time_s, static_cast<long long>(r.dropped_before), r.ins_wait_ms, r.process_ms,
                    r.latency_ms);
      if (file_) {
        std::fputs(b, file_);
        std::fputs((r.note + "\n").c_str(), file_);
      }
      pending_.pop_front();
    }
    if (file_) std::fflush(file_);
  }
  const std::vector<double>& latencies() const { return latencies_; }

 private:
  FILE* file_ = nullptr;
  std::deque<LiveRow> pending_;
  std::vector<double> latencies_;
};

// The camera the aircraft flies: --camera FILE, or a flight folder's (--like).
common::Status CameraFor(const FlyFlags& f, std::string* settings, common::PinholeIntrinsics* k,
                         common::CameraMount* m) {
  if (!f.like.empty()) {
    NAVMARK_ASSIGN_OR_RETURN(auto flight, flight::ReadFlight(f.like, /*check_frames=*/false));
    *settings = flight.info.settings_json;
    return ChooseCamera(flight.info, f.track.camera_file, k, m);
  }
  if (f.track.camera_file.empty()) {
    return common::InvalidArgument(
        "fly needs the camera: --camera FILE (navmark calibrate writes one), or --like FLIGHT "
        "to take a flight folder's camera and INS model");
  }
  NAVMARK_ASSIGN_OR_RETURN(auto file, flight::ReadCameraFile(f.track.camera_file));
  *k = file.camera;
  *m = file.mount;
  return common::OkStatus();
}

// What fly opens before it navigates, every input checked.
struct FlyInputs {
  common::DescriptorKind kind;
  std::string settings = "{}";  // the --like flight's settings (its INS model)
  common::PinholeIntrinsics camera;
  common::CameraMount mount;
  client::fusion::InsErrorSpec ins_spec;
  std::string ins_spec_from;
  std::unique_ptr<client::cache::TileCache> cache;
  std::optional<live::FrameFolder> frames;
  std::unique_ptr<live::InsLink> rx;
  std::unique_ptr<live::NmeaSink> sink;
};

common::StatusOr<FlyInputs> OpenInputs(const FlyFlags& f) {
  if (fs::exists(f.out) && !f.overwrite) {
    return Failure("'" + f.out + "' exists; choose another --out or pass --overwrite");
  }
  if (!(f.nmea_rate_hz > 0 && f.nmea_rate_hz <= 50))
    return Failure("--nmea-rate must be in (0, 50] Hz");
  FlyInputs in;
  NAVMARK_ASSIGN_OR_RETURN(in.kind, TrackKind(f.track));
  NAVMARK_RETURN_IF_ERROR(CameraFor(f, &in.settings, &in.camera, &in.mount));
  std::tie(in.ins_spec, in.ins_spec_from) = InsSpecFor(f.nav, in.settings);
  if (auto s = in.ins_spec.Validate(); !s.ok()) return Failure(s.message() + " (--ins-* flags)");
  NAVMARK_ASSIGN_OR_RETURN(in.cache,
                           client::cache::TileCache::Open(f.track.cache_dir, int64_t(1) << 40));
  if (in.cache->List().empty()) {
    return Failure("the tile cache '" + f.track.cache_dir +
                   "' is empty: run `navmark preload` first");
  }
  auto frames = live::FrameFolder::Watch(f.frames_dir);
  if (!frames.ok()) return frames.status();
  in.frames.emplace(std::move(*frames));
  auto rx = live::InsLink::Open(f.ins, f.ins_baud);
  if (!rx.ok()) return Failure(rx.status().message() + " (--ins)");
  in.rx = std::move(*rx);
  auto sink = live::NmeaSink::Open(f.nmea, f.nmea_baud);
  if (!sink.ok()) return Failure(sink.status().message() + " (--nmea)");
  in.sink = std::move(*sink);
  return in;
}

// The INS's lines into `ins` until `done`: on its own thread, so that a long frame never backs
// up its samples.
void ReceiveIns(live::InsLink& rx, live::InsBuffer& ins, const std::atomic<bool>& done) {
  int64_t bad = 0;
  while (!done) {
    auto d = rx.Receive(100);
    if (!d.ok()) {
      common::log::Error("ins_receive_failed", {{"error", d.status().message()}});
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      continue;
    }
    if (!*d) continue;
    std::istringstream lines(**d);
    for (std::string line; std::getline(lines, line);) {
      if (line.empty() || line == "\r") continue;
      if (auto s = ins.PushLine(line, SteadyNow()); !s.ok() && bad++ % 100 == 0) {
        common::log::Warn("ins_line_refused",
                          {{"error", s.message()}, {"refused_so_far", std::to_string(bad)}});
      }
    }
  }
}

// The first INS sample (it starts the navigator: the search is built around it); none when a
// signal or --idle-exit came first.
std::optional<std::pair<live::TimedIns, double>> WaitForFirstIns(const FlyFlags& f,
                                                                 live::InsBuffer& ins) {
  std::optional<std::pair<live::TimedIns, double>> first;
  double waited = 0;
  while (!g_stop && !(first = ins.Newest())) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    waited += 0.02;
    if (f.idle_exit_s > 0 && waited > f.idle_exit_s) break;
    if (std::fmod(waited, 10.0) < 0.02) {
      common::log::Warn("waiting_for_ins", {{"port", f.ins}, {"seconds", std::to_string(waited)}});
    }
  }
  return first;
}

// The flight's counts, for run.json and the summary.
struct FlyCounts {
  int64_t seen = 0, navigated = 0, fixes = 0, dropped_total = 0, bad_frames = 0;
};

// The live loop and what it writes: the newest frame as it comes, navigated on the INS at its
// time; the solution handed to the NMEA thread; the run folder's rows as they come.
class FrameLoop {
 public:
  FrameLoop(const FlyFlags& f, FlyInputs& in, client::Navigator& nav, live::InsBuffer& ins,
            Shared& sh, flight::RunStream& stream, LiveLog& log)
      : f_(f), in_(in), nav_(nav), ins_(ins), sh_(sh), stream_(stream), log_(log) {}

  // Until a signal, --idle-exit, or a failure (returned; the run folder is still written).
  common::Status Run() {
    double last_frame_s = SteadyNow();
    bool stalled = false;
    int64_t dropped = 0;
    while (!g_stop) {
      log_.Flush(sh_, /*all=*/false);
      int64_t skipped = 0;
      auto got = in_.frames->Newest(100, &skipped);
      if (!got.ok()) return got.status();
      dropped += skipped;
      counts_.dropped_total += skipped;
      counts_.seen += skipped;
      const double now = SteadyNow();
      if (!*got) {
        const auto newest = ins_.Newest();
        const double ins_idle = newest ? now - newest->second : now - last_frame_s;
        if (!stalled && now - last_frame_s > f_.camera_stall_s) {
          stalled = true;
          common::log::Warn("camera_stalled",
                            {{"folder", f_.frames_dir},
                             {"seconds", std::to_string(now - last_frame_s)},
                             {"what_to_do", "check the camera's writer; navigating on the INS"}});
        }
        if (f_.idle_exit_s > 0 && now - last_frame_s > f_.idle_exit_s &&
            ins_idle > f_.idle_exit_s) {
          break;
        }
        continue;
      }
      stalled = false;
      last_frame_s = now;
      LiveRow row;
      row.frame = counts_.seen++;
      row.dropped_before = dropped;
      dropped = 0;
      NAVMARK_RETURN_IF_ERROR(Frame(**got, &row));
      log_.Push(row);
    }
    return common::OkStatus();
  }
  const FlyCounts& counts() const { return counts_; }

 private:
  // One frame; `row` says what became of it. Errors after 10 failures in a row.
  common::Status Frame(const live::FrameFile& ff, LiveRow* row) {
    row->arrival_s = ff.arrival_s;
    // The frame's time on the INS clock: its name's, else its arrival's.
    double t = ff.time_s;
    if (!ff.timed) {
      const auto newest = ins_.Newest();
      t = newest ? newest->first.time_s + (ff.arrival_s - newest->second) : 0;
    }
    row->time_s = t;
    const double w0 = SteadyNow();
    auto sample = ins_.At(t, prev_time_, 0.5, 1.0);
    row->ins_wait_ms = (SteadyNow() - w0) * 1e3;
    if (!sample.ok()) {
      row->note = "no INS sample at its time";
      common::log::Warn("frame_without_ins",
                        {{"frame", ff.path}, {"error", sample.status().message()}});
      return common::OkStatus();
    }
    auto grey = flight::ReadFrameGrey(ff.path);
    const common::PinholeIntrinsics& camera = in_.camera;
    if (grey.ok() && (grey->cols != camera.width || grey->rows != camera.height)) {
      grey = common::InvalidArgument(std::to_string(grey->cols) + "x" + std::to_string(grey->rows) +
                                     " px, the camera is " + std::to_string(camera.width) + "x" +
                                     std::to_string(camera.height) + " (--camera)");
    }
    if (!grey.ok()) {
      ++counts_.bad_frames;
      row->note = "unreadable frame";
      common::log::Warn("frame_refused", {{"frame", ff.path}, {"error", grey.status().message()}});
      return common::OkStatus();
    }
    const double p0 = SteadyNow();
    auto o = nav_.Step(row->frame, t, *grey, *sample);
    row->process_ms = (SteadyNow() - p0) * 1e3;
    if (!o.ok()) {
      row->note = "navigator failed";
      common::log::Error("frame_failed", {{"frame", ff.path}, {"error", o.status().message()}});
      if (++failures_ >= 10) {
        log_.Push(*row);
        return Failure("10 frames in a row failed (last: " + o.status().message() +
                       "): cannot navigate");
      }
      return common::OkStatus();
    }
    failures_ = 0;
    prev_time_ = t;
    if (o->nav.valid) {
      Publish(*o, *sample, t, row->frame, ff.arrival_s);
      Record(stream_.Add(NavRowOf(row->frame, t, o->nav)));
    }
    if (o->searched && nav_.search_filter()) {
      Record(stream_.Add(SearchRowOf(row->frame, t, *o, nav_.search_filter()->grid())));
    }
    Record(stream_.Add(FixRowOf(row->frame, t, *o, ModeOf(f_.track))));
    ++counts_.navigated;
    counts_.fixes += o->fix();
    if (!f_.quiet) {
      std::printf("\rfly: %lld frames, %lld fixes, %lld dropped",
                  static_cast<long long>(counts_.seen), static_cast<long long>(counts_.fixes),
                  static_cast<long long>(counts_.dropped_total));
      std::fflush(stdout);
    }
    return common::OkStatus();
  }

  // The frame's solution to the NMEA thread, which sends it now.
  void Publish(const client::FrameOutcome& o, const client::InsSample& sample, double t,
               int64_t frame, double arrival_s) {
    live::SolutionSnapshot snap;
    snap.time_s = t;
    snap.fused = o.nav.position;
    snap.cov_ned = o.nav.cov_ned;
    snap.ins = {common::DegToRad(sample.lat_deg), common::DegToRad(sample.lon_deg),
                sample.height_m};
    snap.velocity_error = o.nav.velocity_error;
    snap.velocity_sigma = o.nav.velocity_sigma;
    std::lock_guard<std::mutex> l(sh_.mu);
    sh_.snapshot = snap;
    sh_.fresh = true;
    sh_.fresh_frame = frame;
    sh_.fresh_arrival_s = arrival_s;
    sh_.cv.notify_all();
  }

  void Record(const common::Status& st) {
    if (!st.ok() && write_errors_++ % 100 == 0) {
      common::log::Warn("run_not_written",
                        {{"error", st.message()}, {"what_to_do", "check the disk; navigating on"}});
    }
  }

  const FlyFlags& f_;
  FlyInputs& in_;  // its frame folder is read
  client::Navigator& nav_;
  live::InsBuffer& ins_;
  Shared& sh_;
  flight::RunStream& stream_;
  LiveLog& log_;
  FlyCounts counts_;
  double prev_time_ = NAN;
  int64_t failures_ = 0, write_errors_ = 0;
};

// run.json (the settings, the camera check, the live figures) and the summary.
common::Status FinishRun(const FlyFlags& f, const FlyInputs& in, const client::Navigator& nav,
                         const live::InsBuffer& ins, const Shared& sh, const LiveLog& log,
                         const FlyCounts& c, flight::RunStream& stream) {
  const std::vector<double>& lat = log.latencies();
  nlohmann::json j =
      nlohmann::json::parse(SettingsJson(f.track, f.nav, f.name, nav.damaged_tiles(),
                                         nav.template_search(), in.ins_spec, in.ins_spec_from));
  const std::string camera_finding = nav.camera_finding();
  j["camera_check"] = camera_finding.empty() ? "consistent" : camera_finding;
  j["live"] = {{"frames_seen", c.seen},
               {"frames_dropped", c.dropped_total},
               {"frames_unreadable", c.bad_frames},
               {"ins_received", ins.received()},
               {"ins_refused", ins.refused()},
               {"nmea_sentences", sh.sentences},
               {"nmea_no_fix", sh.invalid},
               {"nmea_dropped", in.sink->dropped()},
               {"latency_p50_ms", Percentile(lat, 0.5)},
               {"latency_p99_ms", Percentile(lat, 0.99)}};
  const std::vector<flight::PosteriorCell> no_posterior;
  NAVMARK_RETURN_IF_ERROR(stream.Finish(fs::path(f.out).filename().string(), j.dump(),
                                        nav.search_filter() ? &no_posterior : nullptr));
  std::printf(
      "flew %lld frames: %lld navigated, %lld fixes, %lld dropped (the navigator was "
      "behind the camera), %lld unreadable\n",
      static_cast<long long>(c.seen), static_cast<long long>(c.navigated),
      static_cast<long long>(c.fixes), static_cast<long long>(c.dropped_total),
      static_cast<long long>(c.bad_frames));
  std::printf("  INS: %lld samples, %lld refused; NMEA: %lld sentence sets, %lld of them no-fix\n",
              static_cast<long long>(ins.received()), static_cast<long long>(ins.refused()),
              static_cast<long long>(sh.sentences), static_cast<long long>(sh.invalid));
  std::printf("  latency frame -> NMEA: p50 %.1f ms, p99 %.1f ms\n", Percentile(lat, 0.5),
              Percentile(lat, 0.99));
  if (!camera_finding.empty()) std::printf("  %s\n", camera_finding.c_str());
  std::printf(
      "  run folder %s (fixes.csv, nav.csv, live.csv, run.json), journal %s/flight.journal\n",
      f.out.c_str(), f.out.c_str());
  return common::OkStatus();
}

common::Status Fly(const FlyFlags& f) {
  NAVMARK_ASSIGN_OR_RETURN(FlyInputs in, OpenInputs(f));
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  std::signal(SIGPIPE, SIG_IGN);
  std::printf("fly: INS lines on %s, frames from %s, NMEA to %s at %.1f Hz\n",
              in.rx->describe().c_str(), f.frames_dir.c_str(), in.sink->describe().c_str(),
              f.nmea_rate_hz);
  std::fflush(stdout);

  live::InsBuffer ins;
  std::atomic<bool> done{false};
  std::thread rx_thread([&] { ReceiveIns(*in.rx, ins, done); });
  auto stop_threads = [&](std::thread* nmea) {
    done = true;
    rx_thread.join();
    if (nmea && nmea->joinable()) nmea->join();
  };
  const auto first = WaitForFirstIns(f, ins);
  if (!first) {
    stop_threads(nullptr);
    return Failure("no INS sample arrived on " + f.ins + ": check the INS's output and --ins");
  }
  const double utc_epoch = f.utc_epoch >= 0 ? f.utc_epoch : UtcNow() - first->first.time_s;
  std::error_code ec;
  fs::remove_all(f.out, ec);
  fs::create_directories(f.out, ec);
  if (ec) {
    stop_threads(nullptr);
    return Failure("cannot create '" + f.out + "': " + ec.message());
  }
  auto nav = client::Navigator::Start(
      in.cache.get(), in.camera, in.mount,
      NavigatorOptionsFor(f.track, f.nav, in.kind, f.nav.search, in.ins_spec), first->first.ins,
      (fs::path(f.out) / "flight.journal").string(), f.name);
  if (!nav.ok()) {
    stop_threads(nullptr);
    fs::remove_all(f.out, ec);
    return nav.status();
  }
  Shared sh;
  std::thread nmea_thread([&] { NmeaLoop(f, ins, *in.sink, sh, done, utc_epoch); });
  std::printf("fly: navigating (Ctrl-C to stop and write %s)\n", f.out.c_str());
  std::fflush(stdout);

  // The run folder is written as the flight goes (memory does not grow with it, and a run cut
  // short keeps its rows); run.json when it ends.
  auto stream = flight::RunStream::Open(f.out, (*nav)->search_filter() != nullptr);
  LiveLog live_log;
  common::Status opened =
      stream.ok() ? live_log.Open((fs::path(f.out) / "live.csv").string()) : stream.status();
  if (!opened.ok()) {
    stop_threads(&nmea_thread);
    return opened;
  }
  FrameLoop loop(f, in, **nav, ins, sh, **stream, live_log);
  // A failure stops the loop; the run folder is still written, and the failure reported last.
  const common::Status result = loop.Run();
  // The last frame's sentence goes out before the NMEA thread stops.
  std::this_thread::sleep_for(std::chrono::duration<double>(1.5 / f.nmea_rate_hz));
  stop_threads(&nmea_thread);
  if (!f.quiet) std::printf("\n");
  live_log.Flush(sh, /*all=*/true);
  NAVMARK_RETURN_IF_ERROR(FinishRun(f, in, **nav, ins, sh, live_log, loop.counts(), **stream));
  return result;
}

}  // namespace

void RegisterFly(CLI::App& app, GlobalFlags&, Action& action) {
  static FlyFlags f;
  CLI::App* cmd = app.add_subcommand(
      "fly", "live on board: frames and INS as they come, the navigation solution out as NMEA");
  cmd->footer(
      "Navigates in the loop (docs/aircraft.md, \"Live\"): INS samples arrive as lines on a UDP\n"
      "port or a serial device (docs/formats.md, \"INS lines\"), frames as PNG files a camera "
      "process renames into\n"
      "a folder (named by their capture time on the INS clock, e.g. 12.500000.png, or timed on\n"
      "arrival). Each frame is navigated as it comes; when the navigator is behind the camera it\n"
      "takes the newest and drops the rest (counted in live.csv). The fused solution goes out as\n"
      "NMEA 0183 GGA, RMC and GST at --nmea-rate and after every frame; quality 0 when its sigma\n"
      "passes --nmea-max-sigma or the INS goes quiet. Stops on SIGINT/SIGTERM (or --idle-exit)\n"
      "and writes the run folder as `locate` does, with live.csv.\n\n"
      "Examples:\n"
      "  navmark-onboard fly --frames /run/camera --ins 0.0.0.0:10120 --nmea pty:/tmp/navmark-gps "
      "\\\n"
      "      --camera camera.json --cache cache --kind template --out runs/live\n"
      "  navmark-onboard replay flights/pass --frames-to /run/camera --ins-to 127.0.0.1:10120");
  cmd->add_option("--frames", f.frames_dir, "folder the camera's frames appear in")->required();
  cmd->add_option("--ins", f.ins,
                  "where the INS lines come in: UDP HOST:PORT, or a serial device (/dev/ttyUSB1)")
      ->capture_default_str();
  cmd->add_option("--ins-baud", f.ins_baud, "baud rate of a serial --ins")->capture_default_str();
  cmd->add_option("--nmea", f.nmea,
                  "where the NMEA stream goes: udp:HOST:PORT, pty:PATH (a pseudo-terminal linked "
                  "at PATH) or a serial device")
      ->capture_default_str();
  cmd->add_option("--nmea-baud", f.nmea_baud, "baud rate of a serial --nmea")
      ->capture_default_str();
  cmd->add_option("--nmea-rate", f.nmea_rate_hz, "NMEA sentences per second (and one per frame)")
      ->capture_default_str();
  cmd->add_option("--nmea-max-sigma", f.nmea_policy.max_sigma_m,
                  "beyond this horizontal sigma (m) the NMEA says no fix (quality 0)")
      ->capture_default_str();
  cmd->add_option("--ins-stale", f.nmea_policy.stale_s,
                  "no INS sample for this long (s): the NMEA says no fix")
      ->capture_default_str();
  cmd->add_option("--geoid-separation", f.nmea_policy.geoid_separation_m,
                  "the geoid's height above the ellipsoid here, m (GGA's altitude is MSL)")
      ->capture_default_str();
  cmd->add_option("--nmea-satellites", f.nmea_policy.satellites,
                  "GGA's satellite count with a fix (autopilots want one; docs/aircraft.md)")
      ->capture_default_str();
  cmd->add_option("--utc-epoch", f.utc_epoch,
                  "Unix time of the INS clock's zero (default: the first sample's arrival)");
  cmd->add_option("--out", f.out, "run folder to write")->required();
  cmd->add_option("--like", f.like,
                  "take the camera and the INS model from this flight folder (a replayed flight)");
  cmd->add_option("--name", f.name, "the flight's name in the journal")->capture_default_str();
  AddTrackFlags(cmd, f.track);
  AddNavFlags(cmd, f.nav);
  cmd->add_option("--idle-exit", f.idle_exit_s,
                  "stop when neither a frame nor an INS sample came for this long, s (0: never)")
      ->capture_default_str();
  cmd->add_option("--camera-stall", f.camera_stall_s, "warn when no frame came for this long, s")
      ->capture_default_str();
  cmd->add_flag("--overwrite", f.overwrite, "replace an existing run folder");
  cmd->add_flag("-q,--quiet", f.quiet, "no running count");
  cmd->callback([&] { action = [&] { return Report(Fly(f)); }; });
}

}  // namespace navmark::cli
