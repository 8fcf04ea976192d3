#include "flight/camera_file.h"

#include <Eigen/LU>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "flight/json_int.h"

namespace navmark::flight {

using json = nlohmann::json;

json CameraJson(const common::PinholeIntrinsics& k) {
  return {{"model", "pinhole-radial"},
          {"width", k.width},
          {"height", k.height},
          {"fx", k.fx},
          {"fy", k.fy},
          {"cx", k.cx},
          {"cy", k.cy},
          {"k1", k.k1},
          {"k2", k.k2}};
}

json MountJson(const common::CameraMount& m) {
  json r = json::array();
  for (int i = 0; i < 3; ++i)
    r.push_back({m.R_cam_body(i, 0), m.R_cam_body(i, 1), m.R_cam_body(i, 2)});
  return {{"R_cam_body", r},
          {"lever_arm_body_m", {m.lever_arm_body.x(), m.lever_arm_body.y(), m.lever_arm_body.z()}}};
}

common::StatusOr<common::PinholeIntrinsics> ParseCamera(const json& c, const std::string& where) {
  common::PinholeIntrinsics k;
  try {
    if (c.value("model", "pinhole-radial") != "pinhole-radial") {
      return common::InvalidArgument("camera in " + where + ": model '" +
                                     c.at("model").get<std::string>() +
                                     "' is not known (pinhole-radial is)");
    }
    k.width = IntAt(c, "width");
    k.height = IntAt(c, "height");
    k.fx = c.at("fx");
    k.fy = c.at("fy");
    k.cx = c.at("cx");
    k.cy = c.at("cy");
    k.k1 = c.value("k1", 0.0);
    k.k2 = c.value("k2", 0.0);
  } catch (const json::exception& e) {
    return common::InvalidArgument("camera in " + where + " is damaged: " + e.what());
  }
  NAVMARK_RETURN_IF_ERROR(k.Validate().WithContext("camera in " + where));
  return k;
}

common::StatusOr<common::CameraMount> ParseMount(const json& m, const std::string& where) {
  common::CameraMount mount;
  try {
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) mount.R_cam_body(r, k) = m.at("R_cam_body").at(r).at(k);
    for (int k = 0; k < 3; ++k) mount.lever_arm_body[k] = m.at("lever_arm_body_m").at(k);
  } catch (const json::exception& e) {
    return common::InvalidArgument("mount in " + where + " is damaged: " + e.what());
  }
  const Eigen::Matrix3d& R = mount.R_cam_body;
  if (!R.allFinite() || !mount.lever_arm_body.allFinite() ||
      (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0) {
    return common::InvalidArgument("mount in " + where +
                                   ": R_cam_body is not a rotation (orthonormal, det +1), or "
                                   "the lever arm is not finite");
  }
  return mount;
}

common::Status WriteCameraFile(const std::string& path, const CameraFile& f) {
  json j;
  j["format"] = "navmark-camera";
  j["format_version"] = f.format_version;
  j["camera"] = CameraJson(f.camera);
  j["mount"] = MountJson(f.mount);
  j["estimate"] = json::parse(f.estimate_json);
  return common::WriteFileAtomically(path, j.dump(2) + "\n");
}

common::StatusOr<CameraFile> ReadCameraFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    return common::NotFound("cannot read the camera file '" + path +
                            "' (write one with `navmark calibrate`)");
  }
  CameraFile f;
  json j;
  try {
    j = json::parse(in);
    if (!j.is_object() || j.value("format", "") != "navmark-camera") {
      return common::InvalidArgument("'" + path +
                                     "' is not a NavMark camera file (\"format\": "
                                     "\"navmark-camera\")");
    }
    f.format_version = IntAt(j, "format_version");
    if (j.contains("estimate")) f.estimate_json = j.at("estimate").dump();
  } catch (const json::exception& e) {
    return common::InvalidArgument("the camera file '" + path + "' is damaged: " + e.what());
  }
  if (f.format_version > kCameraFormatVersion || f.format_version < 1) {
    return common::FailedPrecondition("camera file '" + path + "' has format version " +
                                      std::to_string(f.format_version) + "; this build reads 1-" +
                                      std::to_string(kCameraFormatVersion) + ": upgrade NavMark");
  }
  if (!j.contains("camera") || !j.contains("mount")) {
    return common::InvalidArgument("the camera file '" + path + "' needs \"camera\" and \"mount\"");
  }
  NAVMARK_ASSIGN_OR_RETURN(f.camera, ParseCamera(j.at("camera"), path));
  NAVMARK_ASSIGN_OR_RETURN(f.mount, ParseMount(j.at("mount"), path));
  return f;
}

}  // namespace navmark::flight
