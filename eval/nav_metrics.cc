#include "eval/nav_metrics.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "common/geodesy.h"
#include "eval/metrics.h"

namespace navmark::eval {
namespace {

constexpr double kChi2_3_95 = 7.815;

common::Geodetic Truth(const flight::FramePose& p) {
  return {common::DegToRad(p.lat_deg), common::DegToRad(p.lon_deg), p.height_m};
}

double Mean(const std::vector<double>& v) {
  if (v.empty()) return -1;
  double s = 0;
  for (double x : v) s += x;
  return s / double(v.size());
}

// One row of the solution against the truth of its frame: its error (NED, m), sigmas and
// NEES, the INS alone's horizontal error, and the raw fix's when the frame has one.
NavPoint Score(const flight::NavRow& r, const flight::FramePose& p, const flight::FixRow* fix) {
  const common::LocalNed at(Truth(p));
  const Eigen::Vector3d e =
      at.ToNed({common::DegToRad(r.lat_deg), common::DegToRad(r.lon_deg), r.height_m});
  Eigen::Matrix3d P;
  P << r.var_n_m2, r.cov_ne_m2, 0, r.cov_ne_m2, r.var_e_m2, 0, 0, 0, r.var_d_m2;
  NavPoint q;
  q.time_s = r.time_s;
  q.n = e.x(), q.e = e.y(), q.d = e.z();
  q.sigma_n = std::sqrt(std::max(0.0, r.var_n_m2));
  q.sigma_e = std::sqrt(std::max(0.0, r.var_e_m2));
  q.sigma_d = std::sqrt(std::max(0.0, r.var_d_m2));
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(P);
  q.nees = ldlt.info() == Eigen::Success && P.determinant() > 0 ? e.dot(ldlt.solve(e)) : 1e9;
  q.ins_h =
      at.ToNed({common::DegToRad(p.ins.lat_deg), common::DegToRad(p.ins.lon_deg), p.ins.height_m})
          .head<2>()
          .norm();
  if (fix) {
    q.fix_h =
        at.ToNed({common::DegToRad(fix->lat_deg), common::DegToRad(fix->lon_deg), fix->height_m})
            .head<2>()
            .norm();
  }
  return q;
}

// The solution's attitude error per axis (deg: the INS's attitude minus the estimated INS
// error, minus the truth) and its sigma.
void AttitudeOf(const flight::NavRow& r, const flight::FramePose& p, double err[3],
                double sigma[3]) {
  err[0] = WrapDeg(p.ins.roll_deg - r.att_err_roll_deg - p.roll_deg);
  err[1] = WrapDeg(p.ins.pitch_deg - r.att_err_pitch_deg - p.pitch_deg);
  err[2] = WrapDeg(p.ins.yaw_deg - r.att_err_yaw_deg - p.yaw_deg);
  sigma[0] = r.sigma_att_roll_deg;
  sigma[1] = r.sigma_att_pitch_deg;
  sigma[2] = r.sigma_att_yaw_deg;
}

}  // namespace

common::StatusOr<NavMetrics> EvaluateNav(const flight::Flight& flight,
                                         const flight::RunOutput& run) {
  NavMetrics m;
  std::unordered_map<int64_t, const flight::FramePose*> truth;
  for (const auto& f : flight.frames) truth[f.frame] = &f;
  std::unordered_map<int64_t, const flight::FixRow*> fixes;
  for (const auto& f : run.fixes) {
    if (f.status == "fix") fixes[f.frame] = &f;
  }
  m.rows = int(run.nav.size());
  bool started = false;
  std::vector<double> hor, rss, on_fix, fix_h, ins_h, nees;
  std::vector<double> leg_on_fix, leg_fix_h, turn_on_fix, turn_fix_h;
  int in_n = 0, in_e = 0, in_d = 0, within95 = 0;
  std::vector<double> att;
  int att_in = 0, att_axes = 0;
  // The current stretch without a fix used.
  int gap = 0;
  double gap_start = 0;
  auto close_gap = [&](const NavPoint& end) {
    if (gap < 5) return;
    ++m.coasts;
    const double sig = std::max({std::abs(end.n) / std::max(end.sigma_n, 1e-9),
                                 std::abs(end.e) / std::max(end.sigma_e, 1e-9)});
    m.coast_worst_sigmas = std::max(m.coast_worst_sigmas, sig);
    m.coast_worst_over_ins =
        std::max(m.coast_worst_over_ins, std::hypot(end.n, end.e) / std::max(end.ins_h, 1e-9));
    m.coast_longest_s = std::max(m.coast_longest_s, end.time_s - gap_start);
  };
  NavPoint last;
  for (const flight::NavRow& r : run.nav) {
    auto it = truth.find(r.frame);
    if (it == truth.end()) {
      return common::InvalidArgument("nav.csv of run '" + run.dir + "' has frame " +
                                     std::to_string(r.frame) + ", which flight '" + flight.dir +
                                     "' does not: is it a run over another flight?");
    }
    m.used += r.fix == "used";
    m.refused += r.fix == "refused";
    m.reset += r.fix == "reset";
    m.skipped += r.reason.rfind("INS sample skipped", 0) == 0;
    const bool fix_used = r.fix == "used" || r.fix == "reset";
    if (fix_used) started = true;
    if (!started) continue;
    const auto f = fixes.find(r.frame);
    const NavPoint q = Score(r, *it->second, f != fixes.end() ? f->second : nullptr);
    const Eigen::Vector3d e(q.n, q.e, q.d);
    if (f != fixes.end()) {
      on_fix.push_back(e.head<2>().norm());
      fix_h.push_back(q.fix_h);
      ins_h.push_back(q.ins_h);
      const bool turn = std::abs(it->second->roll_deg) >= kTurnRollDeg;
      (turn ? turn_on_fix : leg_on_fix).push_back(e.head<2>().norm());
      (turn ? turn_fix_h : leg_fix_h).push_back(q.fix_h);
    }
    hor.push_back(e.head<2>().norm());
    rss.push_back(e.norm());
    nees.push_back(q.nees);
    within95 += q.nees <= kChi2_3_95;
    in_n += std::abs(q.n) <= q.sigma_n;
    in_e += std::abs(q.e) <= q.sigma_e;
    in_d += std::abs(q.d) <= q.sigma_d;
    double ae[3], as[3];
    AttitudeOf(r, *it->second, ae, as);
    if (as[0] > 0 || as[1] > 0 || as[2] > 0) {
      att.push_back(std::max({std::abs(ae[0]), std::abs(ae[1]), std::abs(ae[2])}));
      for (int k = 0; k < 3; ++k) {
        if (!(as[k] > 0)) continue;
        ++att_axes;
        att_in += std::abs(ae[k]) <= as[k];
      }
    }
    if (fix_used) {
      close_gap(last);
      gap = 0;
    } else {
      if (gap == 0) gap_start = last.time_s;
      ++gap;
    }
    last = q;
    m.points.push_back(q);
  }
  close_gap(last);
  m.scored = int(m.points.size());
  if (m.scored == 0) return m;
  m.horizontal_mean = Mean(hor);
  m.rss_mean = Mean(rss);
  std::sort(hor.begin(), hor.end());
  m.horizontal_p95 = hor[std::min(hor.size() - 1, size_t(0.95 * double(hor.size())))];
  m.with_fix = int(on_fix.size());
  m.nav_on_fixes = Mean(on_fix);
  m.fix_mean = Mean(fix_h);
  m.ins_mean = Mean(ins_h);
  if (!leg_on_fix.empty()) m.leg_nav_on_fixes = Mean(leg_on_fix), m.leg_fix_mean = Mean(leg_fix_h);
  if (!turn_on_fix.empty()) {
    m.turn_nav_on_fixes = Mean(turn_on_fix), m.turn_fix_mean = Mean(turn_fix_h);
  }
  m.nees_mean = Mean(nees);
  m.nees_within_95 = double(within95) / m.scored;
  m.within_1sigma_n = double(in_n) / m.scored;
  m.within_1sigma_e = double(in_e) / m.scored;
  m.within_1sigma_d = double(in_d) / m.scored;
  if (!att.empty()) {
    m.att_error_mean_deg = Mean(att);
    std::sort(att.begin(), att.end());
    m.att_error_p95_deg = att[std::min(att.size() - 1, size_t(0.95 * double(att.size())))];
    m.att_within_1sigma = double(att_in) / att_axes;
  }
  return m;
}

}  // namespace navmark::eval
