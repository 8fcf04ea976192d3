// navmark locate FLIGHT --out RUN [--cache DIR] [tile query as preloaded] [--six-dof] [--search]
// Flags, the flight and run folders, and reporting around client::Navigator, which does the
// navigating.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/nav_flags.h"
#include "cli/run_rows.h"
#include "cli/track_flags.h"
#include "client/navigator.h"
#include "common/descriptor_kind.h"
#include "common/geodesy.h"
#include "common/progress.h"
#include "flight/camera_file.h"
#include "flight/flight_folder.h"
#include "flight/frame_image.h"
#include "flight/run_folder.h"

namespace navmark::cli {
namespace fs = std::filesystem;

namespace {

struct LocateFlags {
  TrackFlags track;
  NavFlags nav;
  std::string flight_dir, out, label;
  int64_t max_frames = 0;
  bool quiet = false, overwrite = false;
};

// What the run's summary counts.
struct LocateCounts {
  int fixes = 0, used = 0, refused = 0, skipped = 0, rebuilt = 0;
};

// The flight's first n frames through the navigator into `run`: the fixes, the search's rows and
// its summed posterior, the navigation solution.
common::Status NavigateFlight(const LocateFlags& f, const flight::Flight& flight, int64_t n,
                              client::Navigator& nav, flight::RunOutput* out, LocateCounts* c) {
  flight::RunOutput& run = *out;
  const client::search::HistogramFilter* search = nav.search_filter();
  run.has_fixes = true;
  run.has_search = search != nullptr;
  std::vector<double> posterior_sum(search ? size_t(search->grid().size()) : 0, 0.0);
  std::unique_ptr<common::ProgressBar> bar;
  if (!f.quiet) bar = std::make_unique<common::ProgressBar>("locating", n);
  run.has_nav = true;
  for (int64_t i = 0; i < n; ++i) {
    const flight::FramePose& p = flight.frames[i];
    auto grey = flight::ReadFrameGrey((fs::path(f.flight_dir) / p.image).string());
    if (!grey.ok()) return grey.status();
    auto o = nav.Step(p.frame, p.time_s, *grey, p.ins);
    if (!o.ok()) return Failure("frame " + std::to_string(p.frame) + ": " + o.status().message());
    if (o->search_rebuilt) {
      // Built again around the aircraft, on another grid: the summed posterior is the new
      // grid's from here (posterior_sum.csv holds the last grid's).
      search = nav.search_filter();
      posterior_sum.assign(size_t(search->grid().size()), 0.0);
      ++c->rebuilt;
    }
    if (o->searched) {
      for (size_t k = 0; k < posterior_sum.size(); ++k) posterior_sum[k] += search->posterior()[k];
      run.search.push_back(SearchRowOf(p.frame, p.time_s, *o, search->grid()));
    }
    run.fixes.push_back(FixRowOf(p.frame, p.time_s, *o, ModeOf(f.track)));
    if (o->fix()) ++c->fixes;
    if (o->nav.valid) {
      run.nav.push_back(NavRowOf(p.frame, p.time_s, o->nav));
      c->used += o->nav.fix == "used" || o->nav.fix == "reset";
      c->refused += o->nav.fix == "refused";
      c->skipped += !o->nav.ins_note.empty();
    }
    if (bar) bar->Update(i + 1, std::to_string(c->fixes) + " fixes");
  }
  if (bar) bar->Finish();
  if (search) {
    for (int k = 0; k < search->grid().size(); ++k) {
      const auto b = search->grid().Bounds(k);
      run.posterior.push_back({b.min_lat, b.min_lon, b.max_lat, b.max_lon, posterior_sum[k]});
    }
  }
  return common::OkStatus();
}

// What the run found, and what to do about what went wrong.
void PrintSummary(const LocateFlags& f, const flight::Flight& flight, int64_t n,
                  const client::Navigator& nav, const LocateCounts& c) {
  const auto damaged = nav.damaged_tiles();
  const std::string camera_finding = nav.camera_finding();
  std::printf("located %lld frames of %s: %d fixes (%.1f %%)\n", static_cast<long long>(n),
              flight.info.name.c_str(), c.fixes, n ? 100.0 * c.fixes / n : 0.0);
  std::printf("  navigation solution (nav.csv): used %d fixes, refused %d by its gate", c.used,
              c.refused);
  if (c.skipped) std::printf(", %d INS samples skipped (nav.csv says why)", c.skipped);
  std::printf("\n");
  if (c.rebuilt) {
    std::printf(
        "  the search was built again %d time(s) around the aircraft, which had flown out "
        "of its extent (search.csv: the frames after a \"lost\" row)\n",
        c.rebuilt);
  }
  if (const auto* ts = nav.template_search(); ts && ts->unmapped_fraction() > 0.01) {
    std::printf(
        "  %.0f %% of the search extent's cells hold no template (not cached, or featureless "
        "ground): the search could not find the aircraft there; preload the whole extent\n",
        100 * ts->unmapped_fraction());
  }
  if (const auto s = nav.learned_map_sigma(); s && f.track.map_sigma_per_spread > 0) {
    // What the flight learned of its map: how far its landmarks' misses repeat (tau).
    std::printf(
        "  the map as the flight saw it: its landmarks' misses repeat by %.2f m per axis; the "
        "fixes carried %.2f m for the map's shared offset (fixes.csv map_sigma_m)\n",
        *s / f.track.map_sigma_per_spread, *s);
  }
  if (!camera_finding.empty()) std::printf("  %s\n", camera_finding.c_str());
  if (!damaged.empty()) {
    std::printf(
        "  %zu cache entries failed their checksum and were not used (run.json "
        "\"damaged_tiles\"): run `cache verify` and preload again\n",
        damaged.size());
  }
  std::printf("  run folder %s (fixes.csv, run.json), journal %s/flight.journal\n", f.out.c_str(),
              f.out.c_str());
  std::printf("  evaluate: navmark eval %s --run %s\n", f.flight_dir.c_str(), f.out.c_str());
}

// Checks the flags and the folders, and runs the navigator over the flight.
common::Status Locate(const LocateFlags& f) {
  auto flight = flight::ReadFlight(f.flight_dir);
  if (!flight.ok()) return flight.status();
  if (fs::exists(f.out) && !f.overwrite) {
    return Failure("'" + f.out + "' exists; choose another --out or pass --overwrite");
  }
  auto kind = TrackKind(f.track);
  if (!kind.ok()) return kind.status();
  common::PinholeIntrinsics camera;
  common::CameraMount mount;
  if (auto s = ChooseCamera(flight->info, f.track.camera_file, &camera, &mount); !s.ok()) return s;
  auto cache = client::cache::TileCache::Open(f.track.cache_dir, int64_t(1) << 40);
  if (!cache.ok()) return cache.status();
  if ((*cache)->List().empty()) {
    return Failure("the tile cache '" + f.track.cache_dir +
                   "' is empty: run `navmark preload` first");
  }
  const auto [ins_spec, ins_spec_from] = InsSpecFor(f.nav, flight->info.settings_json);
  if (auto s = ins_spec.Validate(); !s.ok()) return Failure(s.message() + " (--ins-* flags)");
  const int64_t n = f.max_frames > 0 ? std::min<int64_t>(f.max_frames, flight->frames.size())
                                     : int64_t(flight->frames.size());
  std::error_code ec;
  fs::remove_all(f.out, ec);
  fs::create_directories(f.out, ec);
  if (ec) return Failure("cannot create '" + f.out + "': " + ec.message());
  auto nav = client::Navigator::Start(
      cache->get(), camera, mount,
      NavigatorOptionsFor(f.track, f.nav, *kind, f.nav.search && n > 0, ins_spec),
      n > 0 ? flight->frames[0].ins : client::InsSample{},
      (fs::path(f.out) / "flight.journal").string(), flight->info.name);
  if (!nav.ok()) {
    fs::remove_all(f.out, ec);  // nothing was located: leave no empty run folder behind
    return nav.status();
  }
  if (const auto* ts = (*nav)->template_search()) {
    if (!f.quiet) {
      std::printf("template search: %.0f km^2, a %d x %d map at %.1f m, %.0f MB, built in %.1f s\n",
                  ts->extent_km2(), ts->map_size().width, ts->map_size().height, ts->gsd_m(),
                  double(ts->memory_bytes()) / 1e6, ts->build_ms() / 1e3);
    }
  }

  flight::RunOutput run;
  run.label = f.label.empty() ? fs::path(f.out).filename().string() : f.label;
  LocateCounts counts;
  NAVMARK_RETURN_IF_ERROR(NavigateFlight(f, *flight, n, **nav, &run, &counts));
  const auto damaged = (*nav)->damaged_tiles();
  const std::string camera_finding = (*nav)->camera_finding();
  nlohmann::json settings =
      nlohmann::json::parse(SettingsJson(f.track, f.nav, flight->info.name, damaged,
                                         (*nav)->template_search(), ins_spec, ins_spec_from));
  settings["camera_check"] = camera_finding.empty() ? "consistent" : camera_finding;
  run.settings_json = settings.dump();
  if (auto s = flight::WriteRun(f.out, run); !s.ok()) return s;
  PrintSummary(f, *flight, n, **nav, counts);
  return common::OkStatus();
}

}  // namespace

void RegisterLocate(CLI::App& app, GlobalFlags&, Action& action) {
  static LocateFlags f;
  CLI::App* cmd = app.add_subcommand(
      "locate", "navigate over a flight folder on board: search, fine tracking, recorder");
  cmd->footer(
      "For every frame of a flight folder (`navmark sim`), takes the INS solution of poses.csv\n"
      "as the prior, reads the landmarks its footprint covers from the tile cache alone (no\n"
      "link needed: preload first), and fixes the position (dissertation ch. V): BRISK\n"
      "keypoints, guided matching around the INS projection, 3-DoF (INS attitude held) or\n"
      "6-DoF LO-RANSAC, Levenberg-Marquardt with landmark uncertainty. Writes a run folder\n"
      "(run.json, fixes.csv; docs/formats.md) and the flight recorder's journal\n"
      "(flight.journal: Q_t, I_t, O_t per frame) for `navmark upload`.\n\n"
      "A cache entry that fails its checksum is not used: its tile counts as not preloaded,\n"
      "and the run names it (run.json \"damaged_tiles\"); `cache verify` and a preload mend it.\n\n"
      "The tile query flags must match the preload's (the cache keys tiles by query).\n\n"
      "The camera is the flight's nominal one (flight.json \"nominal_camera\", what the\n"
      "aircraft believes), or --camera FILE, a calibration that `navmark calibrate` wrote.\n\n"
      "Examples:\n"
      "  navmark locate flights/pass --cache cache --out runs/pass-3dof\n"
      "  navmark locate flights/pass --cache cache --out runs/pass-6dof --six-dof");
  cmd->add_option("flight", f.flight_dir, "flight folder")->required();
  cmd->add_option("--out", f.out, "run folder to write")->required();
  AddTrackFlags(cmd, f.track);
  cmd->add_option("--frames", f.max_frames, "stop after this many frames");
  AddNavFlags(cmd, f.nav);
  cmd->add_option("--label", f.label, "label of the run in reports (default: the folder's name)");
  cmd->add_flag("--overwrite", f.overwrite, "replace an existing run folder");
  cmd->add_flag("-q,--quiet", f.quiet, "no progress bar");
  cmd->callback([&] { action = [&] { return Report(Locate(f)); }; });
}

}  // namespace navmark::cli
