#include "eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "common/attitude.h"
#include "common/camera_pose.h"
#include "common/geodesy.h"

namespace navmark::eval {

Summary Summarise(std::vector<double> v) {
  Summary s;
  s.n = int(v.size());
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / v.size();
  auto q = [&](double p) {
    // Linear interpolation between order statistics (type 7, as numpy's default).
    const double h = (v.size() - 1) * p;
    const size_t lo = size_t(std::floor(h)), hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (h - lo) * (v[hi] - v[lo]);
  };
  s.median = q(0.5);
  s.p95 = q(0.95);
  s.max = v.back();
  return s;
}

double WrapDeg(double d) { return common::RadToDeg(common::WrapPi(common::DegToRad(d))); }

namespace {

// The true pose of each frame of the flight, by frame number.
class Truth {
 public:
  Truth(const flight::Flight& flight, const flight::RunOutput& run) : flight_(flight), run_(run) {
    for (const auto& f : flight.frames) by_frame_[f.frame] = &f;
  }
  common::StatusOr<const flight::FramePose*> Of(int64_t frame) const {
    auto it = by_frame_.find(frame);
    if (it == by_frame_.end()) {
      return common::InvalidArgument("run '" + run_.dir + "' has frame " + std::to_string(frame) +
                                     ", which flight '" + flight_.dir +
                                     "' does not: is it a run over another flight?");
    }
    return it->second;
  }

 private:
  const flight::Flight& flight_;
  const flight::RunOutput& run_;
  std::unordered_map<int64_t, const flight::FramePose*> by_frame_;
};

// Fine tracking: fixes against the truth (N/E/D, 3-D RSS, covariance consistency), refusals
// by reason, stage times.
common::Status EvaluateTracking(const flight::Flight& flight, const flight::RunOutput& run,
                                const Truth& truth, TrackingMetrics& t) {
  t.frames = int(flight.frames.size());
  t.tried = int(run.fixes.size());
  for (const auto& f : flight.frames) {
    (std::abs(f.roll_deg) >= kTurnRollDeg ? t.turn_frames : t.leg_frames) += 1;
  }
  std::vector<double> an, ae, ad, rss, hor, inl, total, ex, ma, ra, re, att;
  int in_n = 0, in_e = 0, in_d = 0, att_in = 0, att_axes = 0;
  for (const flight::FixRow& f : run.fixes) {
    NAVMARK_ASSIGN_OR_RETURN(const flight::FramePose* p, truth.Of(f.frame));
    total.push_back(f.extract_ms + f.match_ms + f.ransac_ms + f.refine_ms);
    ex.push_back(f.extract_ms);
    ma.push_back(f.match_ms);
    ra.push_back(f.ransac_ms);
    re.push_back(f.refine_ms);
    if (f.status != "fix") {
      ++t.refusals[f.reason.empty() ? "(no reason given)" : f.reason];
      continue;
    }
    ++t.fixes;
    if (t.first_fix_s < 0) t.first_fix_s = p->time_s - flight.frames.front().time_s;
    (std::abs(p->roll_deg) >= kTurnRollDeg ? t.turn_fixes : t.leg_fixes) += 1;
    const common::Geodetic g{common::DegToRad(p->lat_deg), common::DegToRad(p->lon_deg),
                             p->height_m};
    const common::LocalNed ned(g);
    const Eigen::Vector3d d =
        ned.ToNed({common::DegToRad(f.lat_deg), common::DegToRad(f.lon_deg), f.height_m});
    FixError e;
    e.frame = f.frame;
    e.time_s = p->time_s;
    e.lat_deg = p->lat_deg;
    e.lon_deg = p->lon_deg;
    e.n = d.x();
    e.e = d.y();
    e.d = d.z();
    e.rss = d.norm();
    e.sigma_n = std::sqrt(std::max(0.0, f.var_n_m2));
    e.sigma_e = std::sqrt(std::max(0.0, f.var_e_m2));
    e.sigma_d = std::sqrt(std::max(0.0, f.var_d_m2));
    e.inliers = f.inliers;
    an.push_back(std::abs(e.n));
    ae.push_back(std::abs(e.e));
    ad.push_back(std::abs(e.d));
    rss.push_back(e.rss);
    hor.push_back(std::hypot(e.n, e.e));
    inl.push_back(double(f.inliers));
    in_n += std::abs(e.n) <= e.sigma_n;
    in_e += std::abs(e.e) <= e.sigma_e;
    in_d += std::abs(e.d) <= e.sigma_d;
    const double att_err[] = {WrapDeg(f.roll_deg - p->roll_deg),
                              WrapDeg(f.pitch_deg - p->pitch_deg), WrapDeg(f.yaw_deg - p->yaw_deg)};
    const double att_sigma[] = {f.sigma_roll_deg, f.sigma_pitch_deg, f.sigma_yaw_deg};
    double worst = 0;
    for (int k = 0; k < 3; ++k) {
      worst = std::max(worst, std::abs(att_err[k]));
      if (att_sigma[k] > 0) {
        ++att_axes;
        att_in += std::abs(att_err[k]) <= att_sigma[k];
      }
    }
    att.push_back(worst);
    t.beyond_5sigma += std::abs(e.n) > 5 * e.sigma_n || std::abs(e.e) > 5 * e.sigma_e ||
                       std::abs(e.d) > 5 * e.sigma_d;
    t.errors.push_back(e);
  }
  t.fix_rate = t.frames ? double(t.fixes) / t.frames : 0;
  t.abs_n = Summarise(an);
  t.abs_e = Summarise(ae);
  t.abs_d = Summarise(ad);
  t.rss = Summarise(rss);
  t.horizontal = Summarise(hor);
  t.inliers = Summarise(inl);
  t.total_ms = Summarise(total);
  t.extract_ms = Summarise(ex);
  t.match_ms = Summarise(ma);
  t.ransac_ms = Summarise(ra);
  t.refine_ms = Summarise(re);
  t.attitude_error_deg = Summarise(att);
  if (att_axes) t.attitude_within_1sigma = double(att_in) / att_axes;
  if (t.fixes) {
    t.within_1sigma_n = double(in_n) / t.fixes;
    t.within_1sigma_e = double(in_e) / t.fixes;
    t.within_1sigma_d = double(in_d) / t.fixes;
  }
  return common::OkStatus();
}

// The ground truly under the image centre of a frame (degrees): where the search's peak
// should be. The frame's true attitude and height above the ground place it.
Eigen::Vector2d GroundUnderImageCentre(const flight::Flight& flight, const flight::FramePose& p) {
  const common::Geodetic body{common::DegToRad(p.lat_deg), common::DegToRad(p.lon_deg), p.height_m};
  const common::Attitude att{common::DegToRad(p.roll_deg), common::DegToRad(p.pitch_deg),
                             common::DegToRad(p.yaw_deg)};
  const common::PinholeIntrinsics& k = flight.info.camera;
  const common::CameraPose cam = common::CameraPoseFromBody(body, att, flight.info.mount);
  const Eigen::Vector3d d = common::EcefToNedAt(body) * cam.R_cam_ecef *
                            k.Ray({(k.width - 1) / 2.0, (k.height - 1) / 2.0});
  Eigen::Vector2d ne = Eigen::Vector2d::Zero();
  if (d.z() > 1e-3 && p.agl_m > 0) ne = d.head<2>() * (p.agl_m / d.z());
  const common::Geodetic g = common::LocalNed(body).FromNed({ne.x(), ne.y(), 0});
  return {common::RadToDeg(g.lat), common::RadToDeg(g.lon)};
}

// Wide-area search: correct detection (the ground under the image centre inside the peak
// cell), before and after the first confident correct peak, time to it, confident wrong
// peaks, likelihood time.
common::Status EvaluateSearch(const flight::Flight& flight, const flight::RunOutput& run,
                              const Truth& truth, SearchMetrics& s) {
  s.frames = int(run.search.size());
  std::vector<double> lik;
  double t0 = flight.frames.empty() ? 0 : flight.frames.front().time_s;
  int after = 0, after_correct = 0;
  double lost_at = -1;
  for (const flight::SearchRow& r : run.search) {
    NAVMARK_ASSIGN_OR_RETURN(const flight::FramePose* p, truth.Of(r.frame));
    const Eigen::Vector2d c = GroundUnderImageCentre(flight, *p);
    const bool ok = c.x() >= r.peak_min_lat_deg && c.x() <= r.peak_max_lat_deg &&
                    c.y() >= r.peak_min_lon_deg && c.y() <= r.peak_max_lon_deg;
    s.correct_by_row.push_back(ok);
    s.correct += ok;
    lik.push_back(r.likelihood_ms);
    if (r.confident && !ok) ++s.confident_wrong;
    if (r.event == "lost") {
      ++s.lost_locks;
      if (lost_at < 0) lost_at = r.time_s;
    }
    if (r.event == "handover") {
      ++s.handovers;
      s.wrong_handovers += !ok;
      if (lost_at >= 0) s.reacquire_s_max = std::max(s.reacquire_s_max, r.time_s - lost_at);
      lost_at = -1;
    }
    if (s.first_correct_peak_s < 0 && r.confident && ok) s.first_correct_peak_s = p->time_s - t0;
    if (s.first_correct_peak_s >= 0) {
      ++after;
      after_correct += ok;
    }
  }
  s.reacquired_all = lost_at < 0;
  s.detection_rate = s.frames ? double(s.correct) / s.frames : 0;
  if (after) s.detection_rate_after_fix = double(after_correct) / after;
  s.likelihood_ms = Summarise(lik);
  return common::OkStatus();
}

}  // namespace

common::StatusOr<RunMetrics> Evaluate(const flight::Flight& flight, const flight::RunOutput& run) {
  RunMetrics m;
  m.label = run.label;
  m.settings_json = run.settings_json;
  const Truth truth(flight, run);
  if (run.has_fixes) {
    m.has_tracking = true;
    NAVMARK_RETURN_IF_ERROR(EvaluateTracking(flight, run, truth, m.tracking));
  }
  if (run.has_search) {
    m.has_search = true;
    NAVMARK_RETURN_IF_ERROR(EvaluateSearch(flight, run, truth, m.search));
  }
  if (run.has_nav) {
    m.has_nav = true;
    NAVMARK_ASSIGN_OR_RETURN(m.nav, EvaluateNav(flight, run));
  }
  return m;
}

}  // namespace navmark::eval
