// navmark locate FLIGHT --out RUN [--cache DIR] [tile query as preloaded] [--six-dof] [--search]
// Flags, the flight and run folders, and reporting around client::Navigator, which does the
// navigating.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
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
  std::string flight_dir, out, label;
  int64_t max_frames = 0;
  bool quiet = false, overwrite = false;
  bool search = false;
  int64_t search_k = 200000;
  int search_f = 1000, search_nprobe = 16;
  std::string search_index = "ivf";
  bool no_search_check = false;
  // The INS's error spec for the navigation solution; < 0: the flight folder's (flight.json
  // settings.ins, as navmark sim wrote it) or else a tactical-grade unit's.
  double ins_velocity_sigma = -1, ins_accel_bias = -1, ins_vrw = -1, ins_baro_bias = -1,
         ins_baro_sigma = -1, ins_baro_tau = -1, ins_attitude_sigma = -1, ins_attitude_tau = -1;
  double map_sigma = 2.5, map_tau = 30;  // the map's error under the footprint (fusion)
};

// The INS error spec: each flag given, else flight.json's settings.ins (a simulated flight
// states its INS model), else the defaults; and where it came from.
std::pair<client::fusion::InsErrorSpec, std::string> InsSpecFor(const LocateFlags& f,
                                                                const std::string& settings) {
  client::fusion::InsErrorSpec s;
  std::string from = "defaults (tactical grade)";
  const nlohmann::json j = nlohmann::json::parse(settings, nullptr, false);
  if (j.is_object() && j.contains("ins") && j["ins"].is_object()) {
    const auto& ins = j["ins"];
    auto take = [&](const char* key, double* v) {
      if (ins.contains(key) && ins[key].is_number()) *v = ins[key].get<double>();
    };
    take("initial_velocity_sigma_mps", &s.velocity_sigma_mps);
    take("accel_bias_sigma_mps2", &s.accel_bias_sigma_mps2);
    take("velocity_random_walk_mps_per_sqrt_s", &s.velocity_random_walk);
    take("baro_bias_sigma_m", &s.baro_bias_sigma_m);
    take("baro_sigma_m", &s.baro_sigma_m);
    take("baro_tau_s", &s.baro_tau_s);
    double att_deg = -1;
    take("attitude_sigma_deg", &att_deg);
    if (att_deg >= 0) s.attitude_sigma_rad = common::DegToRad(att_deg);
    take("attitude_tau_s", &s.attitude_tau_s);
    from = "flight.json";
  }
  bool flag = false;
  auto over = [&](double v, double* dst) {
    if (v >= 0) *dst = v, flag = true;
  };
  over(f.ins_velocity_sigma, &s.velocity_sigma_mps);
  over(f.ins_accel_bias, &s.accel_bias_sigma_mps2);
  over(f.ins_vrw, &s.velocity_random_walk);
  over(f.ins_baro_bias, &s.baro_bias_sigma_m);
  over(f.ins_baro_sigma, &s.baro_sigma_m);
  over(f.ins_baro_tau, &s.baro_tau_s);
  if (f.ins_attitude_sigma >= 0) s.attitude_sigma_rad = common::DegToRad(f.ins_attitude_sigma);
  over(f.ins_attitude_tau, &s.attitude_tau_s);
  flag = flag || f.ins_attitude_sigma >= 0;
  if (flag) from += " and flags";
  return {s, from};
}

client::NavigatorOptions NavigatorOptionsFor(const LocateFlags& f, common::DescriptorKind kind,
                                             bool search,
                                             const client::fusion::InsErrorSpec& ins_spec) {
  client::NavigatorOptions o = NavigatorOptionsFrom(f.track, kind);
  o.search = search;
  o.search_k = f.search_k;
  o.search_f = f.search_f;
  o.search_options.index = f.search_index == "exact" ? client::search::SearchIndex::kExact
                                                     : client::search::SearchIndex::kIvf;
  o.search_options.nprobe = f.search_nprobe;
  o.search_options.check = !f.no_search_check;
  o.fusion.ins = ins_spec;
  o.fusion.map_sigma_m = f.map_sigma;
  o.fusion.map_tau_s = f.map_tau;
  return o;
}

flight::SearchRow SearchRowOf(const flight::FramePose& p, const client::FrameOutcome& o,
                              const client::search::SearchGrid& grid) {
  const client::search::SearchStep& st = o.search;
  const auto b = grid.Bounds(st.peak);
  flight::SearchRow sr;
  sr.frame = p.frame;
  sr.time_s = p.time_s;
  sr.peak_min_lat_deg = b.min_lat;
  sr.peak_max_lat_deg = b.max_lat;
  sr.peak_min_lon_deg = b.min_lon;
  sr.peak_max_lon_deg = b.max_lon;
  sr.peak_mass = st.peak_mass;
  sr.confident = st.confident;
  sr.likelihood_ms = st.likelihood_ms;
  sr.event = o.event.empty() ? (o.tracked ? "tracking" : "searching") : o.event;
  if (o.handover && o.event.empty()) sr.event = "handover";
  sr.check_ms = st.check_ms;
  sr.check_inliers = st.check_inliers;
  return sr;
}

flight::NavRow NavRowOf(const flight::FramePose& p, const client::NavOutcome& n) {
  flight::NavRow r;
  r.frame = p.frame;
  r.time_s = p.time_s;
  r.lat_deg = common::RadToDeg(n.position.lat);
  r.lon_deg = common::RadToDeg(n.position.lon);
  r.height_m = n.position.height;
  r.var_n_m2 = n.cov_ned(0, 0);
  r.var_e_m2 = n.cov_ned(1, 1);
  r.var_d_m2 = n.cov_ned(2, 2);
  r.cov_ne_m2 = n.cov_ned(0, 1);
  r.vel_err_n_mps = n.velocity_error.x();
  r.vel_err_e_mps = n.velocity_error.y();
  r.sigma_vel_n_mps = n.velocity_sigma.x();
  r.sigma_vel_e_mps = n.velocity_sigma.y();
  r.att_err_roll_deg = common::RadToDeg(n.attitude_error.x());
  r.att_err_pitch_deg = common::RadToDeg(n.attitude_error.y());
  r.att_err_yaw_deg = common::RadToDeg(n.attitude_error.z());
  r.sigma_att_roll_deg = common::RadToDeg(n.attitude_sigma.x());
  r.sigma_att_pitch_deg = common::RadToDeg(n.attitude_sigma.y());
  r.sigma_att_yaw_deg = common::RadToDeg(n.attitude_sigma.z());
  r.fix = n.fix;
  r.fix_d2 = n.fix_d2;
  r.reason = n.ins_note.empty() ? n.fix_reason : "INS sample skipped: " + n.ins_note;
  return r;
}

flight::FixRow FixRowOf(const flight::FramePose& p, const client::FrameOutcome& o,
                        const std::string& mode) {
  flight::FixRow row;
  row.frame = p.frame;
  row.time_s = p.time_s;
  row.status = o.fix() ? "fix" : "refused";
  row.reason = o.fix() ? "" : o.reason();
  row.mode = mode;
  if (!o.tracked) return row;
  const client::LocateResult& r = o.locate;
  const client::pose::TrackResult& t = r.track;
  if (t.fix) {
    row.lat_deg = common::RadToDeg(t.body.lat);
    row.lon_deg = common::RadToDeg(t.body.lon);
    row.height_m = t.body.height;
    row.roll_deg = common::RadToDeg(t.attitude.roll);
    row.pitch_deg = common::RadToDeg(t.attitude.pitch);
    row.yaw_deg = common::RadToDeg(t.attitude.yaw);
    row.var_n_m2 = t.cov_ned(0, 0);
    row.var_e_m2 = t.cov_ned(1, 1);
    row.var_d_m2 = t.cov_ned(2, 2);
  }
  row.inliers = t.inliers;
  row.candidates = t.candidates;
  row.extract_ms = r.extract_ms;
  row.match_ms = t.match_ms + r.load_ms;
  row.ransac_ms = t.ransac_ms;
  row.refine_ms = t.refine_ms;
  return row;
}

std::string SettingsJson(const LocateFlags& f, const std::string& flight_name,
                         const std::vector<common::TileId>& damaged,
                         const client::search::TemplateSearch* ts,
                         const client::fusion::InsErrorSpec& ins, const std::string& ins_from) {
  const TrackFlags& t = f.track;
  nlohmann::json j{{"mode", ModeOf(t)},
                   {"camera", t.camera_file.empty() ? "nominal" : t.camera_file},
                   {"scale_filter", !t.no_scale_filter},
                   {"k", t.k},
                   {"j", t.j},
                   {"zoom", t.zoom},
                   {"kind", t.kind},
                   {"flight", flight_name}};
  if (f.search) j["search"] = ts ? "template" : "keypoint";
  // The navigation solution's INS error model, and where it came from.
  j["ins_spec"] = {{"velocity_sigma_mps", ins.velocity_sigma_mps},
                   {"accel_bias_sigma_mps2", ins.accel_bias_sigma_mps2},
                   {"velocity_random_walk", ins.velocity_random_walk},
                   {"baro_bias_sigma_m", ins.baro_bias_sigma_m},
                   {"baro_sigma_m", ins.baro_sigma_m},
                   {"baro_tau_s", ins.baro_tau_s},
                   {"attitude_sigma_deg", common::RadToDeg(ins.attitude_sigma_rad)},
                   {"attitude_tau_s", ins.attitude_tau_s},
                   {"from", ins_from}};
  if (ts) {
    // The map the search correlated with, and the share of the extent it did not hold.
    j["template_search"] = {{"map_width_px", ts->map_size().width},
                            {"map_height_px", ts->map_size().height},
                            {"gsd_m", ts->gsd_m()},
                            {"memory_mb", double(ts->memory_bytes()) / 1e6},
                            {"build_ms", ts->build_ms()},
                            {"extent_km2", ts->extent_km2()},
                            {"unmapped_fraction", ts->unmapped_fraction()}};
  }
  // Only when there were any, so that a clean run's settings read as before.
  if (!damaged.empty()) {
    auto& d = j["damaged_tiles"] = nlohmann::json::array();
    for (const auto& t : damaged) d.push_back(common::ToString(t));
  }
  return j.dump();
}

// Checks the flags and the folders, and runs the navigator over the flight.
int Locate(const LocateFlags& f) {
  auto flight = flight::ReadFlight(f.flight_dir);
  if (!flight.ok()) return Fail(flight.status().message());
  if (fs::exists(f.out) && !f.overwrite) {
    return Fail("'" + f.out + "' exists; choose another --out or pass --overwrite");
  }
  auto kind = TrackKind(f.track);
  if (!kind.ok()) return Fail(kind.status().message());
  common::PinholeIntrinsics camera;
  common::CameraMount mount;
  if (auto s = ChooseCamera(flight->info, f.track.camera_file, &camera, &mount); !s.ok())
    return Fail(s.message());
  auto cache = client::cache::TileCache::Open(f.track.cache_dir, int64_t(1) << 40);
  if (!cache.ok()) return Fail(cache.status().message());
  if ((*cache)->List().empty()) {
    return Fail("the tile cache '" + f.track.cache_dir + "' is empty: run `navmark preload` first");
  }
  const auto [ins_spec, ins_spec_from] = InsSpecFor(f, flight->info.settings_json);
  if (auto s = ins_spec.Validate(); !s.ok()) return Fail(s.message() + " (--ins-* flags)");
  const int64_t n = f.max_frames > 0 ? std::min<int64_t>(f.max_frames, flight->frames.size())
                                     : int64_t(flight->frames.size());
  std::error_code ec;
  fs::remove_all(f.out, ec);
  fs::create_directories(f.out, ec);
  if (ec) return Fail("cannot create '" + f.out + "': " + ec.message());
  auto nav = client::Navigator::Start(
      cache->get(), camera, mount, NavigatorOptionsFor(f, *kind, f.search && n > 0, ins_spec),
      n > 0 ? InsAt(flight->frames[0]) : client::InsSample{},
      (fs::path(f.out) / "flight.journal").string(), flight->info.name);
  if (!nav.ok()) {
    fs::remove_all(f.out, ec);  // nothing was located: leave no empty run folder behind
    return Fail(nav.status().message());
  }
  const client::search::HistogramFilter* search = (*nav)->search_filter();
  if (const auto* ts = (*nav)->template_search()) {
    if (!f.quiet) {
      std::printf("template search: %.0f km^2, a %d x %d map at %.1f m, %.0f MB, built in %.1f s\n",
                  ts->extent_km2(), ts->map_size().width, ts->map_size().height, ts->gsd_m(),
                  double(ts->memory_bytes()) / 1e6, ts->build_ms() / 1e3);
    }
  }

  flight::RunOutput run;
  run.label = f.label.empty() ? fs::path(f.out).filename().string() : f.label;
  run.has_fixes = true;
  run.has_search = search != nullptr;
  std::vector<double> posterior_sum(search ? size_t(search->grid().size()) : 0, 0.0);
  std::unique_ptr<common::ProgressBar> bar;
  if (!f.quiet) bar = std::make_unique<common::ProgressBar>("locating", n);
  run.has_nav = true;
  int fixes = 0, used = 0, refused = 0, skipped = 0;
  for (int64_t i = 0; i < n; ++i) {
    const flight::FramePose& p = flight->frames[i];
    auto grey = flight::ReadFrameGrey((fs::path(f.flight_dir) / p.image).string());
    if (!grey.ok()) return Fail(grey.status().message());
    auto o = (*nav)->Step(p.frame, p.time_s, *grey, InsAt(p));
    if (!o.ok()) return Fail("frame " + std::to_string(p.frame) + ": " + o.status().message());
    if (o->searched) {
      for (size_t c = 0; c < posterior_sum.size(); ++c) posterior_sum[c] += search->posterior()[c];
      run.search.push_back(SearchRowOf(p, *o, search->grid()));
    }
    run.fixes.push_back(FixRowOf(p, *o, ModeOf(f.track)));
    if (o->fix()) ++fixes;
    if (o->nav.valid) {
      run.nav.push_back(NavRowOf(p, o->nav));
      used += o->nav.fix == "used" || o->nav.fix == "reset";
      refused += o->nav.fix == "refused";
      skipped += !o->nav.ins_note.empty();
    }
    if (bar) bar->Update(i + 1, std::to_string(fixes) + " fixes");
  }
  if (bar) bar->Finish();
  if (search) {
    for (int c = 0; c < search->grid().size(); ++c) {
      const auto b = search->grid().Bounds(c);
      run.posterior.push_back({b.min_lat, b.min_lon, b.max_lat, b.max_lon, posterior_sum[c]});
    }
  }
  const auto damaged = (*nav)->damaged_tiles();
  run.settings_json = SettingsJson(f, flight->info.name, damaged, (*nav)->template_search(),
                                   ins_spec, ins_spec_from);
  if (auto s = flight::WriteRun(f.out, run); !s.ok()) return Fail(s.message());
  std::printf("located %lld frames of %s: %d fixes (%.1f %%)\n", static_cast<long long>(n),
              flight->info.name.c_str(), fixes, n ? 100.0 * fixes / n : 0.0);
  std::printf("  navigation solution (nav.csv): used %d fixes, refused %d by its gate", used,
              refused);
  if (skipped) std::printf(", %d INS samples skipped (nav.csv says why)", skipped);
  std::printf("\n");
  if (const auto* ts = (*nav)->template_search(); ts && ts->unmapped_fraction() > 0.01) {
    std::printf(
        "  %.0f %% of the search extent's cells hold no template (not cached, or featureless "
        "ground): the search could not find the aircraft there; preload the whole extent\n",
        100 * ts->unmapped_fraction());
  }
  if (!damaged.empty()) {
    std::printf(
        "  %zu cache entries failed their checksum and were not used (run.json "
        "\"damaged_tiles\"): run `cache verify` and preload again\n",
        damaged.size());
  }
  std::printf("  run folder %s (fixes.csv, run.json), journal %s/flight.journal\n", f.out.c_str(),
              f.out.c_str());
  std::printf("  evaluate: navmark eval %s --run %s\n", f.flight_dir.c_str(), f.out.c_str());
  return 0;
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
  cmd->add_flag("--search", f.search,
                "wide-area search first (ch. IV): track only once its peak is confident; over "
                "keypoints (brisk|orb|akaze: 2-NN votes) or templates (the rectified frame "
                "correlated with a map of the cached templates)");
  cmd->add_option("--search-k", f.search_k, "landmarks in the search's reference set (k)")
      ->capture_default_str();
  cmd->add_option("--search-f", f.search_f, "query keypoints per frame for the search (f)")
      ->capture_default_str();
  cmd->add_option("--search-index", f.search_index,
                  "2-NN search of the wide-area search: ivf (inverted file) or exact")
      ->check(CLI::IsMember({"ivf", "exact"}))
      ->capture_default_str();
  cmd->add_option("--search-nprobe", f.search_nprobe, "lists the ivf index probes per query")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--no-search-check", f.no_search_check,
                "hand over on the posterior alone (no geometric check of the top cells)");
  cmd->add_option("--ins-velocity-sigma", f.ins_velocity_sigma,
                  "the INS's velocity error at the start, m/s (navigation solution; default: "
                  "flight.json's INS model, else 0.05)");
  cmd->add_option("--ins-accel-bias", f.ins_accel_bias,
                  "the INS's residual accelerometer bias, m/s^2 (default: flight.json, else 5e-4)");
  cmd->add_option("--ins-vrw", f.ins_vrw,
                  "the INS's velocity random walk, m/s/sqrt(s) (default: flight.json, else 0.01)");
  cmd->add_option("--ins-baro-bias", f.ins_baro_bias,
                  "the height's constant error, m (default: flight.json, else 10)");
  cmd->add_option("--ins-baro-sigma", f.ins_baro_sigma,
                  "the height's Gauss-Markov error, m (default: flight.json, else 3)");
  cmd->add_option("--ins-baro-tau", f.ins_baro_tau,
                  "its correlation time, s (default: flight.json, else 300)");
  cmd->add_option("--ins-attitude-sigma", f.ins_attitude_sigma,
                  "the INS attitude error per axis, degrees (default: flight.json, else 0.1)");
  cmd->add_option("--ins-attitude-tau", f.ins_attitude_tau,
                  "its correlation time, s (default: flight.json, else 60)");
  cmd->add_option("--map-sigma", f.map_sigma,
                  "the map's error under the footprint, m per axis (navigation solution: how far "
                  "consecutive fixes share an error)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1000.0));
  cmd->add_option("--map-tau", f.map_tau,
                  "how long that error stays, s (about the footprint's length over the speed)")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 1e6));
  cmd->add_option("--label", f.label, "label of the run in reports (default: the folder's name)");
  cmd->add_flag("--overwrite", f.overwrite, "replace an existing run folder");
  cmd->add_flag("-q,--quiet", f.quiet, "no progress bar");
  cmd->callback([&] { action = [&] { return Locate(f); }; });
}

}  // namespace navmark::cli
