// A flight folder's files (flight/flight_folder.h): the input is flight.json, a NUL, and
// poses.csv. Any bytes read as a flight or are refused with a message; a flight read back
// writes and reads again as the same flight (its values survive their own text form).
#include <cstddef>
#include <cstdint>
#include <filesystem>

#include "flight/flight_folder.h"
#include "fuzz/fuzz_support.h"

namespace {
using namespace navmark;

std::string Seed() {
  flight::FlightInfo info;
  info.name = "fuzz seed";
  info.camera = common::PinholeIntrinsics::FromFocalLength(16, 5.5, 1024, 768);
  info.camera.k1 = -0.03;
  info.mount = common::CameraMount::Downward(0.3);
  info.nominal_camera = info.camera;
  info.nominal_mount = info.mount;
  info.frame_rate_hz = 2;
  info.ortho_path = "/data/ortho.tif";
  info.ortho_sha256 = std::string(64, 'a');
  info.terrain_kind = "plane";
  info.terrain_msl_m = 480;
  std::vector<flight::FramePose> frames(3);
  for (int i = 0; i < 3; ++i) {
    auto& p = frames[size_t(i)];
    p.frame = i, p.time_s = 0.5 * i, p.image = "frames/00000" + std::to_string(i) + ".png";
    p.coverage = 1, p.lat_deg = 47.3 + 1e-4 * i, p.lon_deg = -97.6, p.height_m = 1480;
    p.yaw_deg = 90, p.agl_m = 1000, p.ins.lat_deg = p.lat_deg, p.ins.lon_deg = p.lon_deg;
    p.ins.height_m = p.height_m, p.ins.var_n_m2 = p.ins.var_e_m2 = p.ins.var_d_m2 = 25;
  }
  const std::string dir = fuzz::ScratchDir() + "/seed-flight";
  std::filesystem::create_directories(dir);
  fuzz::Check(flight::WriteFlightFiles(dir, info, frames).ok(), "cannot write the seed flight");
  return fuzz::ReadFileOrDie(dir + "/flight.json") + std::string(1, '\0') +
         fuzz::ReadFileOrDie(dir + "/poses.csv");
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  fuzz::WriteSeedsIfAsked({Seed()});
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string dir = [] {
    const std::string d = fuzz::ScratchDir() + "/flight";
    std::filesystem::create_directories(d);
    std::filesystem::create_directories(d + "/again");
    return d;
  }();
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  const size_t nul = in.find('\0');
  fuzz::WriteFileOrDie(dir + "/flight.json", in.substr(0, nul));
  fuzz::WriteFileOrDie(dir + "/poses.csv", nul == std::string_view::npos ? "" : in.substr(nul + 1));
  auto f = flight::ReadFlight(dir, /*check_frames=*/false);
  if (!f.ok()) {
    fuzz::Check(!f.status().message().empty(), "a refusal without a message");
    return 0;
  }
  // What was read writes and reads back as itself.
  if (!flight::WriteFlightFiles(dir + "/again", f->info, f->frames).ok()) return 0;
  auto again = flight::ReadFlight(dir + "/again", /*check_frames=*/false);
  fuzz::Check(again.ok(), "a flight read back does not read again once written");
  fuzz::Check(again->info == f->info && again->frames == f->frames,
              "a flight read, written and read again differs");
  return 0;
}
