// A flight folder round-trips: what is written is read back identical, bit for bit; a
// damaged folder is refused with the reason.
#include "flight/flight_folder.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "flight/camera_file.h"
#include "support/test_files.h"

namespace navmark::flight {
namespace {

FlightInfo SomeInfo() {
  FlightInfo i;
  i.name = "round trip";
  i.camera = common::PinholeIntrinsics::FromFocalLength(16, 5.5, 1024, 768);
  i.camera.k1 = -0.0312345678901234;
  i.mount = common::CameraMount::Downward(0.3);
  i.mount.lever_arm_body = {0.25, -0.1, 0.4};
  // The camera the aircraft believes it has differs from the one that rendered the frames.
  i.nominal_camera = i.camera;
  i.nominal_camera.fx /= 1.02;
  i.nominal_camera.cx -= 10;
  i.nominal_mount = common::CameraMount::Downward(0.28);
  i.frame_rate_hz = 2;
  i.ortho_path = "/data/naip 2014.tif";
  i.ortho_copy = "sources/naip 2014.tif";
  i.ortho_sha256 = std::string(64, 'a');
  i.ortho_band = 2;
  i.ortho_band_description = "band 2";
  i.terrain_kind = "plane";
  i.terrain_msl_m = 480.125;
  i.settings_json = R"({"ins":{"seed":7},"appearance":{"gain":1.1}})";
  return i;
}

std::vector<FramePose> SomeFrames(int n) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<FramePose> v;
  for (int k = 0; k < n; ++k) {
    FramePose p;
    p.frame = k;
    p.time_s = k * 0.5;
    p.image = "frames/" + std::to_string(k) + ".png";
    p.coverage = 0.9 + 0.1 * u(rng);
    p.lat_deg = 46.9 + u(rng) * 1e-3;
    p.lon_deg = -99.1 + u(rng) * 1e-3;
    p.height_m = 1500 + u(rng);
    p.roll_deg = u(rng) * 30;
    p.pitch_deg = u(rng);
    p.yaw_deg = u(rng) * 180;
    p.agl_m = 1020 + u(rng);
    p.ins.lat_deg = p.lat_deg + u(rng) * 1e-4;
    p.ins.lon_deg = p.lon_deg + 1.0 / 3.0 * 1e-4;
    p.ins.height_m = p.height_m + 3 * u(rng);
    p.ins.roll_deg = p.roll_deg + 0.1 * u(rng);
    p.ins.pitch_deg = p.pitch_deg + 0.1 * u(rng);
    p.ins.yaw_deg = p.yaw_deg + 0.1 * u(rng);
    p.ins.var_n_m2 = p.ins.var_e_m2 = 100 + k * 3.7;
    p.ins.var_d_m2 = 109;
    p.ins.sigma_roll_deg = p.ins.sigma_pitch_deg = p.ins.sigma_yaw_deg = 0.1;
    p.ins.dvar_n_m2 = p.ins.dvar_e_m2 = k ? 1e-3 * u(rng) * u(rng) : 0;
    p.ins.dvar_d_m2 = 1e-5;
    v.push_back(p);
  }
  return v;
}

TEST(FlightFolder, RoundTripsExactly) {
  testing::TempDir dir;
  const FlightInfo info = SomeInfo();
  const auto frames = SomeFrames(25);
  ASSERT_TRUE(WriteFlightFiles(dir.path(), info, frames).ok());
  auto f = ReadFlight(dir.path(), /*check_frames=*/false);
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  EXPECT_TRUE(f->info == info);
  ASSERT_EQ(f->frames.size(), frames.size());
  for (size_t i = 0; i < frames.size(); ++i) EXPECT_EQ(f->frames[i], frames[i]) << "frame " << i;
  // And a second write of what was read is byte-identical.
  testing::TempDir dir2;
  ASSERT_TRUE(WriteFlightFiles(dir2.path(), f->info, f->frames).ok());
  auto slurp = [](const std::string& p) {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_EQ(slurp(dir.Path("poses.csv")), slurp(dir2.Path("poses.csv")));
  EXPECT_EQ(slurp(dir.Path("flight.json")), slurp(dir2.Path("flight.json")));
  // No temporary files left behind.
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    EXPECT_EQ(e.path().extension(),
              e.path().extension() == ".tmp" ? ".never" : e.path().extension());
  }
}

// A flight.json from before nominal cameras: the aircraft believed the true camera. And camera
// files round-trip, and refuse what is not a camera.
TEST(FlightFolder, ReadsAFlightWithoutANominalCameraAndCameraFiles) {
  testing::TempDir dir;
  const FlightInfo info = SomeInfo();
  ASSERT_TRUE(WriteFlightFiles(dir.path(), info, SomeFrames(2)).ok());
  nlohmann::json j = nlohmann::json::parse(std::ifstream(dir.Path("flight.json")));
  j.erase("nominal_camera");
  j.erase("nominal_mount");
  std::ofstream(dir.Path("flight.json")) << j.dump(2);
  auto f = ReadFlight(dir.path(), /*check_frames=*/false);
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  EXPECT_EQ(f->info.nominal_camera.fx, info.camera.fx);
  EXPECT_EQ(f->info.nominal_camera.cx, info.camera.cx);
  EXPECT_EQ(f->info.nominal_mount.R_cam_body, info.mount.R_cam_body);

  CameraFile c;
  c.camera = info.nominal_camera;
  c.mount = info.mount;
  c.estimate_json = R"({"iterations":4})";
  ASSERT_TRUE(WriteCameraFile(dir.Path("camera.json"), c).ok());
  auto back = ReadCameraFile(dir.Path("camera.json"));
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->camera.fx, c.camera.fx);
  EXPECT_EQ(back->camera.k1, c.camera.k1);
  EXPECT_EQ(back->mount.R_cam_body, c.mount.R_cam_body);
  EXPECT_EQ(back->mount.lever_arm_body, c.mount.lever_arm_body);
  EXPECT_EQ(nlohmann::json::parse(back->estimate_json)["iterations"], 4);
  // A mount that is not a rotation, a flight.json passed as a camera file, a missing file.
  nlohmann::json bad = nlohmann::json::parse(std::ifstream(dir.Path("camera.json")));
  bad["mount"]["R_cam_body"][0][0] = 2.0;
  std::ofstream(dir.Path("bad.json")) << bad.dump();
  auto r = ReadCameraFile(dir.Path("bad.json"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("not a rotation"), std::string::npos) << r.status().message();
  r = ReadCameraFile(dir.Path("flight.json"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("not a NavMark camera file"), std::string::npos);
  r = ReadCameraFile(dir.Path("none.json"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("navmark calibrate"), std::string::npos);
}

// poses.csv saved with Windows line endings (CR LF) reads as the same flight.
TEST(FlightFolder, ReadsCrLfLineEndings) {
  testing::TempDir dir;
  const auto frames = SomeFrames(4);
  ASSERT_TRUE(WriteFlightFiles(dir.path(), SomeInfo(), frames).ok());
  std::string text;
  {
    std::ifstream in(dir.Path("poses.csv"));
    for (std::string line; std::getline(in, line);) text += line + "\r\n";
  }
  {
    std::ofstream out(dir.Path("poses.csv"), std::ios::binary | std::ios::trunc);
    out << text;
  }
  auto f = ReadFlight(dir.path(), /*check_frames=*/false);
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  ASSERT_EQ(f->frames.size(), frames.size());
  for (size_t i = 0; i < frames.size(); ++i) EXPECT_EQ(f->frames[i], frames[i]) << "frame " << i;
}

TEST(FlightFolder, RefusesDamage) {
  testing::TempDir dir;
  ASSERT_TRUE(WriteFlightFiles(dir.path(), SomeInfo(), SomeFrames(3)).ok());
  // Frames are checked by default: none were written.
  auto missing = ReadFlight(dir.path());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("frames/0.png"), std::string::npos);
  // A truncated row.
  {
    std::ofstream out(dir.Path("poses.csv"), std::ios::app);
    out << "3,frames/3.png,1.5,0.9\n";
  }
  auto torn = ReadFlight(dir.path(), false);
  ASSERT_FALSE(torn.ok());
  EXPECT_NE(torn.status().message().find("line 5"), std::string::npos);
  // A newer format.
  testing::TempDir dir3;
  FlightInfo future = SomeInfo();
  future.format_version = kFlightFormatVersion + 1;
  ASSERT_TRUE(WriteFlightFiles(dir3.path(), future, SomeFrames(1)).ok());
  auto newer = ReadFlight(dir3.path(), false);
  ASSERT_FALSE(newer.ok());
  EXPECT_NE(newer.status().message().find("upgrade"), std::string::npos);
  // Not a flight at all.
  testing::TempDir empty;
  EXPECT_EQ(ReadFlight(empty.path()).status().code(), common::StatusCode::kNotFound);
}

// Whole-number fields read as int: a number past int's range was converted with undefined
// behaviour (fuzz_flight_folder, "height": 7.6e126); it and a fraction are damage, 768.0 is
// 768.
TEST(FlightFolder, RefusesIntegerFieldsOutOfRange) {
  testing::TempDir dir;
  ASSERT_TRUE(WriteFlightFiles(dir.path(), SomeInfo(), SomeFrames(1)).ok());
  const nlohmann::json good = nlohmann::json::parse(std::ifstream(dir.Path("flight.json")));
  auto read_with = [&](const nlohmann::json::json_pointer& at, const nlohmann::json& value) {
    nlohmann::json j = good;
    j[at] = value;
    std::ofstream(dir.Path("flight.json")) << j.dump(2);
    return ReadFlight(dir.path(), /*check_frames=*/false);
  };
  const auto height = "/camera/height"_json_pointer;
  for (const nlohmann::json& bad : {nlohmann::json(7.6e126), nlohmann::json(-1e300),
                                    nlohmann::json(511.5), nlohmann::json(uint64_t{1} << 40),
                                    nlohmann::json(int64_t{-1} << 40), nlohmann::json("768")}) {
    auto r = read_with(height, bad);
    ASSERT_FALSE(r.ok()) << bad.dump();
    EXPECT_EQ(r.status().code(), common::StatusCode::kInvalidArgument) << bad.dump();
  }
  auto band = read_with("/orthoimage/band"_json_pointer, 1e20);
  ASSERT_FALSE(band.ok());
  EXPECT_NE(band.status().message().find("\"band\""), std::string::npos) << band.status().message();
  auto version = read_with("/format_version"_json_pointer, 1e10);
  EXPECT_FALSE(version.ok());
  auto whole = read_with(height, 768.0);
  ASSERT_TRUE(whole.ok()) << whole.status().ToString();
  EXPECT_EQ(whole->info.camera.height, 768);
}

}  // namespace
}  // namespace navmark::flight
