#include "cli/run_rows.h"

#include <algorithm>
#include <cmath>

#include "common/degree_fields.h"
#include "common/geodesy.h"

namespace navmark::cli {

flight::SearchRow SearchRowOf(int64_t frame, double time_s, const client::FrameOutcome& o,
                              const client::search::SearchGrid& grid) {
  const client::search::SearchStep& st = o.search;
  const auto b = grid.Bounds(st.peak);
  flight::SearchRow sr;
  sr.frame = frame;
  sr.time_s = time_s;
  sr.peak_min_lat_deg = b.min_lat;
  sr.peak_max_lat_deg = b.max_lat;
  sr.peak_min_lon_deg = b.min_lon;
  sr.peak_max_lon_deg = b.max_lon;
  sr.peak_mass = st.peak_mass;
  sr.confident = st.confident;
  sr.likelihood_ms = st.likelihood_ms;
  sr.event = o.event.empty() ? (o.tracked ? "tracking" : "searching") : o.event;
  if (o.handover && o.event.empty()) sr.event = "handover";
  sr.check_ms = st.check_ms;
  sr.check_inliers = st.check_inliers;
  return sr;
}

flight::NavRow NavRowOf(int64_t frame, double time_s, const client::NavOutcome& n) {
  flight::NavRow r;
  r.frame = frame;
  r.time_s = time_s;
  common::SetPositionDeg(n.position, &r);
  common::SetNedCovariance(n.cov_ned, &r);
  r.vel_err_n_mps = n.velocity_error.x();
  r.vel_err_e_mps = n.velocity_error.y();
  r.sigma_vel_n_mps = n.velocity_sigma.x();
  r.sigma_vel_e_mps = n.velocity_sigma.y();
  r.att_err_roll_deg = common::RadToDeg(n.attitude_error.x());
  r.att_err_pitch_deg = common::RadToDeg(n.attitude_error.y());
  r.att_err_yaw_deg = common::RadToDeg(n.attitude_error.z());
  r.sigma_att_roll_deg = common::RadToDeg(n.attitude_sigma.x());
  r.sigma_att_pitch_deg = common::RadToDeg(n.attitude_sigma.y());
  r.sigma_att_yaw_deg = common::RadToDeg(n.attitude_sigma.z());
  r.map_err_n_m = n.map_error.x();
  r.map_err_e_m = n.map_error.y();
  r.sigma_map_n_m = n.map_sigma.x();
  r.sigma_map_e_m = n.map_sigma.y();
  r.map_off_p = n.map_off_probability;
  r.fix = n.fix;
  r.fix_d2 = n.fix_d2;
  r.reason = n.ins_note.empty() ? n.fix_reason : "INS sample skipped: " + n.ins_note;
  return r;
}

flight::FixRow FixRowOf(int64_t frame, double time_s, const client::FrameOutcome& o,
                        const std::string& mode) {
  flight::FixRow row;
  row.frame = frame;
  row.time_s = time_s;
  row.status = o.fix() ? "fix" : "refused";
  row.reason = o.fix() ? "" : o.reason();
  row.mode = mode;
  if (!o.tracked) return row;
  const client::track::LocateResult& r = o.locate;
  const client::track::TrackResult& t = r.track;
  if (t.fix) {
    common::SetPositionDeg(t.body, &row);
    common::SetAttitudeDeg(t.attitude, &row);
    row.sigma_roll_deg = common::RadToDeg(t.attitude_sigma.x());
    row.sigma_pitch_deg = common::RadToDeg(t.attitude_sigma.y());
    row.sigma_yaw_deg = common::RadToDeg(t.attitude_sigma.z());
    row.var_n_m2 = t.cov_ned(0, 0);
    row.var_e_m2 = t.cov_ned(1, 1);
    row.var_d_m2 = t.cov_ned(2, 2);
    row.rms_px = t.rms_px;
    row.noise_scale = t.noise_scale;
    row.map_sigma_m = std::sqrt(std::max(0.0, t.map_var_m2));
  }
  row.passes = t.rematched ? 2 : 1;
  row.inliers = t.inliers;
  row.candidates = t.candidates;
  row.extract_ms = r.extract_ms;
  row.match_ms = t.match_ms + r.load_ms;
  row.ransac_ms = t.ransac_ms;
  row.refine_ms = t.refine_ms;
  return row;
}

}  // namespace navmark::cli
