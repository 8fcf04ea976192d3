#include "calib/calibration_flight.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "common/camera_pose.h"
#include "common/geodesy.h"
#include "common/stopwatch.h"

namespace navmark::calib {
namespace {

struct PassData {
  std::vector<Observation> obs;
  int fixes = 0, near = 0;
  double mean_error_m = 0;
};

// One pass of the onboard pipeline with `camera`: the inliers of the frames fixed within the
// error limit (3-D) of their reference.
common::StatusOr<PassData> LocateOnce(
    client::cache::TileCache* cache, const common::PinholeIntrinsics& camera,
    const common::CameraMount& mount, const std::vector<CalibrationFrame>& frames,
    const std::function<common::StatusOr<cv::Mat>(size_t)>& image,
    const std::map<int64_t, int>& source_of, const CalibrationFlightOptions& o, int iteration,
    double pointing_sigma_rad, double bias_m, const CalibrationObserver& observer) {
  std::error_code ec;
  std::filesystem::remove(o.journal, ec);
  // The camera is measured against the landmarks' stored places: residuals learned along the
  // flight (track/landmark_residuals.h) would fold the camera's own error into the map.
  client::NavigatorOptions nav_options = o.navigator;
  nav_options.locator.learn_residuals = false;
  NAVMARK_ASSIGN_OR_RETURN(
      auto nav, client::Navigator::Start(cache, camera, mount, nav_options, frames[0].ins,
                                         o.journal, o.flight_name));
  PassData pass;
  double sum_err = 0;
  const int64_t n = int64_t(frames.size());
  for (int64_t i = 0; i < n; ++i) {
    const CalibrationFrame& f = frames[size_t(i)];
    NAVMARK_ASSIGN_OR_RETURN(auto grey, image(size_t(i)));
    // An uncalibrated camera points up to a few degrees off: where the landmarks will appear
    // is that much less certain than the INS alone says (h tan(sigma) on the ground).
    client::InsSample ins = f.ins;
    const double spread = std::max(f.agl_m, 0.0) * std::tan(pointing_sigma_rad);
    ins.var_n_m2 += spread * spread;
    ins.var_e_m2 += spread * spread;
    NAVMARK_ASSIGN_OR_RETURN(auto out, nav->Step(f.reference.frame, f.time_s, grey, ins));
    if (observer.frame) observer.frame(iteration, i + 1, n, pass.near);
    if (!out.fix()) continue;
    ++pass.fixes;
    const client::track::TrackResult& t = out.locate.track;
    const double err = common::LocalNed(f.reference.body).ToNed(t.body).norm();
    // Near the reference: within what the camera's pointing and the database's bias explain.
    const double limit = o.max_error_m > 0 ? o.max_error_m : 30 + bias_m + 3 * spread;
    if (!(err <= limit)) continue;
    ++pass.near;
    sum_err += err;
    // At most max_per_frame inliers, spread over the frame's list: a frame's inliers share
    // their errors, so more of them add time, not evidence (the estimator counts a frame once).
    const size_t m = std::min(t.inlier_ids.size(), t.inlier_pixels.size());
    const size_t step = o.max_per_frame > 0 ? (m + o.max_per_frame - 1) / o.max_per_frame : 1;
    for (size_t k = 0; k < m; k += std::max<size_t>(step, 1)) {
      Observation ob;
      ob.frame = int(i);
      ob.pixel = t.inlier_pixels[k];
      ob.landmark_ecef = t.inlier_ecef[k];
      ob.landmark_id = t.inlier_ids[k];
      auto s = source_of.find(ob.landmark_id);
      ob.source_id = s == source_of.end() ? 0 : s->second;
      pass.obs.push_back(ob);
    }
  }
  if (observer.pass_done) observer.pass_done(iteration);
  pass.mean_error_m = pass.near ? sum_err / pass.near : 0;
  return pass;
}

}  // namespace

bool Settled(const CalibrationResult& a, const CalibrationResult& b) {
  const common::PinholeIntrinsics& ka = a.camera;
  const Eigen::Matrix3d R = b.mount.R_cam_body.transpose() * a.mount.R_cam_body;  // cam a -> b
  for (int i = 0; i <= 8; ++i) {
    for (int j = 0; j <= 8; ++j) {
      const Eigen::Vector2d p((ka.width - 1) * i / 8.0, (ka.height - 1) * j / 8.0);
      const auto q = b.camera.Project(R * ka.Ray(p));
      if (!q || (*q - p).norm() > 0.1) return false;
    }
  }
  if ((a.mount.lever_arm_body - b.mount.lever_arm_body).norm() > 0.1) return false;
  for (const auto& [src, v] : a.bias_ned) {
    auto it = b.bias_ned.find(src);
    if (it == b.bias_ned.end() || (v - it->second).norm() > 0.1) return false;
  }
  return true;
}

common::StatusOr<CalibrationFlightResult> CalibrateFlight(
    client::cache::TileCache* cache, const common::PinholeIntrinsics& nominal,
    const common::CameraMount& nominal_mount, const std::vector<CalibrationFrame>& frames,
    const std::function<common::StatusOr<cv::Mat>(size_t)>& image,
    const std::map<int64_t, int>& source_of, const CalibrationFlightOptions& o,
    const CalibrationObserver& observer) {
  if (frames.empty()) return common::InvalidArgument("the flight has no frames");
  if (o.iterations < 1 || o.iterations > 100)
    return common::InvalidArgument("iterations must be 1-100");
  if (!(o.max_error_m >= 0))
    return common::InvalidArgument("the error limit must be a distance in metres, or 0");
  std::vector<ReferenceFrame> refs;
  for (const auto& f : frames) refs.push_back(f.reference);
  common::PinholeIntrinsics camera = nominal;
  common::CameraMount mount = nominal_mount;
  CalibrationFlightResult out;
  CalibrationResult previous;
  bool have = false;
  int iteration = 0;
  double bias_m = 0;  // the largest bias estimated so far
  std::error_code ec;
  for (iteration = 1; iteration <= o.iterations; ++iteration) {
    // The first pass searches as widely as the nominal camera's pointing is uncertain; each
    // calibration narrows it.
    const double pointing = common::DegToRad(o.pointing_sigma_deg) * std::pow(0.25, iteration - 1);
    auto p = LocateOnce(cache, camera, mount, frames, image, source_of, o, iteration, pointing,
                        bias_m, observer);
    if (!p.ok()) {
      std::filesystem::remove(o.journal, ec);
      return p.status();
    }
    const common::Stopwatch t_solve;
    auto r = CalibrateCamera(nominal, nominal_mount, refs, p->obs, o.estimator);
    out.solve_s += t_solve.Seconds();
    CalibrationPass report;
    report.iteration = iteration;
    report.fixes = p->fixes;
    report.near = p->near;
    report.inliers = int(p->obs.size());
    report.mean_error_m = p->mean_error_m;
    if (!r.ok()) {
      report.estimate_status = r.status();
      if (observer.pass) observer.pass(report);
      if (have) {
        --iteration;  // pass iteration - 1's estimate stands
        break;
      }
      std::filesystem::remove(o.journal, ec);
      return common::Status(r.status().code(),
                            r.status().message() + " (" + std::to_string(p->fixes) + " fixes, " +
                                std::to_string(p->near) + " near the reference; see --max-error)");
    }
    report.estimate = *r;
    if (observer.pass) observer.pass(report);
    out.observations = std::move(p->obs);
    out.mean_error_m = p->mean_error_m;
    previous = out.estimate;
    out.estimate = *r;
    camera = r->camera;
    mount = r->mount;
    bias_m = 0;
    for (const auto& [src, b] : r->bias_ned) bias_m = std::max(bias_m, b.norm());
    if (have && Settled(out.estimate, previous)) {
      out.converged = true;
      break;
    }
    have = true;
  }
  std::filesystem::remove(o.journal, ec);
  out.passes = std::min(iteration, o.iterations);
  // Without bias terms there is no bias to report or apply.
  if (!o.estimator.bias) out.estimate.bias_ned.clear();
  return out;
}

}  // namespace navmark::calib
