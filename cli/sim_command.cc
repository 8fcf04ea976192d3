// navmark sim ORTHO --out FLIGHT [trajectory, camera, INS, appearance flags]
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/commands.h"
#include "common/attitude.h"
#include "common/progress.h"
#include "sim/simulate.h"

namespace navmark::cli {
namespace {

using common::DegToRad;

struct SimFlags {
  sim::SimulationOptions o;
  std::string pattern = "line", waypoints, trajectory_csv, image_size = "1024x768", lever_arm,
              mount_rpy;
  // How the true camera differs from the nominal one (the camera flags).
  std::string true_mount_error, true_pp_error, true_lever_arm_error;
  double true_focal_error = 0;
  std::string center;  // "lat,lon"
  double heading_deg = 0, length_m = 0, width_m = 0, spacing_m = 0, agl_m = 1000, height_m = NAN;
  double speed = 60, max_bank_deg = 30, fov_deg = 40, focal_mm = 0, pixel_um = 0;
  double fx = 0, fy = 0, cx = NAN, cy = NAN, tilt_deg = 0, att_sigma_deg = 0.1;
  int laps = 1;
  bool no_sources = false, quiet = false, print_bbox = false;
};

common::StatusOr<std::pair<double, double>> ParsePair(const std::string& s,
                                                      const std::string& what) {
  double a, b;
  char c;
  std::stringstream ss(s);
  if (!(ss >> a >> c >> b) || (c != ',' && c != 'x')) {
    return common::InvalidArgument(what + " '" + s + "' must be two numbers like 46.9,-99.1");
  }
  return std::pair{a, b};
}

common::StatusOr<std::unique_ptr<sim::Trajectory>> MakeTrajectory(SimFlags& f,
                                                                  const sim::Orthoimage& ortho,
                                                                  const sim::Terrain& terrain,
                                                                  nlohmann::json* record) {
  double lat, lon;
  if (f.center.empty()) {
    NAVMARK_ASSIGN_OR_RETURN(auto c, ortho.LatLonOf(ortho.width() / 2.0, ortho.height() / 2.0));
    lat = c.x();
    lon = c.y();
  } else {
    NAVMARK_ASSIGN_OR_RETURN(auto c, ParsePair(f.center, "--center"));
    lat = c.first;
    lon = c.second;
  }
  sim::FlightProfile p;
  p.speed_mps = f.speed;
  p.max_bank_rad = DegToRad(f.max_bank_deg);
  p.height_m = std::isnan(f.height_m) ? terrain.HeightAt(lat, lon) + f.agl_m : f.height_m;
  if (!std::isfinite(p.height_m)) {
    return common::InvalidArgument("the terrain has no height at the centre " +
                                   std::to_string(lat) + "," + std::to_string(lon) +
                                   "; give --height or another --center");
  }
  const common::Geodetic centre{DegToRad(lat), DegToRad(lon), 0};
  const double extent = 0.8 * std::min(ortho.width(), ortho.height()) * ortho.gsd_m();
  const double heading = DegToRad(f.heading_deg);
  (*record) = {{"pattern", f.pattern},   {"speed_mps", f.speed},
               {"height_m", p.height_m}, {"max_bank_deg", f.max_bank_deg},
               {"center", {lat, lon}},   {"heading_deg", f.heading_deg}};
  if (f.pattern == "line") {
    const double len = f.length_m > 0 ? f.length_m : extent;
    (*record)["length_m"] = len;
    const Eigen::Vector2d d(std::cos(heading), std::sin(heading));
    NAVMARK_ASSIGN_OR_RETURN(
        auto t, sim::PathTrajectory::Waypoints(centre, {-len / 2 * d, len / 2 * d}, p));
    return std::unique_ptr<sim::Trajectory>(std::move(t));
  }
  if (f.pattern == "waypoints") {
    std::vector<Eigen::Vector2d> ne;
    std::stringstream ss(f.waypoints);
    std::string item;
    const common::LocalNed plane(centre);
    while (std::getline(ss, item, ';')) {
      NAVMARK_ASSIGN_OR_RETURN(auto ll, ParsePair(item, "waypoint"));
      const Eigen::Vector3d n = plane.ToNed({DegToRad(ll.first), DegToRad(ll.second), 0});
      ne.emplace_back(n.x(), n.y());
    }
    (*record)["waypoints"] = f.waypoints;
    NAVMARK_ASSIGN_OR_RETURN(auto t, sim::PathTrajectory::Waypoints(centre, ne, p));
    return std::unique_ptr<sim::Trajectory>(std::move(t));
  }
  if (f.pattern == "lawnmower") {
    const double len = f.length_m > 0 ? f.length_m : extent;
    const double spacing = f.spacing_m > 0 ? f.spacing_m : 2 * p.TurnRadius();
    const double width = f.width_m > 0 ? f.width_m : spacing * 2;
    (*record)["length_m"] = len;
    (*record)["width_m"] = width;
    (*record)["spacing_m"] = spacing;
    NAVMARK_ASSIGN_OR_RETURN(
        auto t, sim::PathTrajectory::Lawnmower(centre, width, len, spacing, heading, p));
    return std::unique_ptr<sim::Trajectory>(std::move(t));
  }
  if (f.pattern == "racetrack") {
    const double len = f.length_m > 0 ? f.length_m : extent / 2;
    (*record)["length_m"] = len;
    (*record)["laps"] = f.laps;
    NAVMARK_ASSIGN_OR_RETURN(auto t,
                             sim::PathTrajectory::Racetrack(centre, len, heading, f.laps, p));
    return std::unique_ptr<sim::Trajectory>(std::move(t));
  }
  if (f.pattern == "csv") {
    if (f.trajectory_csv.empty())
      return common::InvalidArgument("--pattern csv needs --trajectory FILE");
    (*record) = {{"pattern", "csv"}, {"file", f.trajectory_csv}};
    NAVMARK_ASSIGN_OR_RETURN(auto t, sim::CsvTrajectory::Read(f.trajectory_csv));
    return std::unique_ptr<sim::Trajectory>(std::move(t));
  }
  return common::InvalidArgument("unknown --pattern '" + f.pattern +
                                 "': use line, waypoints, lawnmower, racetrack or csv");
}

// west,south,east,north of the raster's outline, for `navmark preload --bbox`.
common::Status PrintBbox(const std::string& path, int band) {
  auto ortho = sim::Orthoimage::Open(path, band);
  if (!ortho.ok()) return ortho.status();
  const auto& o = **ortho;
  double w = 1e300, s = 1e300, e = -1e300, n = -1e300;
  for (int i = 0; i <= 16; ++i) {
    const double t = i / 16.0;
    const double pts[4][2] = {{t * o.width() - 0.5, -0.5},
                              {t * o.width() - 0.5, o.height() - 0.5},
                              {-0.5, t * o.height() - 0.5},
                              {o.width() - 0.5, t * o.height() - 0.5}};
    for (const auto& p : pts) {
      auto ll = o.LatLonOf(p[0], p[1]);
      if (!ll.ok()) return ll.status();
      s = std::min(s, ll->x());
      n = std::max(n, ll->x());
      w = std::min(w, ll->y());
      e = std::max(e, ll->y());
    }
  }
  std::printf("%.8f,%.8f,%.8f,%.8f\n", w, s, e, n);
  return common::OkStatus();
}

// "a,b,c" -> three numbers.
common::StatusOr<Eigen::Vector3d> ParseTriple(const std::string& text, const std::string& flag,
                                              const std::string& what) {
  double a, b, c;
  char c1, c2;
  std::stringstream ss(text);
  if (!(ss >> a >> c1 >> b >> c2 >> c) || c1 != ',' || c2 != ',' || !std::isfinite(a + b + c))
    return common::InvalidArgument(flag + " must be " + what + " (got '" + text + "')");
  return Eigen::Vector3d(a, b, c);
}

// The camera flags describe the nominal camera (spec sheet, drawing); the --true-* flags make
// the camera that renders the frames differ from it, as a real one does (§5.5.2).
common::Status ApplyCameraErrors(SimFlags& f) {
  sim::SimulationOptions& o = f.o;
  o.nominal_camera = o.camera;
  o.nominal_mount = o.mount;
  if (!f.true_mount_error.empty()) {
    NAVMARK_ASSIGN_OR_RETURN(
        auto e, ParseTriple(f.true_mount_error, "--true-mount-error", "roll,pitch,yaw in degrees"));
    o.mount.R_cam_body =
        common::BodyToNed({DegToRad(e[0]), DegToRad(e[1]), DegToRad(e[2])}) * o.mount.R_cam_body;
  }
  if (!f.true_lever_arm_error.empty()) {
    NAVMARK_ASSIGN_OR_RETURN(
        auto e, ParseTriple(f.true_lever_arm_error, "--true-lever-arm-error", "x,y,z in metres"));
    o.mount.lever_arm_body += e;
  }
  if (!(f.true_focal_error > -0.5 && f.true_focal_error < 0.5)) {
    return common::InvalidArgument(
        "--true-focal-error is a fraction of the focal length within "
        "(-0.5, 0.5), e.g. 0.02 for 2 %");
  }
  o.camera.fx *= 1 + f.true_focal_error;
  o.camera.fy *= 1 + f.true_focal_error;
  if (!f.true_pp_error.empty()) {
    double dx, dy;
    char c1;
    std::stringstream ss(f.true_pp_error);
    if (!(ss >> dx >> c1 >> dy) || c1 != ',' || !std::isfinite(dx + dy))
      return common::InvalidArgument("--true-principal-point-error must be dx,dy in pixels");
    o.camera.cx += dx;
    o.camera.cy += dy;
  }
  return o.camera.Validate().WithContext("the true camera");
}

common::Status RunSim(SimFlags& f) {
  sim::SimulationOptions& o = f.o;
  if (f.print_bbox) return PrintBbox(o.ortho, o.band);
  if (o.out.empty()) return Failure("--out is required: the flight folder to write");
  // Camera.
  auto size = ParsePair(f.image_size, "--image-size");
  if (!size.ok()) return size.status();
  const int w = int(size->first), h = int(size->second);
  common::PinholeIntrinsics& k = o.camera;
  if (f.fx > 0) {
    k.fx = f.fx;
    k.fy = f.fy > 0 ? f.fy : f.fx;
    k.width = w;
    k.height = h;
  } else if (f.focal_mm > 0 || f.pixel_um > 0) {
    if (!(f.focal_mm > 0 && f.pixel_um > 0))
      return Failure("--focal-mm and --pixel-um go together");
    k = common::PinholeIntrinsics::FromFocalLength(f.focal_mm, f.pixel_um, w, h);
  } else {
    if (!(f.fov_deg > 0 && f.fov_deg < 170))
      return Failure("--fov must be within (0, 170) degrees");
    k.width = w;
    k.height = h;
    k.fx = k.fy = (w / 2.0) / std::tan(DegToRad(f.fov_deg) / 2);
  }
  k.cx = std::isnan(f.cx) ? (w - 1) / 2.0 : f.cx;
  k.cy = std::isnan(f.cy) ? (h - 1) / 2.0 : f.cy;
  if (auto s = k.Validate(); !s.ok()) return Failure("camera: " + s.message());
  o.mount = common::CameraMount::Downward(DegToRad(f.tilt_deg));
  if (!f.mount_rpy.empty()) {
    double r, p, y;
    char c1, c2;
    std::stringstream ss(f.mount_rpy);
    if (!(ss >> r >> c1 >> p >> c2 >> y))
      return Failure("--mount-rpy must be roll,pitch,yaw in degrees");
    // A further rotation of the camera about the body axes, after the downward mount and tilt.
    o.mount.R_cam_body =
        common::BodyToNed({DegToRad(r), DegToRad(p), DegToRad(y)}) * o.mount.R_cam_body;
  }
  if (!f.lever_arm.empty()) {
    double x, y, z;
    char c1, c2;
    std::stringstream ss(f.lever_arm);
    if (!(ss >> x >> c1 >> y >> c2 >> z)) return Failure("--lever-arm must be x,y,z in metres");
    o.mount.lever_arm_body = {x, y, z};
  }
  if (auto s = ApplyCameraErrors(f); !s.ok()) return s;
  o.ins.attitude_sigma_rad = DegToRad(f.att_sigma_deg);
  o.include_sources = !f.no_sources;

  auto ortho = sim::Orthoimage::Open(o.ortho, o.band);
  if (!ortho.ok()) return ortho.status();
  auto terrain = sim::MakeTerrain(o.dem, o.terrain_msl_m);
  if (!terrain.ok()) return terrain.status();
  nlohmann::json record;
  auto traj = MakeTrajectory(f, **ortho, **terrain, &record);
  if (!traj.ok()) return traj.status();
  o.trajectory_json = record.dump();

  common::LazyProgressBar bar("rendering", !f.quiet, "frames");
  auto rep = sim::Simulate(o, **traj, bar.Callback());
  bar.Finish();
  if (!rep.ok()) return Failure(rep.status().message() + "\nno flight folder was written");
  std::printf("flight written to %s\n", o.out.c_str());
  std::printf("  trajectory: %s, %.0f s\n", (*traj)->Describe().c_str(), (*traj)->Duration());
  std::printf("  frames    : %lld at %.3g Hz, %dx%d px, fx %.1f px (HFOV %.1f deg)\n",
              static_cast<long long>(rep->frames), o.frame_rate_hz, k.width, k.height, k.fx,
              common::RadToDeg(k.HorizontalFov()));
  std::printf("  coverage  : %.1f %% of pixels see the orthoimage (mean)\n",
              100 * rep->mean_coverage);
  std::printf("  render    : p50 %.1f ms per frame, total %.1f s\n", rep->render_ms_p50,
              rep->seconds);
  return common::OkStatus();
}

// The trajectory's flags.
void AddTrajectoryFlags(CLI::App* cmd, SimFlags& f) {
  auto* t = cmd->add_option_group("trajectory");
  t->add_option("--pattern", f.pattern, "line, waypoints, lawnmower, racetrack or csv")
      ->capture_default_str();
  t->add_option("--center", f.center, "lat,lon of the pattern (default: the image centre)");
  t->add_option("--heading", f.heading_deg, "degrees from true north")->capture_default_str();
  t->add_option("--length", f.length_m, "leg length, m (default: from the image size)");
  t->add_option("--width", f.width_m, "lawnmower width across the lanes, m");
  t->add_option("--spacing", f.spacing_m, "lawnmower lane spacing, m (default: tightest U-turn)");
  t->add_option("--laps", f.laps, "racetrack laps")->capture_default_str();
  t->add_option("--waypoints", f.waypoints, "'lat,lon;lat,lon;...' for --pattern waypoints");
  t->add_option("--trajectory", f.trajectory_csv, "CSV for --pattern csv");
  t->add_option("--speed", f.speed, "m/s")->capture_default_str();
  t->add_option("--agl", f.agl_m, "height above the terrain at the centre, m")
      ->capture_default_str();
  t->add_option("--height", f.height_m, "height above the ellipsoid, m (instead of --agl)");
  t->add_option("--max-bank", f.max_bank_deg, "bank in turns, degrees")->capture_default_str();
  t->add_option("--rate", f.o.frame_rate_hz, "frames per second")->capture_default_str();
  t->add_option("--frames", f.o.max_frames, "stop after this many frames (default: all)");
}

// The nominal camera's flags, and the true camera's errors from it.
void AddCameraFlags(CLI::App* cmd, SimFlags& f) {
  auto* c = cmd->add_option_group("camera");
  c->add_option("--image-size", f.image_size, "WxH pixels")->capture_default_str();
  c->add_option("--fov", f.fov_deg, "horizontal field of view, degrees")->capture_default_str();
  c->add_option("--focal-mm", f.focal_mm, "lens focal length, mm (with --pixel-um)");
  c->add_option("--pixel-um", f.pixel_um, "pixel pitch, micrometres");
  c->add_option("--fx", f.fx, "focal length in pixels (instead of --fov)");
  c->add_option("--fy", f.fy, "vertical focal length in pixels (default: fx)");
  c->add_option("--cx", f.cx, "principal point x (default: centre)");
  c->add_option("--cy", f.cy, "principal point y (default: centre)");
  c->add_option("--k1", f.o.camera.k1, "radial distortion k1");
  c->add_option("--k2", f.o.camera.k2, "radial distortion k2");
  c->add_option("--tilt", f.tilt_deg, "camera tilt forward from nadir, degrees")
      ->capture_default_str();
  c->add_option("--lever-arm", f.lever_arm, "camera position in body axes x,y,z (m)");
  c->add_option("--mount-rpy", f.mount_rpy,
                "further camera rotation about the body axes, roll,pitch,yaw degrees");
  auto* e = cmd->add_option_group(
      "camera errors",
      "the camera flags above are the nominal camera, which the aircraft believes it flies; "
      "these make the true camera, which renders the frames, differ from it");
  e->add_option("--true-mount-error", f.true_mount_error,
                "true mount's rotation from the nominal about the body axes, r,p,y degrees");
  e->add_option("--true-focal-error", f.true_focal_error,
                "true focal length is nominal x (1 + this), e.g. 0.02");
  e->add_option("--true-principal-point-error", f.true_pp_error,
                "true principal point is nominal + dx,dy pixels");
  e->add_option("--true-lever-arm-error", f.true_lever_arm_error,
                "true lever arm is nominal + x,y,z metres (body axes)");
}

// The INS's error model.
void AddInsFlags(CLI::App* cmd, SimFlags& f) {
  auto* i = cmd->add_option_group("INS errors");
  i->add_option("--seed", f.o.ins.seed, "random seed of INS errors and sensor noise")
      ->capture_default_str();
  i->add_option("--ins-position-sigma", f.o.ins.initial_position_sigma_m, "m, at the start")
      ->capture_default_str();
  i->add_option("--ins-velocity-sigma", f.o.ins.initial_velocity_sigma_mps, "m/s, at the start")
      ->capture_default_str();
  i->add_option("--ins-accel-bias", f.o.ins.accel_bias_sigma_mps2, "m/s^2, 1 sigma")
      ->capture_default_str();
  i->add_option("--ins-vrw", f.o.ins.velocity_random_walk, "velocity random walk, m/s/sqrt(s)")
      ->capture_default_str();
  i->add_option("--ins-attitude-sigma", f.att_sigma_deg, "degrees per axis")->capture_default_str();
  i->add_option("--ins-attitude-tau", f.o.ins.attitude_tau_s,
                "correlation time of the attitude error (first-order Gauss-Markov), s; a real "
                "INS's attitude error drifts slowly (minutes)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  i->add_option("--ins-baro-bias", f.o.ins.baro_bias_sigma_m, "barometric altitude bias, m")
      ->capture_default_str();
  i->add_option("--ins-baro-sigma", f.o.ins.baro_sigma_m, "barometric altitude noise, m")
      ->capture_default_str();
}

// How the sensor sees: blur, gain, noise, JPEG.
void AddAppearanceFlags(CLI::App* cmd, SimFlags& f) {
  auto* a = cmd->add_option_group("appearance");
  a->add_option("--blur", f.o.appearance.blur_sigma_px, "Gaussian PSF sigma, px")
      ->capture_default_str();
  a->add_option("--gain", f.o.appearance.gain, "sensor gain")->capture_default_str();
  a->add_option("--offset", f.o.appearance.offset, "grey-level offset")->capture_default_str();
  a->add_option("--gamma", f.o.appearance.gamma, "response gamma")->capture_default_str();
  a->add_option("--noise", f.o.appearance.noise_sigma, "read-out noise sigma, grey levels (eq. 38)")
      ->capture_default_str();
  a->add_option("--noise-mean", f.o.appearance.noise_mean, "read-out noise mean")
      ->capture_default_str();
  a->add_option("--jpeg", f.o.appearance.jpeg_quality, "JPEG quality 1-100 (0 = none)")
      ->capture_default_str();
  // The renderer interpolates inside a cell whose centre agrees to this: the interpolation's
  // error is systematic in an oblique view (the matches of a 28 deg bank sit 0.03 px across the
  // track at 0.05; docs/aircraft.md), so a measurement of sub-pixel effects renders finer.
  cmd->add_option("--render-tolerance", f.o.render.tolerance_px,
                  "the renderer's interpolation tolerance, px (sim/renderer.h; smaller is exacter "
                  "and slower)")
      ->check(CLI::Range(1e-6, 10.0))
      ->capture_default_str();
}

}  // namespace

void RegisterSim(CLI::App& app, GlobalFlags&, Action& action) {
  static SimFlags f;
  CLI::App* cmd = app.add_subcommand("sim", "render a simulated flight over an orthoimage");
  cmd->footer(
      "Flies a trajectory over an orthoimage draped on a DEM (or on a plane at a stated height),\n"
      "renders each frame by casting every pixel's ray onto the terrain (dissertation §2.4.3),\n"
      "adds INS errors of a tactical-grade unit to the reported pose, applies the camera's\n"
      "blur, response, noise and compression, and writes a flight folder: flight.json,\n"
      "poses.csv, frames/*.png and sources/ (docs/formats.md, \"Flight folders\").\n\n"
      "Patterns: line (default: a pass through --center along --heading), waypoints\n"
      "(--waypoints 'lat,lon;lat,lon;...'), lawnmower (--width --length --spacing),\n"
      "racetrack (--length --laps) and csv (--trajectory FILE with time_s, lat_deg, lon_deg,\n"
      "height_m, roll_deg, pitch_deg, yaw_deg).\n\n"
      "For appearance change, render from another year's image than the database holds.\n\n"
      "Examples:\n"
      "  navmark sim naip_2014.tif --terrain-height 480 --out flights/pass --rate 1\n"
      "  navmark sim L7_ETMs.tif --dem olinda_dem_utm25s.tif --pattern racetrack --laps 1 \\\n"
      "      --agl 1500 --fov 30 --blur 0.8 --noise 3 --jpeg 90 --out flights/olinda");
  cmd->add_option("orthoimage", f.o.ortho, "georeferenced raster to render from")->required();
  cmd->add_option("--out", f.o.out, "flight folder to write (required)");
  cmd->add_flag("--print-bbox", f.print_bbox,
                "print the image's west,south,east,north (for preload --bbox) and exit");
  cmd->add_option("--band", f.o.band,
                  "band to render, from 1, or 'luminance' (default: as ingest chooses)")
      ->transform(LuminanceBand());
  cmd->add_option("--dem", f.o.dem, "elevation model, m above MSL (default: a plane)");
  cmd->add_option("--terrain-height", f.o.terrain_msl_m, "plane height, m above MSL, without --dem")
      ->capture_default_str();
  cmd->add_option("--name", f.o.name, "flight name (default: the folder's name)");
  cmd->add_flag("--overwrite", f.o.overwrite, "replace an existing flight folder");
  cmd->add_flag("--no-sources", f.no_sources, "do not link or copy the orthoimage and DEM in");
  cmd->add_flag("-q,--quiet", f.quiet, "no progress bar");
  AddTrajectoryFlags(cmd, f);
  AddCameraFlags(cmd, f);
  AddInsFlags(cmd, f);
  AddAppearanceFlags(cmd, f);
  cmd->callback([&] { action = [&] { return Report(RunSim(f)); }; });
}

}  // namespace navmark::cli
