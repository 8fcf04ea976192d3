// The calibration estimator's time for a 100-frame calibration flight (issue: under 30 s),
// beside a baseline in the same run: the same flight with every inlier a template frame gives
// (150 per frame) against calibrate's default of at most 60 per frame, which, since a frame's
// inliers count as one frame's evidence, changes the estimate by less than its sigma. Median
// of --repeats runs each; also the estimate's error against the truth.
//
//   build/bin/bench_calibration [--frames 100] [--repeats 5]
// The whole command (locate passes included) is timed by scripts/calibration_experiment.sh.
#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>

#include "calib/calibrate_camera.h"
#include "common/stopwatch.h"
#include "support/calibration_flight.h"

using namespace navmark;

namespace {

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"time the calibration estimator on a synthetic 100-frame calibration flight"};
  int frames = 100, repeats = 5;
  double noise = 0.5;
  app.add_option("--frames", frames, "frames of the flight")->capture_default_str();
  app.add_option("--repeats", repeats, "runs per configuration (median)")->capture_default_str();
  app.add_option("--noise", noise, "pixel noise, px")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  const testing::CalibrationTruth truth = testing::SeedTruth();
  std::printf("%-22s %8s %12s %10s %10s %12s %10s\n", "inliers per frame", "inliers", "median (s)",
              "ratio", "fx err px", "mount err deg", "bias err m");
  double base = 0;
  for (int per_frame : {150, 60}) {
    const testing::CalibrationFlight f = testing::FlyCalibration(
        truth, testing::CalibrationPath::kTurnsAndClimbs, frames, noise, 11, per_frame);
    std::vector<double> t;
    calib::CalibrationResult r;
    for (int i = 0; i < repeats; ++i) {
      const common::Stopwatch w;
      auto res = calib::CalibrateCamera(testing::NominalCamera(), common::CameraMount::Downward(0),
                                        f.frames, f.obs, {});
      t.push_back(w.Seconds());
      if (!res.ok()) {
        std::fprintf(stderr, "calibration failed: %s\n", res.status().message().c_str());
        return 1;
      }
      r = *res;
    }
    const double m = Median(t);
    if (base == 0) base = m;
    const double mount_err =
        Eigen::AngleAxisd(r.mount.R_cam_body.transpose() * truth.mount.R_cam_body).angle() * 180 /
        M_PI;
    std::printf("%-22d %8zu %12.3f %10.2f %10.3f %12.4f %10.3f\n", per_frame, f.obs.size(), m,
                m / base, r.camera.fx - truth.camera.fx, mount_err,
                (r.bias_ned.at(1) - truth.bias.at(1)).head<2>().norm());
  }
  return 0;
}
