// One simulated flight end to end: trajectory -> truth pose per frame -> INS solution ->
// rendered frame -> appearance -> flight folder (flight/flight_folder.h).
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "common/camera.h"
#include "common/status.h"
#include "sim/appearance.h"
#include "sim/ins_model.h"
#include "sim/renderer.h"
#include "sim/trajectory.h"

namespace navmark::sim {

struct SimulationOptions {
  std::string ortho;  // orthoimage to render from
  int band = 0;       // 0 = as ingest chooses
  std::string dem;    // "" = plane at terrain_msl_m
  double terrain_msl_m = 0;
  common::PinholeIntrinsics camera;  // the true camera, which renders the frames
  common::CameraMount mount;
  // What the aircraft believes it flies, recorded in flight.json for `locate`; a nominal camera
  // of width 0 means the true one.
  common::PinholeIntrinsics nominal_camera;
  common::CameraMount nominal_mount;
  double frame_rate_hz = 1;
  int64_t max_frames = 0;  // 0 = the whole trajectory
  InsErrorModel ins;
  Appearance appearance;
  RenderOptions render;
  bool include_sources = true;  // hard-link (or copy) the orthoimage and DEM into sources/
  bool overwrite = false;
  std::string out;  // the flight folder
  std::string name;
  std::string trajectory_json = "{}";  // how the trajectory was made, recorded as given
};

struct SimulationReport {
  int64_t frames = 0;
  double mean_coverage = 0;
  double render_ms_p50 = 0;
  double seconds = 0;
};

// Progress: (frames done, total).
using SimulationProgress = std::function<void(int64_t, int64_t)>;

// Shared pieces callers usually need before a flight: the terrain the options describe.
common::StatusOr<std::unique_ptr<Terrain>> MakeTerrain(const std::string& dem, double msl);

// Renders the flight into `options.out` (via a temporary folder renamed when complete).
common::StatusOr<SimulationReport> Simulate(const SimulationOptions& options,
                                            const Trajectory& trajectory,
                                            const SimulationProgress& progress = {});

}  // namespace navmark::sim
