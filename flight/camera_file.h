// The camera an aircraft believes it flies: intrinsics and mounting in JSON, as flight.json
// holds them and as a camera calibration file (`navmark calibrate` writes it; `locate
// --camera` and `navmark-onboard --camera` read it) carries them, with how they were found.
//
//   {"format": "navmark-camera", "format_version": 1,
//    "camera": {"model": "pinhole-radial", "width", "height", "fx", "fy", "cx", "cy", "k1", "k2"},
//    "mount": {"R_cam_body": [[3], [3], [3]], "lever_arm_body_m": [3]},
//    "estimate": {...}}   // optional: what calibrate estimated, held and how well (free form)
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>

#include "common/camera.h"
#include "common/status.h"

namespace navmark::flight {

inline constexpr int kCameraFormatVersion = 1;

struct CameraFile {
  int format_version = kCameraFormatVersion;
  common::PinholeIntrinsics camera;
  common::CameraMount mount;
  std::string estimate_json = "{}";  // calibrate's report: parameters, sigmas, held, residuals
};

common::Status WriteCameraFile(const std::string& path, const CameraFile& file);
common::StatusOr<CameraFile> ReadCameraFile(const std::string& path);

// The "camera" and "mount" objects, shared with flight.json. Parsing checks the intrinsics
// (Validate) and that R_cam_body is a rotation; `where` names the file in errors.
nlohmann::json CameraJson(const common::PinholeIntrinsics& k);
nlohmann::json MountJson(const common::CameraMount& m);
common::StatusOr<common::PinholeIntrinsics> ParseCamera(const nlohmann::json& j,
                                                        const std::string& where);
common::StatusOr<common::CameraMount> ParseMount(const nlohmann::json& j, const std::string& where);

}  // namespace navmark::flight
