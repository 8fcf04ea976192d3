#include "sim/simulate.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/camera_pose.h"
#include "common/degree_fields.h"
#include "common/stopwatch.h"
#include "digest/sha256.h"
#include "flight/flight_folder.h"

namespace navmark::sim {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Hard link when the folder is on the same file system, else a copy.
common::Status IncludeFile(const std::string& from, const fs::path& to) {
  std::error_code ec;
  fs::create_hard_link(from, to, ec);
  if (!ec) return common::OkStatus();
  fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
  if (ec) return common::Internal("cannot copy '" + from + "' into the flight: " + ec.message());
  return common::OkStatus();
}

json InsJson(const InsErrorModel& m) {
  return {{"initial_position_sigma_m", m.initial_position_sigma_m},
          {"initial_velocity_sigma_mps", m.initial_velocity_sigma_mps},
          {"accel_bias_sigma_mps2", m.accel_bias_sigma_mps2},
          {"velocity_random_walk_mps_per_sqrt_s", m.velocity_random_walk},
          {"attitude_sigma_deg", common::RadToDeg(m.attitude_sigma_rad)},
          {"attitude_tau_s", m.attitude_tau_s},
          {"baro_bias_sigma_m", m.baro_bias_sigma_m},
          {"baro_sigma_m", m.baro_sigma_m},
          {"baro_tau_s", m.baro_tau_s},
          {"seed", m.seed}};
}

}  // namespace

common::StatusOr<std::unique_ptr<Terrain>> MakeTerrain(const std::string& dem, double msl) {
  NAVMARK_ASSIGN_OR_RETURN(auto geoid, LoadGeoid());
  if (dem.empty()) return std::unique_ptr<Terrain>(std::make_unique<PlaneTerrain>(msl, geoid));
  NAVMARK_ASSIGN_OR_RETURN(auto grid, GridTerrain::FromDem(dem, geoid));
  return std::unique_ptr<Terrain>(std::move(grid));
}

namespace {

common::Status ValidateSimulation(const SimulationOptions& o) {
  NAVMARK_RETURN_IF_ERROR(o.camera.Validate().WithContext("camera"));
  NAVMARK_RETURN_IF_ERROR(o.appearance.Validate());
  if (!(o.frame_rate_hz > 0) || o.frame_rate_hz > 1000) {
    return common::InvalidArgument("frame rate must be within (0, 1000] Hz");
  }
  if (o.out.empty()) return common::InvalidArgument("no output folder given");
  if (fs::exists(o.out) && !o.overwrite) {
    return common::FailedPrecondition("'" + o.out +
                                      "' already exists; choose another --out or pass --overwrite");
  }
  return common::OkStatus();
}

// flight.json's contents: the camera, the sources (copied into `tmp` when asked), and every
// setting that made the flight.
common::StatusOr<flight::FlightInfo> FlightInfoFor(const SimulationOptions& o,
                                                   const Trajectory& trajectory,
                                                   const Orthoimage& ortho, const Terrain& terrain,
                                                   const fs::path& final_dir, const fs::path& tmp) {
  flight::FlightInfo info;
  info.name = o.name.empty() ? final_dir.filename().string() : o.name;
  info.camera = o.camera;
  info.mount = o.mount;
  const bool nominal = o.nominal_camera.width > 0;
  info.nominal_camera = nominal ? o.nominal_camera : o.camera;
  info.nominal_mount = nominal ? o.nominal_mount : o.mount;
  info.frame_rate_hz = o.frame_rate_hz;
  info.ortho_path = fs::absolute(o.ortho).string();
  NAVMARK_ASSIGN_OR_RETURN(info.ortho_sha256, digest::Sha256File(o.ortho));
  info.ortho_band = o.band;
  info.ortho_band_description = ortho.band_description();
  info.terrain_kind = o.dem.empty() ? "plane" : "dem";
  info.terrain_msl_m = o.dem.empty() ? o.terrain_msl_m : 0;
  if (!o.dem.empty()) {
    info.dem_path = fs::absolute(o.dem).string();
    NAVMARK_ASSIGN_OR_RETURN(info.dem_sha256, digest::Sha256File(o.dem));
  }
  if (o.include_sources) {
    std::error_code ec;
    fs::create_directories(tmp / "sources", ec);
    info.ortho_copy = "sources/" + fs::path(o.ortho).filename().string();
    NAVMARK_RETURN_IF_ERROR(IncludeFile(o.ortho, tmp / info.ortho_copy));
    if (!o.dem.empty()) {
      info.dem_copy = "sources/dem-" + fs::path(o.dem).filename().string();
      NAVMARK_RETURN_IF_ERROR(IncludeFile(o.dem, tmp / info.dem_copy));
    }
  }
  json settings;
  settings["trajectory"] = json::parse(o.trajectory_json);
  settings["trajectory"]["description"] = trajectory.Describe();
  settings["ins"] = InsJson(o.ins);
  settings["appearance"] = {{"blur_sigma_px", o.appearance.blur_sigma_px},
                            {"gain", o.appearance.gain},
                            {"offset", o.appearance.offset},
                            {"gamma", o.appearance.gamma},
                            {"noise_mean", o.appearance.noise_mean},
                            {"noise_sigma", o.appearance.noise_sigma},
                            {"jpeg_quality", o.appearance.jpeg_quality}};
  settings["render"] = {{"grid_step", o.render.grid_step},
                        {"tolerance_px", o.render.tolerance_px},
                        {"terrain", terrain.Describe()}};
  info.settings_json = settings.dump();
  return info;
}

// One row of poses.csv: the truth, and the INS solution with its uncertainty.
flight::FramePose PoseRow(int64_t k, double t, const std::string& image,
                          const TrajectorySample& truth, const InsSolution& nav,
                          const Terrain& terrain, double coverage) {
  flight::FramePose p;
  p.frame = k;
  p.time_s = t;
  p.image = image;
  p.coverage = coverage;
  common::SetPositionDeg(truth.position, &p);
  common::SetAttitudeDeg(truth.attitude, &p);
  p.agl_m = truth.position.height - terrain.HeightAt(p.lat_deg, p.lon_deg);
  common::SetPositionDeg(nav.position, &p.ins);
  common::SetAttitudeDeg(nav.attitude, &p.ins);
  common::SetNedCovariance(nav.position_cov_ned, &p.ins);
  p.ins.sigma_roll_deg = common::RadToDeg(nav.attitude_sigma[0]);
  p.ins.sigma_pitch_deg = common::RadToDeg(nav.attitude_sigma[1]);
  p.ins.sigma_yaw_deg = common::RadToDeg(nav.attitude_sigma[2]);
  p.ins.dvar_n_m2 = nav.delta_cov_ned(0, 0);
  p.ins.dvar_e_m2 = nav.delta_cov_ned(1, 1);
  p.ins.dvar_d_m2 = nav.delta_cov_ned(2, 2);
  return p;
}

}  // namespace

common::StatusOr<SimulationReport> Simulate(const SimulationOptions& o,
                                            const Trajectory& trajectory,
                                            const SimulationProgress& progress) {
  const common::Stopwatch t_start;
  NAVMARK_RETURN_IF_ERROR(ValidateSimulation(o));
  NAVMARK_ASSIGN_OR_RETURN(auto ortho, Orthoimage::Open(o.ortho, o.band));
  NAVMARK_ASSIGN_OR_RETURN(auto terrain, MakeTerrain(o.dem, o.terrain_msl_m));
  const int64_t available = int64_t(std::floor(trajectory.Duration() * o.frame_rate_hz + 1e-9)) + 1;
  const int64_t n = o.max_frames > 0 ? std::min(o.max_frames, available) : available;

  // Everything goes into a sibling temporary folder first.
  const fs::path final_dir = fs::absolute(o.out);
  const fs::path tmp = final_dir.string() + ".partial-" + std::to_string(::getpid());
  std::error_code ec;
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp / "frames", ec);
  if (ec) return common::Internal("cannot create '" + tmp.string() + "': " + ec.message());
  struct Cleanup {
    fs::path p;
    bool keep = false;
    ~Cleanup() {
      std::error_code e;
      if (!keep) fs::remove_all(p, e);
    }
  } cleanup{tmp};
  NAVMARK_ASSIGN_OR_RETURN(const flight::FlightInfo info,
                           FlightInfoFor(o, trajectory, *ortho, *terrain, final_dir, tmp));

  Renderer renderer(*ortho, *terrain, o.camera, o.render);
  InsSimulator ins(o.ins);
  std::vector<flight::FramePose> poses;
  std::vector<double> render_ms;
  double coverage_sum = 0;
  for (int64_t k = 0; k < n; ++k) {
    const double t = k / o.frame_rate_hz;
    const TrajectorySample truth = trajectory.At(t);
    const InsSolution nav = ins.Step(truth);
    const auto pose = common::CameraPoseFromBody(truth.position, truth.attitude, o.mount);
    const common::Stopwatch r0;
    RenderStats stats;
    const cv::Mat rendered = renderer.Render(pose, &stats);
    render_ms.push_back(r0.Ms());
    // Noise seeds per frame from the INS seed: reproducible, different on every frame.
    const cv::Mat frame = ApplyAppearance(rendered, o.appearance, o.ins.seed * 1000003 + k);
    char name[32];
    std::snprintf(name, sizeof(name), "frames/%06lld.png", static_cast<long long>(k));
    const fs::path png = tmp / name;
    if (!cv::imwrite(png.string(), frame)) {
      return common::Internal("cannot write '" + png.string() + "' (disk full?)");
    }
    poses.push_back(PoseRow(k, t, name, truth, nav, *terrain, stats.coverage));
    coverage_sum += stats.coverage;
    if (progress) progress(k + 1, n);
  }
  NAVMARK_RETURN_IF_ERROR(flight::WriteFlightFiles(tmp.string(), info, poses));
  if (fs::exists(final_dir)) {
    fs::remove_all(final_dir, ec);
    if (ec) return common::Internal("cannot replace '" + final_dir.string() + "': " + ec.message());
  }
  fs::rename(tmp, final_dir, ec);
  if (ec) return common::Internal("cannot rename the finished flight: " + ec.message());
  cleanup.keep = true;
  SimulationReport rep;
  rep.frames = n;
  rep.mean_coverage = n ? coverage_sum / n : 0;
  rep.render_ms_p50 = Median(render_ms);
  rep.seconds = t_start.Seconds();
  return rep;
}

}  // namespace navmark::sim
