// navmark calibrate FLIGHT --cache DIR --out CAMERA.json [tracking flags as locate]
// A calibration flight (dissertation §5.3.2) through calib::CalibrateFlight (locate with the
// current camera, keep the inliers of frames fixed near the reference pose, estimate camera and
// per-source bias, again until the estimate settles): here the flags, the flight folder and
// the cache, the table as the passes go, the camera file and the report.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "calib/calibrate_camera.h"
#include "calib/calibration_flight.h"
#include "cli/commands.h"
#include "cli/track_flags.h"
#include "common/atomic_file.h"
#include "common/camera_pose.h"
#include "common/geodesy.h"
#include "common/progress.h"
#include "common/stopwatch.h"
#include "eval/plot.h"
#include "flight/camera_file.h"
#include "flight/frame_image.h"

namespace navmark::cli {
namespace fs = std::filesystem;

namespace {

using common::DegToRad;
using common::RadToDeg;

struct CalibrateFlags {
  TrackFlags track;
  std::string flight_dir, out, report_dir;
  int iterations = 10;
  double max_error_m = 0;  // 0: from the pointing sigma and the bias estimated so far
  double pointing_sigma_deg = 3;
  int max_per_frame = 60;
  int64_t max_frames = 0;
  calib::CalibrationOptions options;
  bool no_bias = false, no_distortion = false, no_lever_arm = false, quiet = false;
};

// The flight's frames as the procedure takes them; the reference pose of every frame: on a
// calibration flight GPS, here the truth columns.
std::vector<calib::CalibrationFrame> FramesOf(const flight::Flight& f, int64_t n) {
  std::vector<calib::CalibrationFrame> r;
  for (int64_t i = 0; i < n; ++i) {
    const flight::FramePose& p = f.frames[i];
    calib::CalibrationFrame c;
    c.reference = {p.frame,
                   {DegToRad(p.lat_deg), DegToRad(p.lon_deg), p.height_m},
                   {DegToRad(p.roll_deg), DegToRad(p.pitch_deg), DegToRad(p.yaw_deg)}};
    c.time_s = p.time_s;
    c.ins = p.ins;
    c.agl_m = p.agl_m;
    r.push_back(c);
  }
  return r;
}

// Landmark id -> reference source, and source -> landmark positions (for the map), from the
// cache entries of the query.
struct SourceIndex {
  std::map<int64_t, int> source_of;
  std::map<int, std::vector<std::pair<double, double>>> lonlat;  // a sample per source
};

common::StatusOr<SourceIndex> IndexSources(client::cache::TileCache& cache,
                                           const v1::TileQuery& q) {
  SourceIndex idx;
  const std::string key = client::cache::TileCache::QueryKey(q);
  int64_t without = 0;
  for (const auto& e : cache.List()) {
    if (e.query_key != key) continue;
    auto t = cache.Get(e.tile, q);
    if (!t.ok()) continue;  // a damaged entry: locate does not use it either
    const v1::LandmarkColumns& c = t->response.landmarks();
    if (c.source_id_size() != c.id_size()) {
      without += c.id_size();
      continue;
    }
    for (int i = 0; i < c.id_size(); ++i) {
      idx.source_of[c.id(i)] = c.source_id(i);
      auto& v = idx.lonlat[c.source_id(i)];
      if (i % 4 == 0) v.emplace_back(c.lon_deg(i), c.lat_deg(i));
    }
  }
  if (idx.source_of.empty() && without > 0) {
    return common::FailedPrecondition(
        "the cached tiles carry no reference source ids (preloaded from an older server): "
        "preload again to estimate a bias per source");
  }
  return idx;
}

nlohmann::json EstimateJson(const calib::CalibrationResult& r, const CalibrateFlags& f,
                            const flight::Flight& flight, int iterations, bool converged,
                            double mean_error_m) {
  nlohmann::json p = nlohmann::json::object();
  for (int k = 0; k < calib::kNumCameraParameters; ++k) {
    const bool angle = k >= calib::kMountRoll && k <= calib::kMountYaw;
    const double scale = angle ? RadToDeg(1) : 1;
    p[calib::CameraParameterName(k)] = {
        {"change", r.delta[k] * scale},
        {"sigma", r.sigma[k] * scale},
        {"units", angle ? "deg" : (k >= calib::kLeverX ? "m" : (k >= calib::kK1 ? "" : "px"))},
        {"held", bool(r.held[k])}};
  }
  nlohmann::json held = nlohmann::json::array();
  for (const auto& h : r.held_parameters) held.push_back({{"name", h.name}, {"reason", h.reason}});
  nlohmann::json bias = nlohmann::json::array();
  for (const auto& [src, b] : r.bias_ned) {
    const Eigen::Matrix3d& c = r.bias_cov.at(src);
    bias.push_back({{"source_id", src},
                    {"north_m", b.x()},
                    {"east_m", b.y()},
                    {"down_m", b.z()},
                    {"sigma_m", {std::sqrt(c(0, 0)), std::sqrt(c(1, 1)), std::sqrt(c(2, 2))}},
                    {"observations", r.observations_per_source.at(src)}});
  }
  return {{"method", "calibration flight, dissertation 5.3.2"},
          {"flight", flight.info.name},
          {"reference", "flight truth columns (GPS on a real calibration flight)"},
          {"kind", f.track.kind},
          {"iterations", iterations},
          {"converged", converged},
          {"frames", r.frames},
          {"observations", r.observations},
          {"outliers", r.outliers},
          {"pixel_sigma", r.pixel_sigma},
          {"rms_before_px", r.rms_before_px},
          {"rms_after_px", r.rms_after_px},
          {"fixes_near_reference_mean_error_m", mean_error_m},
          {"parameters", p},
          {"held", held},
          {"bias_ned", bias}};
}

// Figures 28-29: image-plane residuals before and after, one colour per frame.
common::Status PlotResiduals(const calib::CalibrationResult& r,
                             const std::vector<calib::Observation>& obs,
                             const common::PinholeIntrinsics& k, const std::string& path) {
  eval::Canvas canvas(1400, 560,
                      "image-plane residuals: nominal camera (left) and calibrated "
                      "(right), one colour per frame");
  const auto draw = [&](cv::Rect area, const std::vector<Eigen::Vector2d>& res,
                        const std::string& label) {
    // Arrows exaggerated so that the larger set spans about 40 px on the plot.
    std::vector<double> n;
    for (const auto& v : res)
      if (v.allFinite()) n.push_back(v.norm());
    std::sort(n.begin(), n.end());
    const double p95 = n.empty() ? 1 : std::max(n[n.size() * 95 / 100], 1e-3);
    const double gain = 0.06 * k.width / p95;
    // Rows counted up from the image's bottom, so that the plot reads as the image does.
    auto ax = canvas.AddAxes(area, 0, k.width, 0, k.height,
                             label + " (arrows x" + std::to_string(int(std::round(gain))) + ")",
                             "rows above the bottom (px)");
    for (size_t i = 0; i < obs.size(); ++i) {
      if (!res[i].allFinite()) continue;
      // Outliers drawn at 3 x the 95th percentile, so that they stay on the panel.
      const Eigen::Vector2d r = res[i] * std::min(1.0, 3 * p95 / std::max(res[i].norm(), 1e-12));
      const Eigen::Vector2d a(obs[i].pixel.x(), k.height - obs[i].pixel.y());
      const Eigen::Vector2d b = a + gain * Eigen::Vector2d(r.x(), -r.y());
      canvas.Polyline(ax, {a.x(), b.x()}, {a.y(), b.y()}, eval::RunColor(obs[i].frame));
    }
  };
  char before[96], after[96];
  std::snprintf(before, sizeof before, "x (px); before: RMS %.2f px", r.rms_before_px);
  std::snprintf(after, sizeof after, "x (px); after: RMS %.2f px", r.rms_after_px);
  draw({70, 50, 600, 450}, r.residual_before, before);
  draw({770, 50, 600, 450}, r.residual_after, after);
  return canvas.Save(path);
}

// Figure 30: each source's landmarks and its estimated bias as an arrow, with the flight.
common::Status PlotBiasMap(const calib::CalibrationResult& r, const SourceIndex& src,
                           const flight::Flight& flight, int64_t n, const std::string& path) {
  double w = 1e9, s = 1e9, e = -1e9, nn = -1e9;
  for (const auto& [id, pts] : src.lonlat)
    for (const auto& [lon, lat] : pts)
      w = std::min(w, lon), e = std::max(e, lon), s = std::min(s, lat), nn = std::max(nn, lat);
  for (int64_t i = 0; i < n; ++i) {
    w = std::min(w, flight.frames[i].lon_deg), e = std::max(e, flight.frames[i].lon_deg);
    s = std::min(s, flight.frames[i].lat_deg), nn = std::max(nn, flight.frames[i].lat_deg);
  }
  if (!(e > w && nn > s)) return common::OkStatus();
  eval::Canvas canvas(900, 830, "estimated bias of each reference source (stored minus true)");
  auto ax = canvas.AddAxes({80, 50, 780, 680}, w, e, s, nn, "longitude (deg)", "latitude (deg)");
  std::vector<std::pair<std::string, cv::Scalar>> legend;
  int c = 0;
  const double m_per_deg_lat = 111320, m_per_deg_lon = 111320 * std::cos(DegToRad(0.5 * (s + nn)));
  const double scale = 0.08 * (nn - s) * m_per_deg_lat / 10;  // 10 m of bias = 8 % of the map
  for (const auto& [id, pts] : src.lonlat) {
    std::vector<double> x, y;
    double cx = 0, cy = 0;
    for (const auto& [lon, lat] : pts) x.push_back(lon), y.push_back(lat), cx += lon, cy += lat;
    const cv::Scalar colour = eval::RunColor(c++);
    canvas.Points(ax, x, y, colour * 0.5 + cv::Scalar(128, 128, 128), 1);
    auto b = r.bias_ned.find(id);
    if (b == r.bias_ned.end() || pts.empty()) continue;
    cx /= pts.size(), cy /= pts.size();
    const double ex = cx + scale * b->second.y() / m_per_deg_lon;
    const double ey = cy + scale * b->second.x() / m_per_deg_lat;
    canvas.Polyline(ax, {cx, ex}, {cy, ey}, colour, 3);
    canvas.Points(ax, {ex}, {ey}, colour, 5);
    char label[160];
    std::snprintf(label, sizeof label, "source %d: N %+.2f E %+.2f D %+.2f m", id, b->second.x(),
                  b->second.y(), b->second.z());
    legend.emplace_back(label, colour);
  }
  std::vector<double> fx, fy;
  for (int64_t i = 0; i < n; ++i)
    fx.push_back(flight.frames[i].lon_deg), fy.push_back(flight.frames[i].lat_deg);
  canvas.Polyline(ax, fx, fy, {40, 40, 40}, 1);
  legend.emplace_back("calibration flight", cv::Scalar(40, 40, 40));
  canvas.Legend({100, 70}, legend);
  canvas.Text({100, 815}, "arrows: horizontal bias, 10 m drawn as 8 % of the map's height");
  return canvas.Save(path);
}

// The procedure's options from the flags.
calib::CalibrationFlightOptions FlightOptions(const CalibrateFlags& f, const std::string& name,
                                              const client::NavigatorOptions& nav_opts,
                                              const std::string& journal) {
  calib::CalibrationFlightOptions co;
  co.navigator = nav_opts;
  co.estimator = f.options;
  co.estimator.bias = !f.no_bias;
  co.estimator.distortion = !f.no_distortion;
  co.estimator.lever_arm = !f.no_lever_arm;
  co.iterations = f.iterations;
  co.max_error_m = f.max_error_m;
  co.pointing_sigma_deg = f.pointing_sigma_deg;
  co.max_per_frame = f.max_per_frame;
  co.journal = journal;
  co.flight_name = name;
  return co;
}

// The report as the passes go: a progress bar per pass, a table row per estimate.
class PassTable {
 public:
  explicit PassTable(bool quiet) : quiet_(quiet) {}
  calib::CalibrationObserver Observer() {
    calib::CalibrationObserver observer;
    observer.frame = [this](int iteration, int64_t done, int64_t total, int near) {
      if (quiet_) return;
      if (!bar_)
        bar_ = std::make_unique<common::ProgressBar>("pass " + std::to_string(iteration), total);
      bar_->Update(done, std::to_string(near) + " frames near the reference");
    };
    observer.pass_done = [this](int) {
      if (bar_) bar_->Finish();
      bar_.reset();
    };
    observer.pass = [this](const calib::CalibrationPass& p) {
      if (!p.estimate_status.ok()) {
        if (estimated_) {
          std::fprintf(stderr, "pass %d: %s; keeping pass %d's estimate\n", p.iteration,
                       p.estimate_status.message().c_str(), p.iteration - 1);
        }
        return;
      }
      estimated_ = true;
      const calib::CalibrationResult& r = p.estimate;
      std::printf("%4d %7d %8d %9.2f %8.2f %8.3f %9.2f %9.2f %8.2f %8.2f\n", p.iteration, p.near,
                  p.inliers, p.mean_error_m, r.rms_before_px, r.rms_after_px, r.camera.fx,
                  r.camera.fy, r.camera.cx, r.camera.cy);
    };
    return observer;
  }

 private:
  bool quiet_;
  std::unique_ptr<common::ProgressBar> bar_;
  bool estimated_ = false;
};

// The report folder: bias.csv, the residuals' and the biases' plots.
common::Status WriteReport(const calib::CalibrationResult& result,
                           const calib::CalibrationFlightResult& calibrated,
                           const SourceIndex& sources, const flight::Flight& flight, int64_t n,
                           const common::PinholeIntrinsics& nominal, const std::string& report) {
  std::string csv =
      "source_id,bias_north_m,bias_east_m,bias_down_m,sigma_north_m,sigma_east_m,"
      "sigma_down_m,observations\n";
  for (const auto& [src, b] : result.bias_ned) {
    const Eigen::Matrix3d& c = result.bias_cov.at(src);
    char row[256];
    std::snprintf(row, sizeof row, "%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%d\n", src, b.x(), b.y(),
                  b.z(), std::sqrt(c(0, 0)), std::sqrt(c(1, 1)), std::sqrt(c(2, 2)),
                  result.observations_per_source.at(src));
    csv += row;
  }
  if (auto s = common::WriteFileAtomically(fs::path(report) / "bias.csv", csv); !s.ok()) return s;
  if (auto s = PlotResiduals(result, calibrated.observations, nominal,
                             (fs::path(report) / "residuals.png").string());
      !s.ok())
    return s;
  if (auto s =
          PlotBiasMap(result, sources, flight, n, (fs::path(report) / "bias_map.png").string());
      !s.ok())
    return s;

  return common::OkStatus();
}

// What the calibration found and how to use it.
void PrintResult(const calib::CalibrationResult& result, const CalibrateFlags& f,
                 const flight::Flight& flight, const common::PinholeIntrinsics& nominal,
                 int iteration, bool converged, double total_s, double solve_s,
                 const std::string& report) {
  std::printf("%s after %d pass(es)%s; %d inliers of %d frames, pixel sigma %.2f px, %d outliers\n",
              converged ? "converged" : "stopped", iteration,
              converged ? "" : " (--iterations reached; the estimate may still move)",
              result.observations, result.frames, result.pixel_sigma, result.outliers);
  std::printf(
      "  camera : fx %.2f (%+.2f %%), fy %.2f, cx %.2f (%+.2f), cy %.2f (%+.2f), k1 %.4f, "
      "k2 %.4f\n",
      result.camera.fx, 100 * (result.camera.fx / nominal.fx - 1), result.camera.fy,
      result.camera.cx, result.camera.cx - nominal.cx, result.camera.cy,
      result.camera.cy - nominal.cy, result.camera.k1, result.camera.k2);
  std::printf(
      "  mount  : rotated from nominal by roll %+.3f, pitch %+.3f, yaw %+.3f deg; lever "
      "arm %+.2f %+.2f %+.2f m\n",
      RadToDeg(result.delta[calib::kMountRoll]), RadToDeg(result.delta[calib::kMountPitch]),
      RadToDeg(result.delta[calib::kMountYaw]), result.mount.lever_arm_body.x(),
      result.mount.lever_arm_body.y(), result.mount.lever_arm_body.z());
  for (const auto& h : result.held_parameters)
    std::printf("  held   : %s: %s\n", h.name.c_str(), h.reason.c_str());
  for (const auto& [src, b] : result.bias_ned) {
    const Eigen::Matrix3d& c = result.bias_cov.at(src);
    std::printf(
        "  bias   : source %d: N %+.2f E %+.2f D %+.2f m (sigma %.2f %.2f %.2f m, %d "
        "inliers)\n",
        src, b.x(), b.y(), b.z(), std::sqrt(c(0, 0)), std::sqrt(c(1, 1)), std::sqrt(c(2, 2)),
        result.observations_per_source.at(src));
  }
  std::printf("  time   : %.1f s in all, %.2f s in the estimator\n", total_s, solve_s);
  std::printf(
      "  wrote %s (navmark locate --camera %s) and %s/{bias.csv,residuals.png,"
      "bias_map.png}\n",
      f.out.c_str(), f.out.c_str(), report.c_str());
  for (const auto& [src, b] : result.bias_ned) {
    std::printf(
        "  apply : navmark corrections apply --source %d --bias %.3f,%.3f,%.3f "
        "--origin 'calibration flight %s' --server HOST:PORT --token-file OPERATOR\n",
        src, b.x(), b.y(), b.z(), flight.info.name.c_str());
  }
}

common::Status Calibrate(CalibrateFlags& f) {
  const common::Stopwatch total;
  auto flight = flight::ReadFlight(f.flight_dir);
  if (!flight.ok()) return flight.status();
  auto kind = TrackKind(f.track);
  if (!kind.ok()) return kind.status();
  if (f.iterations < 1 || f.iterations > 100) return Failure("--iterations must be 1-100");
  if (!(f.max_error_m >= 0)) return Failure("--max-error must be a distance in metres, or 0");
  common::PinholeIntrinsics nominal;
  common::CameraMount nominal_mount;
  if (auto s = ChooseCamera(flight->info, f.track.camera_file, &nominal, &nominal_mount); !s.ok())
    return s;
  auto cache = client::cache::TileCache::Open(f.track.cache_dir, int64_t(1) << 40);
  if (!cache.ok()) return cache.status();
  if ((*cache)->List().empty()) {
    return Failure("the tile cache '" + f.track.cache_dir +
                   "' is empty: run `navmark preload` over the calibration flight first");
  }
  const int64_t n = f.max_frames > 0 ? std::min<int64_t>(f.max_frames, flight->frames.size())
                                     : int64_t(flight->frames.size());
  if (n == 0) return Failure("the flight has no frames");
  const client::NavigatorOptions nav_opts = NavigatorOptionsFrom(f.track, *kind);
  auto sources = IndexSources(**cache, nav_opts.locator.query);
  if (!sources.ok()) return sources.status();
  const std::string report = f.report_dir.empty()
                                 ? (fs::path(f.out).replace_extension("").string() + "-report")
                                 : f.report_dir;
  std::error_code ec;
  fs::create_directories(report, ec);
  if (ec) return Failure("cannot create the report folder '" + report + "': " + ec.message());
  const fs::path journal =
      fs::temp_directory_path() / ("navmark-calibrate-" + std::to_string(::getpid()) + ".journal");

  const calib::CalibrationFlightOptions co =
      FlightOptions(f, flight->info.name, nav_opts, journal.string());
  std::printf("calibrating %s over %lld frames (%s landmarks; reference: the truth columns)\n",
              flight->info.name.c_str(), static_cast<long long>(n), f.track.kind.c_str());
  std::printf("%4s %7s %8s %9s %8s %8s %9s %9s %8s %8s\n", "pass", "near", "inliers", "err (m)",
              "rms0 px", "rms px", "fx", "fy", "cx", "cy");
  PassTable table(f.quiet);
  const auto frames = FramesOf(*flight, n);
  auto image = [&](size_t i) {
    return flight::ReadFrameGrey((fs::path(f.flight_dir) / flight->frames[i].image).string());
  };
  auto calibrated = calib::CalibrateFlight(cache->get(), nominal, nominal_mount, frames, image,
                                           sources->source_of, co, table.Observer());
  if (!calibrated.ok()) return calibrated.status();
  const calib::CalibrationResult& result = calibrated->estimate;
  const int iteration = calibrated->passes;
  const bool converged = calibrated->converged;
  const double solve_s = calibrated->solve_s;

  // The calibration file and the report.
  flight::CameraFile file;
  file.camera = result.camera;
  file.mount = result.mount;
  file.estimate_json =
      EstimateJson(result, f, *flight, iteration, converged, calibrated->mean_error_m).dump();
  if (auto s = flight::WriteCameraFile(f.out, file); !s.ok()) return s;
  NAVMARK_RETURN_IF_ERROR(WriteReport(result, *calibrated, *sources, *flight, n, nominal, report));
  PrintResult(result, f, *flight, nominal, iteration, converged, total.Seconds(), solve_s, report);
  return common::OkStatus();
}

}  // namespace

void RegisterCalibrate(CLI::App& app, GlobalFlags&, Action& action) {
  static CalibrateFlags f;
  CLI::App* cmd = app.add_subcommand(
      "calibrate", "estimate the camera and each source's position bias from a calibration flight");
  cmd->footer(
      "A calibration flight (dissertation §5.3.2) has an accurate pose reference (GPS; in\n"
      "simulation the truth columns of poses.csv). Each pass locates the flight on board with\n"
      "the current camera (the nominal one first), keeps the inliers of frames fixed within\n"
      "--max-error of the reference, and estimates in one robust problem the intrinsics\n"
      "(fx, fy, cx, cy, k1, k2), the mount's rotation and lever arm, and one NED bias per\n"
      "reference source (stored minus true position). Parameters the flight does not observe\n"
      "are held at nominal and named with the reason. Passes repeat until the estimate moves\n"
      "an image point by less than 0.1 px and the lever arm and each bias by 10 cm.\n\n"
      "Writes the camera file (--out; docs/aircraft.md, \"Calibration and bias correction\") for\n"
      "`locate --camera`, and a report folder: bias.csv, residuals.png (Figures 28-29),\n"
      "bias_map.png (Figure 30).\n"
      "Apply a source's bias with `navmark corrections apply` (operator token).\n\n"
      "Examples:\n"
      "  navmark calibrate flights/cal --cache cache --kind template --out cal/camera.json\n"
      "  navmark locate flights/eval --cache cache --kind template --camera cal/camera.json "
      "--out runs/eval");
  cmd->add_option("flight", f.flight_dir, "calibration flight folder")->required();
  cmd->add_option("--out", f.out, "camera calibration file to write (JSON)")->required();
  cmd->add_option("--report", f.report_dir,
                  "folder for bias.csv and the figures (default: next to --out)");
  AddTrackFlags(cmd, f.track);  // --camera: the camera to start from and centre the priors on
  cmd->add_option("--iterations", f.iterations, "at most this many locate-and-estimate passes")
      ->capture_default_str();
  cmd->add_option("--max-error", f.max_error_m,
                  "use frames whose fix lies within this distance of the reference, m (0: 30 m + "
                  "the bias so far + 3 x height x tan(pointing sigma))")
      ->capture_default_str();
  cmd->add_option("--pointing-sigma", f.pointing_sigma_deg,
                  "how far off the nominal camera may point, degrees (1 sigma): widens the first "
                  "pass's search by height x tan of it; a quarter of that each pass after")
      ->capture_default_str();
  cmd->add_option("--inliers-per-frame", f.max_per_frame,
                  "use at most this many of a frame's inliers, spread over it (0: all)")
      ->capture_default_str();
  cmd->add_option("--frames", f.max_frames, "use the first this many frames");
  cmd->add_option("--min-frames", f.options.min_frames,
                  "refuse a flight with fewer frames near the reference")
      ->capture_default_str();
  cmd->add_flag("--no-bias", f.no_bias, "estimate the camera only (no per-source bias)");
  cmd->add_flag("--no-distortion", f.no_distortion, "hold k1 and k2 at nominal");
  cmd->add_flag("--no-lever-arm", f.no_lever_arm, "hold the lever arm at nominal");
  cmd->add_flag("-q,--quiet", f.quiet, "no progress bar");
  cmd->callback([&] { action = [&] { return Report(Calibrate(f)); }; });
}

}  // namespace navmark::cli
