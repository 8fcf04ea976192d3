#include "eval/report.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "common/atomic_file.h"
#include "common/number_text.h"

namespace navmark::eval {
namespace fs = std::filesystem;

namespace {

std::string F(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}
std::string Pct(double v) { return v < 0 ? "-" : F("%.1f %%", 100 * v); }
// "fixes/frames (rate)", or "-" when there are no such frames.
std::string Share(int fixes, int frames) {
  return frames ? std::to_string(fixes) + "/" + std::to_string(frames) + " (" +
                      F("%.0f %%", 100.0 * fixes / frames) + ")"
                : "-";
}
std::string M(const Summary& s) {
  return s.n ? F("%.2f", s.mean) + " / " + F("%.2f", s.median) + " / " + F("%.2f", s.p95) : "-";
}

// Fine tracking's tables (ch. V): errors, stage times, refusals, the runs' ratios.
std::string TrackingSection(const std::vector<RunMetrics>& runs) {
  std::string s;
  s += "## Fine tracking (ch. V)\n\n"
       "Errors are estimate minus truth in the local NED frame at the truth, in metres, as "
       "mean / median / p95 of the absolute value. \"Within 1σ\" is the fraction of fixes whose "
       "error lies inside the reported standard deviation on that axis (68 % if the covariance "
       "is honest; the seed's held 33 %, §5.5.4).\n\n"
       "Legs and turns: frames with the true roll under and over " +
       F("%.0f", kTurnRollDeg) +
       " degrees. Beyond 5σ: fixes whose error on some axis exceeds five reported standard "
       "deviations (confident and wrong).\n\n"
       "| run | fixes / frames | fix rate | legs / turns | north | east | down | horizontal | "
       "3-D RSS | inliers per fix (mean / median) | within 1σ N / E / D | beyond 5σ | "
       "time per frame p50 (ms) |\n"
       "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : runs) {
    if (!r.has_tracking) continue;
    const auto& t = r.tracking;
    s += "| " + r.label + " | " + std::to_string(t.fixes) + " / " + std::to_string(t.frames) +
         " | " + Pct(t.fix_rate) + " | " + Share(t.leg_fixes, t.leg_frames) + " / " +
         Share(t.turn_fixes, t.turn_frames) + " | " + M(t.abs_n) + " | " + M(t.abs_e) + " | " +
         M(t.abs_d) + " | " + M(t.horizontal) + " | " + M(t.rss) + " | " +
         (t.inliers.n ? F("%.0f", t.inliers.mean) + " / " + F("%.0f", t.inliers.median) : "-") +
         " | " + Pct(t.within_1sigma_n) + " / " + Pct(t.within_1sigma_e) + " / " +
         Pct(t.within_1sigma_d) + " | " + (t.fixes ? std::to_string(t.beyond_5sigma) : "-") +
         " | " + F("%.1f", t.total_ms.median) + " |\n";
  }
  s += "\nStage times, median ms per tried frame (extract / match / RANSAC / refine):\n\n";
  for (const auto& r : runs) {
    if (!r.has_tracking) continue;
    const auto& t = r.tracking;
    s += "- " + r.label + ": " + F("%.1f", t.extract_ms.median) + " / " +
         F("%.1f", t.match_ms.median) + " / " + F("%.1f", t.ransac_ms.median) + " / " +
         F("%.1f", t.refine_ms.median) + "\n";
  }
  s += "\nWhy frames were refused:\n\n";
  for (const auto& r : runs) {
    if (!r.has_tracking) continue;
    s += "- " + r.label + ":";
    if (r.tracking.refusals.empty()) s += " none";
    for (const auto& [why, n] : r.tracking.refusals)
      s += " " + why + " (" + std::to_string(n) + ");";
    s += "\n";
  }
  // Pairwise ratios of mean RSS, e.g. 3-DoF against 6-DoF, scale filter on against off.
  int tracked = 0;
  for (const auto& r : runs) tracked += r.has_tracking && r.tracking.rss.n;
  if (tracked >= 2) {
    s += "\nRatio of mean 3-D RSS error, row run over column run:\n\n|  |";
    for (const auto& c : runs) {
      if (c.has_tracking && c.tracking.rss.n) s += " " + c.label + " |";
    }
    s += "\n|---|";
    for (int i = 0; i < tracked; ++i) s += "---|";
    s += "\n";
    for (const auto& r : runs) {
      if (!(r.has_tracking && r.tracking.rss.n)) continue;
      s += "| " + r.label + " |";
      for (const auto& c : runs) {
        if (!(c.has_tracking && c.tracking.rss.n)) continue;
        s += " " + F("%.2f", r.tracking.rss.mean / std::max(c.tracking.rss.mean, 1e-12)) + " |";
      }
      s += "\n";
    }
  }
  s += "\n";
  return s;
}

// The wide-area search's table (ch. IV, Tables 2-4) and the navigator's events.
std::string SearchSection(const std::vector<RunMetrics>& runs) {
  std::string s;
  s += "## Wide-area search (ch. IV, Tables 2-4)\n\n"
       "A detection is correct when the posterior's peak cell holds the ground truly under "
       "the image centre (what the search estimates; in a bank it lies far from the "
       "aircraft's nadir). First correct peak: from the first frame to the first confident, "
       "correct peak. Time to first fix: to the first fine-tracking fix.\n\n"
       "| run | frames | correct detection | after the first correct peak | first correct peak "
       "(s) | time to first fix (s) | confident but wrong | likelihood ms (mean / median / p95) "
       "|\n"
       "|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : runs) {
    if (!r.has_search) continue;
    const auto& q = r.search;
    s += "| " + r.label + " | " + std::to_string(q.frames) + " | " + Pct(q.detection_rate) + " | " +
         Pct(q.detection_rate_after_fix) + " | " +
         (q.first_correct_peak_s < 0 ? std::string("never") : F("%.1f", q.first_correct_peak_s)) +
         " | " +
         (!r.has_tracking              ? std::string("-")
          : r.tracking.first_fix_s < 0 ? std::string("never")
                                       : F("%.1f", r.tracking.first_fix_s)) +
         " | " + std::to_string(q.confident_wrong) + " | " + M(q.likelihood_ms) + " |\n";
  }
  s += "\n";
  // The navigator's events (runs written with them): handovers, lost locks, re-acquisition.
  std::string events;
  for (const auto& r : runs) {
    const auto& q = r.search;
    if (!r.has_search || q.handovers + q.lost_locks == 0) continue;
    events += "- " + r.label + ": " + std::to_string(q.handovers) + " handover(s), " +
              std::to_string(q.wrong_handovers) + " of them at a wrong cell; " +
              std::to_string(q.lost_locks) + " lost lock(s)";
    if (q.lost_locks > 0) {
      events += q.reacquire_s_max >= 0
                    ? ", found again within " + F("%.1f", q.reacquire_s_max) + " s" +
                          (q.reacquired_all ? "" : " (the last one never)")
                    : ", never found again";
    }
    events += "\n";
  }
  if (!events.empty()) {
    s += "Handovers and lost locks (search.csv's event column; a lost lock restarts the search "
         "from the last fix carried by the INS):\n\n" +
         events + "\n";
  }
  return s;
}

// "a / b" of two figures, "-" where there is none (< 0).
std::string Pair(double a, double b) {
  return a >= 0 && b >= 0 ? F("%.2f", a) + " / " + F("%.2f", b) : std::string("-");
}

// The navigation solution's table (nav.csv).
std::string NavSection(const std::vector<RunMetrics>& runs) {
  std::string s;
  s += "## Navigation solution (nav.csv: the INS fused with the fixes)\n\n"
       "From the first fix used on. Horizontal error of the solution, then on the frames "
       "with a raw fix: the solution, the fixes themselves and the INS alone (m). NEES: the "
       "position's normalised estimation error squared (3 degrees of freedom: mean 3, 95 % "
       "of frames under 7.81 when the covariance is honest). Coasts: stretches of 5 or more "
       "frames without a fix used; at the worst one's end, the error in its sigmas and as a "
       "share of the INS alone's. Attitude: the INS's corrected by the solution's estimate of "
       "its error, the largest axis's error mean / p95 (deg) and the share of axes inside "
       "their sigma.\n\n"
       "| run | fixes used / refused / reset | horizontal mean / p95 | on fix frames: solution / "
       "fixes / INS | solution over fixes | legs; turns: solution / fixes | NEES mean / under "
       "7.81 | within 1σ N / E / D | coasts (longest s): worst σ, over INS | attitude: mean / "
       "p95, within 1σ |\n"
       "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : runs) {
    if (!r.has_nav || !r.nav.scored) continue;
    const NavMetrics& n = r.nav;
    s += "| " + r.label + " | " + std::to_string(n.used) + " / " + std::to_string(n.refused) +
         " / " + std::to_string(n.reset) + " | " + F("%.2f", n.horizontal_mean) + " / " +
         F("%.2f", n.horizontal_p95) + " | " +
         (n.with_fix ? F("%.2f", n.nav_on_fixes) + " / " + F("%.2f", n.fix_mean) + " / " +
                           F("%.0f", n.ins_mean)
                     : std::string("-")) +
         " | " + (n.with_fix && n.fix_mean > 0 ? F("%.2f", n.nav_on_fixes / n.fix_mean) : "-") +
         " | " + Pair(n.leg_nav_on_fixes, n.leg_fix_mean) + "; " +
         Pair(n.turn_nav_on_fixes, n.turn_fix_mean) + " | " + F("%.2f", n.nees_mean) + " / " +
         Pct(n.nees_within_95) + " | " + Pct(n.within_1sigma_n) + " / " + Pct(n.within_1sigma_e) +
         " / " + Pct(n.within_1sigma_d) + " | " +
         (n.coasts ? std::to_string(n.coasts) + " (" + F("%.0f", n.coast_longest_s) + "): " +
                         F("%.1f", n.coast_worst_sigmas) + ", " + Pct(n.coast_worst_over_ins)
                   : std::string("none")) +
         " | " +
         (n.att_error_mean_deg >= 0
              ? F("%.3f", n.att_error_mean_deg) + " / " + F("%.3f", n.att_error_p95_deg) + ", " +
                    Pct(n.att_within_1sigma)
              : std::string("-")) +
         " |\n";
  }
  s += "\n";
  return s;
}

}  // namespace

std::string MarkdownReport(const flight::Flight& flight, const std::vector<RunMetrics>& runs,
                           const std::vector<std::string>& figures) {
  std::string s = "# Evaluation of flight " + flight.info.name + "\n\n";
  const double dur =
      flight.frames.empty() ? 0 : flight.frames.back().time_s - flight.frames.front().time_s;
  s += "Flight folder `" + flight.dir + "`: " + std::to_string(flight.frames.size()) + " frames, " +
       F("%.0f", dur) + " s, camera " + std::to_string(flight.info.camera.width) + "x" +
       std::to_string(flight.info.camera.height) + " px (fx " + F("%.1f", flight.info.camera.fx) +
       "), terrain " + flight.info.terrain_kind +
       (flight.info.ortho_band_description.empty()
            ? std::string()
            : ", rendered from " + flight.info.ortho_band_description) +
       ".\n\n";
  bool any_tracking = false, any_search = false;
  for (const auto& r : runs) {
    any_tracking |= r.has_tracking;
    any_search |= r.has_search;
  }
  if (any_tracking) s += TrackingSection(runs);
  if (any_search) s += SearchSection(runs);
  const bool any_nav = std::any_of(runs.begin(), runs.end(),
                                   [](const RunMetrics& r) { return r.has_nav && r.nav.scored; });
  if (any_nav) s += NavSection(runs);
  if (!figures.empty()) {
    s += "## Figures\n\n";
    for (const auto& f : figures) {
      const std::string name = fs::path(f).filename().string();
      s += "![" + name + "](" + name + ")\n\n";
    }
  }
  s += "## Run settings\n\n";
  for (const auto& r : runs) s += "- " + r.label + ": `" + r.settings_json + "`\n";
  return s;
}

std::string MetricsCsv(const std::vector<RunMetrics>& runs) {
  std::string s =
      "run,frames,fixes,fix_rate,abs_n_mean_m,abs_e_mean_m,abs_d_mean_m,rss_mean_m,rss_median_m,"
      "rss_p95_m,horizontal_mean_m,inliers_mean,within_1sigma_n,within_1sigma_e,within_1sigma_d,"
      "track_ms_median,search_frames,detection_rate,detection_rate_after_fix,time_to_first_fix_s,"
      "confident_wrong,likelihood_ms_mean,likelihood_ms_median,leg_frames,leg_fixes,turn_frames,"
      "turn_fixes,beyond_5sigma,first_correct_peak_s,handovers,wrong_handovers,lost_locks,"
      "reacquire_s_max,nav_horizontal_mean_m,nav_on_fixes_m,nav_fix_mean_m,nav_ins_mean_m,"
      "nav_nees_mean,nav_within_1sigma_n,nav_within_1sigma_e,nav_fixes_used,nav_fixes_refused,"
      "nav_coasts,nav_coast_worst_sigmas,att_err_mean_deg,att_err_p95_deg,att_within_1sigma,"
      "nav_leg_on_fixes_m,nav_leg_fix_mean_m,nav_turn_on_fixes_m,nav_turn_fix_mean_m,"
      "nav_att_err_mean_deg,nav_att_err_p95_deg,nav_att_within_1sigma\n";
  auto x = [](double v) { return common::ExactText(v); };
  // A figure of no fix is no figure: empty, not 0.
  auto over = [&](const Summary& m, double v) { return m.n ? x(v) : std::string(); };
  for (const auto& r : runs) {
    std::string label = r.label;
    for (char& c : label) c = c == ',' ? ';' : c;
    const auto& t = r.tracking;
    const auto& q = r.search;
    s += label + ",";
    if (r.has_tracking) {
      s += std::to_string(t.frames) + "," + std::to_string(t.fixes) + "," + x(t.fix_rate) + "," +
           over(t.rss, t.abs_n.mean) + "," + over(t.rss, t.abs_e.mean) + "," +
           over(t.rss, t.abs_d.mean) + "," + over(t.rss, t.rss.mean) + "," +
           over(t.rss, t.rss.median) + "," + over(t.rss, t.rss.p95) + "," +
           over(t.rss, t.horizontal.mean) + "," + over(t.rss, t.inliers.mean) + "," +
           over(t.rss, t.within_1sigma_n) + "," + over(t.rss, t.within_1sigma_e) + "," +
           over(t.rss, t.within_1sigma_d) + "," + over(t.total_ms, t.total_ms.median) + ",";
    } else {
      s += ",,,,,,,,,,,,,,,";
    }
    if (r.has_search) {
      s += std::to_string(q.frames) + "," + x(q.detection_rate) + "," +
           x(q.detection_rate_after_fix) + "," +
           (r.has_tracking ? x(r.tracking.first_fix_s) : std::string()) + "," +
           std::to_string(q.confident_wrong) + "," + x(q.likelihood_ms.mean) + "," +
           x(q.likelihood_ms.median);
    } else {
      s += ",,,,,,";
    }
    if (r.has_tracking) {
      s += "," + std::to_string(t.leg_frames) + "," + std::to_string(t.leg_fixes) + "," +
           std::to_string(t.turn_frames) + "," + std::to_string(t.turn_fixes) + "," +
           (t.fixes ? std::to_string(t.beyond_5sigma) : std::string());
    } else {
      s += ",,,,,";
    }
    s += "," + (r.has_search ? x(q.first_correct_peak_s) : std::string());
    if (r.has_search) {
      s += "," + std::to_string(q.handovers) + "," + std::to_string(q.wrong_handovers) + "," +
           std::to_string(q.lost_locks) + "," +
           (q.lost_locks > 0 && q.reacquire_s_max >= 0 ? x(q.reacquire_s_max) : std::string());
    } else {
      s += ",,,,";
    }
    if (r.has_nav && r.nav.scored) {
      const NavMetrics& n = r.nav;
      s += "," + x(n.horizontal_mean) + "," + x(n.nav_on_fixes) + "," + x(n.fix_mean) + "," +
           x(n.ins_mean) + "," + x(n.nees_mean) + "," + x(n.within_1sigma_n) + "," +
           x(n.within_1sigma_e) + "," + std::to_string(n.used) + "," + std::to_string(n.refused) +
           "," + std::to_string(n.coasts) + "," +
           (n.coasts ? x(n.coast_worst_sigmas) : std::string());
    } else {
      s += ",,,,,,,,,,,";
    }
    if (r.has_tracking && t.fixes) {
      s += "," + x(t.attitude_error_deg.mean) + "," + x(t.attitude_error_deg.p95) + "," +
           (t.attitude_within_1sigma >= 0 ? x(t.attitude_within_1sigma) : std::string());
    } else {
      s += ",,,";
    }
    // The solution and the fixes on straight legs and in turns: empty where there is none.
    auto opt = [&](double v) { return v >= 0 ? x(v) : std::string(); };
    const bool nav = r.has_nav && r.nav.scored;
    for (double v :
         {r.nav.leg_nav_on_fixes, r.nav.leg_fix_mean, r.nav.turn_nav_on_fixes, r.nav.turn_fix_mean,
          r.nav.att_error_mean_deg, r.nav.att_error_p95_deg, r.nav.att_within_1sigma}) {
      s += "," + (nav ? opt(v) : std::string());
    }
    s += "\n";
  }
  return s;
}

common::Status WriteReport(const std::string& dir, const flight::Flight& flight,
                           const std::vector<RunMetrics>& runs,
                           const std::vector<std::string>& figures) {
  NAVMARK_RETURN_IF_ERROR(common::WriteFileAtomically(fs::path(dir) / "report.md",
                                                      MarkdownReport(flight, runs, figures)));
  return common::WriteFileAtomically(fs::path(dir) / "metrics.csv", MetricsCsv(runs));
}

}  // namespace navmark::eval
