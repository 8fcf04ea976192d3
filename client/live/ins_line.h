// The INS's line format on the live link (docs/formats.md, "INS lines"): one sample per line,
// comma-separated, the INS solution with its covariance, as poses.csv's ins_ columns hold it:
//
//   ins,time_s,lat_deg,lon_deg,height_m,roll_deg,pitch_deg,yaw_deg,
//       var_n_m2,var_e_m2,var_d_m2,cov_ne_m2,sigma_roll_deg,sigma_pitch_deg,sigma_yaw_deg,
//       dvar_n_m2,dvar_e_m2,dvar_d_m2
//
// time_s is the INS clock (the frames' clock too); dvar_* the variance of the position change
// since the previous line (0 when unknown). One datagram or one text line per sample.
#pragma once

#include <string>
#include <string_view>

#include "client/navigator.h"
#include "common/status.h"

namespace navmark::client::live {

struct TimedIns {
  double time_s = 0;
  InsSample ins;
};

// INVALID_ARGUMENT naming the field that is missing, not a finite number, or out of range.
common::StatusOr<TimedIns> ParseInsLine(std::string_view line);
// The line for a sample (no newline), every number to full precision: Parse(Format(x)) == x.
std::string FormatInsLine(const TimedIns& sample);

}  // namespace navmark::client::live
