#include "client/live/ins_line.h"

#include <cmath>
#include <cstdlib>
#include <vector>

#include "common/number_text.h"

namespace navmark::client::live {
namespace {

constexpr const char* kFields[] = {
    "time_s",          "lat_deg",       "lon_deg",   "height_m",  "roll_deg",  "pitch_deg",
    "yaw_deg",         "var_n_m2",      "var_e_m2",  "var_d_m2",  "cov_ne_m2", "sigma_roll_deg",
    "sigma_pitch_deg", "sigma_yaw_deg", "dvar_n_m2", "dvar_e_m2", "dvar_d_m2"};
constexpr int kCount = sizeof kFields / sizeof kFields[0];

std::vector<double*> Slots(TimedIns& t) {
  InsSample& s = t.ins;
  return {&t.time_s,    &s.lat_deg,        &s.lon_deg,         &s.height_m,      &s.roll_deg,
          &s.pitch_deg, &s.yaw_deg,        &s.var_n_m2,        &s.var_e_m2,      &s.var_d_m2,
          &s.cov_ne_m2, &s.sigma_roll_deg, &s.sigma_pitch_deg, &s.sigma_yaw_deg, &s.dvar_n_m2,
          &s.dvar_e_m2, &s.dvar_d_m2};
}

}  // namespace

common::StatusOr<TimedIns> ParseInsLine(std::string_view line) {
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.remove_suffix(1);
  auto bad = [&](const std::string& why) {
    const std::string shown(line.substr(0, 80));
    return common::InvalidArgument("INS line '" + shown + (line.size() > 80 ? "...'" : "'") + ": " +
                                   why + " (expected ins,time_s,lat_deg,... : docs/formats.md)");
  };
  std::vector<std::string_view> parts;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    parts.push_back(
        line.substr(start, comma == std::string_view::npos ? line.npos : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  if (parts.empty() || parts[0] != "ins") return bad("does not start with \"ins,\"");
  if (int(parts.size()) != kCount + 1) {
    return bad("has " + std::to_string(parts.size() - 1) + " numbers, not " +
               std::to_string(kCount));
  }
  TimedIns t;
  const auto slots = Slots(t);
  for (int i = 0; i < kCount; ++i) {
    const std::string text(parts[i + 1]);
    char* end = nullptr;
    const double v = text.empty() ? NAN : std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v)) {
      return bad(std::string(kFields[i]) + " '" + text + "' is not a finite number");
    }
    *slots[i] = v;
  }
  const InsSample& s = t.ins;
  if (std::abs(s.lat_deg) > 90 || std::abs(s.lon_deg) > 180) {
    return bad("the position is not a latitude and longitude in degrees");
  }
  for (int i = 7; i < kCount; ++i) {
    if (i != 10 && *slots[i] < 0) return bad(std::string(kFields[i]) + " is negative");
  }
  if (s.cov_ne_m2 * s.cov_ne_m2 > s.var_n_m2 * s.var_e_m2 * (1 + 1e-9)) {
    return bad("cov_ne_m2 exceeds what var_n_m2 and var_e_m2 allow (not a covariance)");
  }
  return t;
}

std::string FormatInsLine(const TimedIns& sample) {
  TimedIns t = sample;
  std::string line = "ins";
  for (double* v : Slots(t)) line += "," + common::ExactText(*v);
  return line;
}

}  // namespace navmark::client::live
