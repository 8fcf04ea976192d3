#include "flight/flight_folder.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/atomic_file.h"
#include "common/number_text.h"
#include "flight/camera_file.h"
#include "flight/json_int.h"

namespace navmark::flight {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// Every numeric column with its member, so writer and reader cannot drift apart.
struct Column {
  const char* name;
  double FramePose::*member = nullptr;       // a column of the truth, or
  double common::InsSample::*ins = nullptr;  // one of the INS's (FramePose::ins)
  double& Of(FramePose& p) const { return ins ? p.ins.*ins : p.*member; }
  double Of(const FramePose& p) const { return ins ? p.ins.*ins : p.*member; }
};
const std::vector<Column>& NumericColumns() {
  static const std::vector<Column> cols = {
      {"time_s", &FramePose::time_s},
      {"coverage", &FramePose::coverage},
      {"lat_deg", &FramePose::lat_deg},
      {"lon_deg", &FramePose::lon_deg},
      {"height_m", &FramePose::height_m},
      {"roll_deg", &FramePose::roll_deg},
      {"pitch_deg", &FramePose::pitch_deg},
      {"yaw_deg", &FramePose::yaw_deg},
      {"agl_m", &FramePose::agl_m},
      {"ins_lat_deg", nullptr, &common::InsSample::lat_deg},
      {"ins_lon_deg", nullptr, &common::InsSample::lon_deg},
      {"ins_height_m", nullptr, &common::InsSample::height_m},
      {"ins_roll_deg", nullptr, &common::InsSample::roll_deg},
      {"ins_pitch_deg", nullptr, &common::InsSample::pitch_deg},
      {"ins_yaw_deg", nullptr, &common::InsSample::yaw_deg},
      {"ins_var_n_m2", nullptr, &common::InsSample::var_n_m2},
      {"ins_var_e_m2", nullptr, &common::InsSample::var_e_m2},
      {"ins_var_d_m2", nullptr, &common::InsSample::var_d_m2},
      {"ins_cov_ne_m2", nullptr, &common::InsSample::cov_ne_m2},
      {"ins_sigma_roll_deg", nullptr, &common::InsSample::sigma_roll_deg},
      {"ins_sigma_pitch_deg", nullptr, &common::InsSample::sigma_pitch_deg},
      {"ins_sigma_yaw_deg", nullptr, &common::InsSample::sigma_yaw_deg},
      {"ins_dvar_n_m2", nullptr, &common::InsSample::dvar_n_m2},
      {"ins_dvar_e_m2", nullptr, &common::InsSample::dvar_e_m2},
      {"ins_dvar_d_m2", nullptr, &common::InsSample::dvar_d_m2},
  };
  return cols;
}

}  // namespace

const std::vector<std::string>& PoseColumns() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n{"frame", "image"};
    for (const auto& c : NumericColumns()) n.emplace_back(c.name);
    return n;
  }();
  return names;
}

bool FlightInfo::operator==(const FlightInfo& o) const {
  auto k = [](const common::PinholeIntrinsics& a) {
    return std::tuple(a.fx, a.fy, a.cx, a.cy, a.width, a.height, a.k1, a.k2);
  };
  auto m = [](const common::CameraMount& a, const common::CameraMount& b) {
    return a.R_cam_body == b.R_cam_body && a.lever_arm_body == b.lever_arm_body;
  };
  return format_version == o.format_version && name == o.name && k(camera) == k(o.camera) &&
         m(mount, o.mount) && k(nominal_camera) == k(o.nominal_camera) &&
         m(nominal_mount, o.nominal_mount) && frame_rate_hz == o.frame_rate_hz &&
         ortho_path == o.ortho_path && ortho_copy == o.ortho_copy &&
         ortho_sha256 == o.ortho_sha256 && ortho_band == o.ortho_band &&
         ortho_band_description == o.ortho_band_description && terrain_kind == o.terrain_kind &&
         terrain_msl_m == o.terrain_msl_m && dem_path == o.dem_path && dem_copy == o.dem_copy &&
         dem_sha256 == o.dem_sha256 && json::parse(settings_json) == json::parse(o.settings_json);
}

common::Status WriteFlightFiles(const std::string& dir, const FlightInfo& info,
                                const std::vector<FramePose>& frames) {
  json j;
  j["format"] = "navmark-flight";
  j["format_version"] = info.format_version;
  j["name"] = info.name;
  j["camera"] = CameraJson(info.camera);
  j["mount"] = MountJson(info.mount);
  // No nominal camera given: the aircraft believes the true one.
  const bool nominal = info.nominal_camera.width > 0;
  j["nominal_camera"] = CameraJson(nominal ? info.nominal_camera : info.camera);
  j["nominal_mount"] = MountJson(nominal ? info.nominal_mount : info.mount);
  j["frame_rate_hz"] = info.frame_rate_hz;
  j["frames"] = frames.size();
  j["orthoimage"] = {{"path", info.ortho_path},
                     {"copy", info.ortho_copy},
                     {"sha256", info.ortho_sha256},
                     {"band", info.ortho_band},
                     {"band_description", info.ortho_band_description}};
  j["terrain"] = {{"kind", info.terrain_kind},
                  {"msl_height_m", info.terrain_msl_m},
                  {"dem_path", info.dem_path},
                  {"dem_copy", info.dem_copy},
                  {"dem_sha256", info.dem_sha256}};
  j["settings"] = json::parse(info.settings_json);
  NAVMARK_RETURN_IF_ERROR(
      common::WriteFileAtomically(fs::path(dir) / "flight.json", j.dump(2) + "\n"));

  std::string csv;
  const auto& names = PoseColumns();
  for (size_t i = 0; i < names.size(); ++i) csv += (i ? "," : "") + names[i];
  csv += "\n";
  for (const FramePose& f : frames) {
    csv += std::to_string(f.frame) + "," + f.image;
    for (const auto& c : NumericColumns()) csv += "," + common::ExactText(c.Of(f));
    csv += "\n";
  }
  return common::WriteFileAtomically(fs::path(dir) / "poses.csv", csv);
}

namespace {

// A CSV line's cells; a line ending of CR LF (a file saved on Windows) is one line ending.
std::vector<std::string> SplitCsvLine(std::string line) {
  if (!line.empty() && line.back() == '\r') line.pop_back();
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) cells.push_back(cell);
  return cells;
}

// flight.json: what the flight is (camera, mount, sources, settings).
common::StatusOr<FlightInfo> ReadFlightInfo(const std::string& dir) {
  const fs::path jpath = fs::path(dir) / "flight.json";
  std::ifstream jin(jpath);
  if (!jin) {
    return common::NotFound("'" + dir +
                            "' is not a flight folder: no flight.json (make one with "
                            "`navmark sim`)");
  }
  FlightInfo i;
  try {
    const json j = json::parse(jin);
    if (j.value("format", "") != "navmark-flight") {
      return common::InvalidArgument("'" + jpath.string() +
                                     "' is not a NavMark flight description");
    }
    i.format_version = IntAt(j, "format_version");
    if (i.format_version > kFlightFormatVersion) {
      return common::FailedPrecondition(
          "flight '" + dir + "' has format version " + std::to_string(i.format_version) +
          "; this build reads up to " + std::to_string(kFlightFormatVersion) + ": upgrade NavMark");
    }
    i.name = j.at("name").get<std::string>();
    NAVMARK_ASSIGN_OR_RETURN(i.camera, ParseCamera(j.at("camera"), jpath.string()));
    NAVMARK_ASSIGN_OR_RETURN(i.mount, ParseMount(j.at("mount"), jpath.string()));
    // A flight without a nominal camera was flown with the camera it believes it has.
    i.nominal_camera = i.camera;
    i.nominal_mount = i.mount;
    if (j.contains("nominal_camera")) {
      NAVMARK_ASSIGN_OR_RETURN(i.nominal_camera,
                               ParseCamera(j.at("nominal_camera"), jpath.string()));
    }
    if (j.contains("nominal_mount")) {
      NAVMARK_ASSIGN_OR_RETURN(i.nominal_mount, ParseMount(j.at("nominal_mount"), jpath.string()));
    }
    i.frame_rate_hz = j.at("frame_rate_hz");
    const json& o = j.at("orthoimage");
    i.ortho_path = o.at("path");
    i.ortho_copy = o.at("copy");
    i.ortho_sha256 = o.at("sha256");
    i.ortho_band = IntAt(o, "band");
    i.ortho_band_description = o.at("band_description");
    const json& t = j.at("terrain");
    i.terrain_kind = t.at("kind");
    i.terrain_msl_m = t.at("msl_height_m");
    i.dem_path = t.at("dem_path");
    i.dem_copy = t.at("dem_copy");
    i.dem_sha256 = t.at("dem_sha256");
    i.settings_json = j.at("settings").dump();
  } catch (const json::exception& e) {
    return common::InvalidArgument("'" + jpath.string() + "' is damaged: " + e.what());
  }
  return i;
}

// poses.csv: one row per frame, columns by name.
common::StatusOr<std::vector<FramePose>> ReadPoses(const std::string& dir, bool check_frames) {
  const fs::path cpath = fs::path(dir) / "poses.csv";
  std::ifstream in(cpath);
  if (!in) return common::NotFound("flight '" + dir + "' has no poses.csv");
  std::vector<FramePose> frames;
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = SplitCsvLine(line);
  std::map<std::string, int> at;
  for (size_t k = 0; k < header.size(); ++k) at[header[k]] = int(k);
  for (const auto& name : PoseColumns()) {
    if (!at.count(name)) {
      return common::InvalidArgument("'" + cpath.string() + "' has no column '" + name + "'");
    }
  }
  for (int lineno = 2; std::getline(in, line); ++lineno) {
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> cells = SplitCsvLine(line);
    if (cells.size() != header.size()) {
      return common::DataLoss("'" + cpath.string() + "' line " + std::to_string(lineno) + " has " +
                              std::to_string(cells.size()) + " cells, the header " +
                              std::to_string(header.size()));
    }
    FramePose p;
    char* end = nullptr;
    p.frame = std::strtoll(cells[at["frame"]].c_str(), &end, 10);
    p.image = cells[at["image"]];
    for (const auto& c : NumericColumns()) {
      const std::string& s = cells[at[c.name]];
      c.Of(p) = std::strtod(s.c_str(), &end);
      if (s.empty() || *end != '\0') {
        return common::DataLoss("'" + cpath.string() + "' line " + std::to_string(lineno) + ": " +
                                c.name + " '" + s + "' is not a number");
      }
    }
    if (check_frames && !fs::exists(fs::path(dir) / p.image)) {
      return common::DataLoss("flight '" + dir + "': frame file '" + p.image + "' is missing");
    }
    frames.push_back(std::move(p));
  }
  return frames;
}

}  // namespace

common::StatusOr<Flight> ReadFlight(const std::string& dir, bool check_frames) {
  Flight f;
  f.dir = dir;
  NAVMARK_ASSIGN_OR_RETURN(f.info, ReadFlightInfo(dir));
  NAVMARK_ASSIGN_OR_RETURN(f.frames, ReadPoses(dir, check_frames));
  return f;
}

}  // namespace navmark::flight
