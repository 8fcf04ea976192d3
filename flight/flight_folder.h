// A simulated flight on disk, the one format the simulator writes and the onboard pipeline
// (`navmark locate`) and the evaluation (`navmark eval`) read:
//
//   flight.json    what the flight is: the true camera and mounting (which rendered the
//                  frames), the nominal ones (what the aircraft believes it flies: what
//                  `locate` uses unless given a calibrated --camera), frame rate, the
//                  orthoimage and terrain it was rendered from (with SHA-256), every setting
//   poses.csv      one row per frame: truth pose, INS solution, INS covariance
//   frames/        the frames, 8-bit grey PNG, named in poses.csv
//   sources/       copies (or hard links) of the orthoimage and DEM, when included
//
// A folder is written under a temporary name and renamed when complete, so a reader never
// sees half a flight.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/camera.h"
#include "common/ins_sample.h"
#include "common/status.h"

namespace navmark::flight {

inline constexpr int kFlightFormatVersion = 1;

// One row of poses.csv, in the file's units (degrees, metres, seconds). Truth first, then what
// the INS reported, then the INS covariance (NED, m^2) and attitude sigmas (deg).
struct FramePose {
  int64_t frame = 0;
  double time_s = 0;
  std::string image;    // relative to the flight folder, e.g. frames/000000.png
  double coverage = 0;  // fraction of pixels that saw the orthoimage
  double lat_deg = 0, lon_deg = 0, height_m = 0;  // truth, camera body origin, ellipsoidal
  double roll_deg = 0, pitch_deg = 0, yaw_deg = 0;
  double agl_m = 0;  // truth height above the terrain below
  // What the INS reported (the ins_ columns); its dvar_* 0 on the first frame.
  common::InsSample ins;

  bool operator==(const FramePose&) const = default;
};

struct FlightInfo {
  int format_version = kFlightFormatVersion;
  std::string name;
  common::PinholeIntrinsics camera;  // the true camera: what rendered the frames
  common::CameraMount mount;
  // What the aircraft believes (spec sheet, drawing): equal to the true ones unless the flight
  // was simulated with camera errors; a flight.json without them reads as equal.
  common::PinholeIntrinsics nominal_camera;
  common::CameraMount nominal_mount;
  double frame_rate_hz = 1;
  std::string ortho_path;  // as given (absolute) ...
  std::string ortho_copy;  // ... and the copy in the folder ("" if not included)
  std::string ortho_sha256;
  int ortho_band = 0;
  std::string ortho_band_description;
  std::string terrain_kind;  // "plane" or "dem"
  double terrain_msl_m = 0;  // the plane's height above MSL
  std::string dem_path, dem_copy, dem_sha256;
  std::string settings_json = "{}";  // trajectory, INS model, appearance, renderer: as run

  bool operator==(const FlightInfo& o) const;
};

struct Flight {
  std::string dir;
  FlightInfo info;
  std::vector<FramePose> frames;
};

// Writes flight.json and poses.csv into `dir` (which exists), each by write-then-rename.
common::Status WriteFlightFiles(const std::string& dir, const FlightInfo& info,
                                const std::vector<FramePose>& frames);
// Reads and checks a flight folder: format version, columns, every frame's file present.
common::StatusOr<Flight> ReadFlight(const std::string& dir, bool check_frames = true);

// The poses.csv header, in order.
const std::vector<std::string>& PoseColumns();

}  // namespace navmark::flight
