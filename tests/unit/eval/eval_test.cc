// The evaluation computes the dissertation's metrics from a flight and its runs: errors in
// NED against the truth, fix rates, 1-sigma consistency, detection rate and time to first
// fix; run folders round-trip; figures are drawn from the data.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "common/geodesy.h"
#include "common/number_text.h"
#include "eval/figures.h"
#include "eval/metrics.h"
#include "eval/report.h"
#include "flight/run_folder.h"
#include "support/test_files.h"

namespace navmark::eval {
namespace {

using common::DegToRad;
using common::RadToDeg;

flight::Flight MakeFlight(int n) {
  flight::Flight f;
  f.dir = "flight";
  f.info.name = "synthetic";
  f.info.camera = common::PinholeIntrinsics::FromFocalLength(16, 5, 1024, 768);
  for (int k = 0; k < n; ++k) {
    flight::FramePose p;
    p.frame = k;
    p.time_s = 10 + 0.5 * k;  // the flight's clock need not start at 0
    p.lat_deg = 46.9 + 0.0003 * k;
    p.lon_deg = -99.1 + 0.0001 * k;
    p.height_m = 1500;
    p.ins.lat_deg = p.lat_deg + 0.001;
    p.ins.lon_deg = p.lon_deg;
    f.frames.push_back(p);
  }
  return f;
}

// A fix displaced by (n, e, d) metres from the truth of frame p.
flight::FixRow FixAt(const flight::FramePose& p, double n, double e, double d, double sigma) {
  const common::LocalNed ned({DegToRad(p.lat_deg), DegToRad(p.lon_deg), p.height_m});
  const common::Geodetic g = ned.FromNed({n, e, d});
  flight::FixRow f;
  f.frame = p.frame;
  f.time_s = p.time_s;
  f.status = "fix";
  f.mode = "3dof";
  f.lat_deg = RadToDeg(g.lat);
  f.lon_deg = RadToDeg(g.lon);
  f.height_m = g.height;
  f.var_n_m2 = f.var_e_m2 = f.var_d_m2 = sigma * sigma;
  f.inliers = 40;
  f.candidates = 100;
  f.match_ms = 10;
  return f;
}

// A row of the solution at `at`'s position, sigma 2 m per axis, its frame's fix used.
flight::NavRow UsedNavRow(const flight::FixRow& at) {
  flight::NavRow n;
  n.frame = at.frame;
  n.time_s = at.time_s;
  n.lat_deg = at.lat_deg, n.lon_deg = at.lon_deg, n.height_m = at.height_m;
  n.var_n_m2 = n.var_e_m2 = n.var_d_m2 = 4;
  n.fix = "used";
  return n;
}

// The search's row of frame p: its peak cell `half` degrees each way around (lat + north_off,
// lon).
flight::SearchRow PeakAround(const flight::FramePose& p, double half, double north_off = 0) {
  flight::SearchRow r;
  r.frame = p.frame;
  r.time_s = p.time_s;
  r.peak_min_lat_deg = p.lat_deg - half + north_off;
  r.peak_max_lat_deg = p.lat_deg + half + north_off;
  r.peak_min_lon_deg = p.lon_deg - half;
  r.peak_max_lon_deg = p.lon_deg + half;
  return r;
}

flight::FixRow Refused(int64_t frame) {
  flight::FixRow r;
  r.frame = frame;
  r.status = "refused";
  r.reason = "too few matches";
  return r;
}

TEST(Eval, TrackingErrorsAreMeasuredInNedAgainstTheTruth) {
  const flight::Flight flight = MakeFlight(100);
  flight::RunOutput run;
  run.dir = "run";
  run.label = "constant offset";
  run.has_fixes = true;
  for (int k = 0; k < 100; ++k) {
    if (k % 4 == 3) {
      flight::FixRow r;
      r.frame = k;
      r.status = "refused";
      r.reason = "too few inliers";
      run.fixes.push_back(r);
      continue;
    }
    run.fixes.push_back(FixAt(flight.frames[k], 3, -4, 12, 1));
  }
  auto m = Evaluate(flight, run);
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  const TrackingMetrics& t = m->tracking;
  EXPECT_EQ(t.fixes, 75);
  EXPECT_DOUBLE_EQ(t.fix_rate, 0.75);
  EXPECT_NEAR(t.abs_n.mean, 3, 1e-6);
  EXPECT_NEAR(t.abs_e.mean, 4, 1e-6);
  EXPECT_NEAR(t.abs_d.mean, 12, 1e-6);
  EXPECT_NEAR(t.horizontal.median, 5, 1e-6);
  EXPECT_NEAR(t.rss.p95, 13, 1e-6);
  EXPECT_EQ(t.refusals.at("too few inliers"), 25);
  EXPECT_DOUBLE_EQ(t.within_1sigma_n, 0);  // 3 m off with sigma 1 m
  EXPECT_NEAR(t.inliers.mean, 40, 1e-12);
  // A frame the flight does not have is an error, not a silent skip.
  run.fixes.push_back(FixAt(flight.frames[0], 0, 0, 0, 1));
  run.fixes.back().frame = 5000;
  EXPECT_FALSE(Evaluate(flight, run).ok());
}

TEST(Eval, HonestCovarianceHoldsSixtyEightPercent) {
  const flight::Flight flight = MakeFlight(3000);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0, 1);
  flight::RunOutput honest, optimistic;
  honest.has_fixes = optimistic.has_fixes = true;
  for (const auto& p : flight.frames) {
    const double s = 2 + (p.frame % 7);  // per-fix sigmas differ
    const double n = s * g(rng), e = s * g(rng), d = 2 * s * g(rng);
    honest.fixes.push_back(FixAt(p, n, e, d, s));
    honest.fixes.back().var_d_m2 = 4 * s * s;
    optimistic.fixes.push_back(FixAt(p, n, e, d, s / 3));
  }
  auto h = Evaluate(flight, honest);
  auto o = Evaluate(flight, optimistic);
  ASSERT_TRUE(h.ok() && o.ok());
  EXPECT_NEAR(h->tracking.within_1sigma_n, 0.683, 0.03);
  EXPECT_NEAR(h->tracking.within_1sigma_e, 0.683, 0.03);
  EXPECT_NEAR(h->tracking.within_1sigma_d, 0.683, 0.03);
  EXPECT_NEAR(o->tracking.within_1sigma_n, 0.261, 0.03);  // P(|z| < 1/3)
}

TEST(Eval, SearchDetectionAndTimeToFirstFix) {
  const flight::Flight flight = MakeFlight(40);
  flight::RunOutput run;
  run.has_search = true;
  for (const auto& p : flight.frames) {
    // Correct from frame 20 on; wrong before. Confident from frame 15 (5 false handovers).
    flight::SearchRow r = PeakAround(p, 0.001, p.frame < 20 ? 0.01 : 0);
    r.confident = p.frame >= 15;
    r.likelihood_ms = p.frame;
    run.search.push_back(r);
  }
  auto m = Evaluate(flight, run);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->search.correct, 20);
  EXPECT_DOUBLE_EQ(m->search.detection_rate, 0.5);
  EXPECT_DOUBLE_EQ(m->search.first_correct_peak_s, 10.0);  // frame 20, 0.5 s apart
  EXPECT_DOUBLE_EQ(m->search.detection_rate_after_fix, 1.0);
  EXPECT_EQ(m->search.confident_wrong, 5);
  EXPECT_DOUBLE_EQ(m->search.likelihood_ms.median, 19.5);
}

// The navigator's events: a handover at frame 3 (at the right cell), a wrong one at 8, tracking
// lost at frame 12 and found again at frame 18 (0.5 s apart: 3 s), lost again at 30 for good.
TEST(Eval, HandoversLostLocksAndReacquisition) {
  const flight::Flight flight = MakeFlight(40);
  flight::RunOutput run;
  run.has_search = true;
  for (const auto& p : flight.frames) {
    flight::SearchRow r = PeakAround(p, 0.001, p.frame == 8 ? 0.01 : 0);
    r.event = p.frame == 3 || p.frame == 8 || p.frame == 18 ? "handover"
              : p.frame == 12 || p.frame == 30              ? "lost"
                                                            : "tracking";
    run.search.push_back(r);
  }
  auto m = Evaluate(flight, run);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->search.handovers, 3);
  EXPECT_EQ(m->search.wrong_handovers, 1);
  EXPECT_EQ(m->search.lost_locks, 2);
  EXPECT_DOUBLE_EQ(m->search.reacquire_s_max, 3.0);
  EXPECT_FALSE(m->search.reacquired_all);
  const std::string md = MarkdownReport(flight, {*m}, {});
  EXPECT_NE(md.find("3 handover(s), 1 of them at a wrong cell; 2 lost lock(s), found again within "
                    "3.0 s (the last one never)"),
            std::string::npos)
      << md;
}

TEST(Eval, RunFoldersRoundTripAndFiguresShowTheData) {
  testing::TempDir dir;
  const flight::Flight flight = MakeFlight(60);
  flight::RunOutput run;
  run.label = "6dof, scale filter";
  run.settings_json = R"({"mode":"6dof","k":10000})";
  run.has_fixes = run.has_search = true;
  for (const auto& p : flight.frames) {
    run.fixes.push_back(FixAt(p, 1 + 0.1 * p.frame, 0.5, -2, 3));
    flight::SearchRow s = PeakAround(p, 0.002);
    s.peak_mass = 0.3;
    s.confident = true;
    s.likelihood_ms = 31.25;
    s.event = p.frame < 2 ? "searching" : "tracking";
    s.check_ms = p.frame == 1 ? 12.5 : 0;
    s.check_inliers = p.frame == 1 ? 40 : 0;
    run.search.push_back(s);
  }
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 10; ++j) {
      run.posterior.push_back({46.89 + i * 0.004, -99.11 + j * 0.002, 46.894 + i * 0.004,
                               -99.108 + j * 0.002, std::pow(10.0, -(i + j) / 3.0)});
    }
  }
  ASSERT_TRUE(flight::WriteRun(dir.Path("run"), run).ok());
  auto back = flight::ReadRun(dir.Path("run"));
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->label, run.label);
  EXPECT_EQ(back->fixes, run.fixes);
  EXPECT_EQ(back->search, run.search);
  EXPECT_EQ(back->posterior, run.posterior);

  auto m = Evaluate(flight, *back);
  ASSERT_TRUE(m.ok());
  auto figs = DrawFigures(flight, {*back}, {*m}, dir.path());
  ASSERT_TRUE(figs.ok()) << figs.status().ToString();
  ASSERT_EQ(figs->size(), 4u);  // time series, boxes, error map, posterior
  for (const auto& f : *figs) {
    const cv::Mat img = cv::imread(f);
    ASSERT_FALSE(img.empty()) << f;
    // Every figure draws data: many pixels that are neither white nor grey.
    cv::Mat hsv;
    cv::cvtColor(img, hsv, cv::COLOR_BGR2HSV);
    std::vector<cv::Mat> ch;
    cv::split(hsv, ch);
    EXPECT_GT(cv::countNonZero(ch[1] > 80), 500) << f;
  }
  ASSERT_TRUE(WriteReport(dir.path(), flight, {*m}, *figs).ok());
  EXPECT_TRUE(std::filesystem::exists(dir.Path("report.md")));
  const std::string md = MarkdownReport(flight, {*m}, *figs);
  EXPECT_NE(md.find("| 6dof, scale filter | 60 / 60 | 100.0 %"), std::string::npos) << md;
  EXPECT_NE(md.find("error_map_0_6dof__scale_filter.png"), std::string::npos);
  // A damaged run is refused with the reason.
  {
    std::ofstream f(dir.Path("run/fixes.csv"), std::ios::app);
    f << "61,1.0,maybe\n";
  }
  auto bad = flight::ReadRun(dir.Path("run"));
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("cells"), std::string::npos);
}

// search.csv gained columns (event, check_ms, check_inliers): a run folder written before them
// still reads, its rows without them.
TEST(Eval, ReadRunReadsASearchTableWithoutTheLaterColumns) {
  testing::TempDir dir;
  flight::RunOutput run;
  run.has_search = true;
  flight::SearchRow row;
  row.frame = 3, row.peak_mass = 0.5, row.confident = true, row.likelihood_ms = 2;
  row.event = "handover", row.check_ms = 7.5, row.check_inliers = 31;
  run.search.push_back(row);
  ASSERT_TRUE(flight::WriteRun(dir.Path("run"), run).ok());
  auto now = flight::ReadRun(dir.Path("run"));
  ASSERT_TRUE(now.ok()) << now.status().ToString();
  EXPECT_EQ(now->search, run.search);
  // The table as it was written before: the first nine columns.
  std::ifstream in(dir.Path("run/search.csv"));
  std::string line, old;
  while (std::getline(in, line)) {
    size_t at = 0;
    for (int i = 0; i < 9; ++i) at = line.find(',', at) + 1;
    old += line.substr(0, at - 1) + "\n";
  }
  in.close();
  EXPECT_EQ(old.substr(0, old.find('\n')),
            "frame,time_s,peak_min_lat_deg,peak_min_lon_deg,peak_max_lat_deg,peak_max_lon_deg,"
            "peak_mass,confident,likelihood_ms");
  std::ofstream(dir.Path("run/search.csv")) << old;
  auto before = flight::ReadRun(dir.Path("run"));
  ASSERT_TRUE(before.ok()) << before.status().ToString();
  ASSERT_EQ(before->search.size(), 1u);
  EXPECT_EQ(before->search[0].frame, 3);
  EXPECT_TRUE(before->search[0].confident);
  EXPECT_EQ(before->search[0].event, "");
  EXPECT_EQ(before->search[0].check_inliers, 0);
}

// Frame numbers and counts are whole numbers: 1e300 or 2.5 is damage, reported with the file,
// line and column (converting 1e300 to an integer would be undefined behaviour), and so is a
// format_version past int's range in run.json.
TEST(Eval, ReadRunRefusesCountsThatAreNotWholeNumbers) {
  testing::TempDir dir;
  flight::RunOutput run;
  run.has_fixes = run.has_search = true;
  run.fixes.push_back({});
  run.fixes[0].status = "fix", run.fixes[0].mode = "6dof", run.fixes[0].inliers = 12;
  run.search.push_back({});
  ASSERT_TRUE(flight::WriteRun(dir.Path("run"), run).ok());
  ASSERT_TRUE(flight::ReadRun(dir.Path("run")).ok());
  auto rewrite = [&](const std::string& name, auto&& edit) {
    std::ifstream in(dir.Path("run/" + name));
    std::string text((std::istreambuf_iterator<char>(in)), {});
    const std::string sound = text;
    edit(text);
    EXPECT_NE(text, sound) << name << " was not changed";
    std::ofstream(dir.Path("run/" + name)) << text;
    auto r = flight::ReadRun(dir.Path("run"));
    std::ofstream(dir.Path("run/" + name)) << sound;
    return r;
  };
  auto first_cell = [](std::string with) {
    return [with](std::string& t) { t.replace(t.find('\n') + 1, 1, with); };
  };
  for (const char* bad : {"1e300", "2.5", "-1e20", "nan"}) {
    auto fixes = rewrite("fixes.csv", first_cell(bad));
    ASSERT_FALSE(fixes.ok()) << bad;
    EXPECT_NE(
        fixes.status().message().find("frame '" + std::string(bad) + "' is not a whole number"),
        std::string::npos)
        << fixes.status().message();
    auto search = rewrite("search.csv", first_cell(bad));
    ASSERT_FALSE(search.ok()) << bad;
    EXPECT_NE(search.status().message().find("search.csv"), std::string::npos);
  }
  auto json = rewrite("run.json", [](std::string& t) {
    const auto at = t.find("\"format_version\"");
    ASSERT_NE(at, std::string::npos);
    const auto colon = t.find(':', at), end = t.find_first_of(",}", colon);
    t.replace(colon + 1, end - colon - 1, " 1e300");
  });
  ASSERT_FALSE(json.ok());
  EXPECT_NE(json.status().message().find("format_version"), std::string::npos)
      << json.status().message();
  EXPECT_TRUE(flight::ReadRun(dir.Path("run")).ok()) << "every file restored";
}

TEST(Eval, MapZoomSplitsTheTrackIntoAboutTwelveTiles) {
  // 0.05 degrees of longitude: 12 tiles of 360 / 2^z degrees -> z = log2(12 * 360 / 0.05).
  EXPECT_EQ(MapZoomFor(-99.1, -99.05, 46.9, 46.91), 16);
  EXPECT_EQ(MapZoomFor(-99.1, -98.3, 46.9, 46.91), 12);
}

// In a bank the search estimates the ground under the image centre, not under the aircraft:
// a peak cell there is correct, one at the aircraft's nadir is not. Time to first fix is the
// first fine-tracking fix, apart from the first correct peak.
TEST(Eval, SearchIsScoredAtTheGroundUnderTheImageCentre) {
  flight::Flight flight = MakeFlight(4);
  flight.info.mount = common::CameraMount::Downward(0);
  flight::RunOutput run;
  run.has_search = run.has_fixes = true;
  for (auto& p : flight.frames) {
    p.roll_deg = 28;  // right wing down: the belly, and the camera, face left of the track
    p.yaw_deg = 0;    // flying north: left is west
    p.agl_m = 1500;
    // 1500 m x tan(28 deg) = 798 m west of the aircraft.
    const common::Geodetic seen =
        common::LocalNed({DegToRad(p.lat_deg), DegToRad(p.lon_deg), 0}).FromNed({0, -798, 0});
    const double lat = p.frame % 2 ? p.lat_deg : RadToDeg(seen.lat);
    const double lon = p.frame % 2 ? p.lon_deg : RadToDeg(seen.lon);
    flight::SearchRow r;
    r.frame = p.frame;
    r.time_s = p.time_s;
    r.peak_min_lat_deg = lat - 0.002;  // about 220 m
    r.peak_max_lat_deg = lat + 0.002;
    r.peak_min_lon_deg = lon - 0.002;  // about 150 m
    r.peak_max_lon_deg = lon + 0.002;
    r.confident = true;
    run.search.push_back(r);
    if (p.frame == 3) run.fixes.push_back(FixAt(p, 1, 1, 1, 2));
  }
  auto m = Evaluate(flight, run);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->search.correct, 2);  // frames 0 and 2 (image centre), not 1 and 3 (nadir)
  EXPECT_DOUBLE_EQ(m->search.first_correct_peak_s, 0);
  EXPECT_DOUBLE_EQ(m->tracking.first_fix_s, 1.5);  // frame 3
  EXPECT_EQ(m->search.confident_wrong, 2);
}

// Turn frames (a true roll of 5 degrees or more) are counted apart from the legs; a fix 6
// sigmas off on one axis is counted as beyond 5 sigma.
TEST(Eval, LegsTurnsAndConfidentWrongFixes) {
  flight::Flight flight = MakeFlight(20);
  for (int k = 10; k < 20; ++k) flight.frames[k].roll_deg = k % 2 ? -28 : 20;
  flight::RunOutput run;
  run.has_fixes = true;
  for (int k = 0; k < 20; ++k) {
    if (k >= 10 && k % 2) continue;  // half the turn frames tried and refused below
    run.fixes.push_back(FixAt(flight.frames[k], k == 3 ? 6 : 0.5, 0.2, 0.1, 1));
  }
  for (int k = 11; k < 20; k += 2) run.fixes.push_back(Refused(k));
  auto m = Evaluate(flight, run);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->tracking.leg_frames, 10);
  EXPECT_EQ(m->tracking.leg_fixes, 10);
  EXPECT_EQ(m->tracking.turn_frames, 10);
  EXPECT_EQ(m->tracking.turn_fixes, 5);
  EXPECT_EQ(m->tracking.beyond_5sigma, 1);
  const std::string csv = MetricsCsv({*m});
  // No search: no peak, no navigation solution; the attitude's error is scored (the rows'
  // attitude against the truth's) but not its coverage, the rows stating no attitude sigma.
  EXPECT_NE(csv.find(",10,10,10,5,1,,,,,,,,,,,,,,,,," +
                     common::ExactText(m->tracking.attitude_error_deg.mean) + ","),
            std::string::npos)
      << csv;
  EXPECT_GT(m->tracking.attitude_error_deg.n, 0);
  EXPECT_EQ(m->tracking.attitude_within_1sigma, -1);
  EXPECT_EQ(csv.substr(csv.size() - 2), ",\n") << csv;
  EXPECT_NE(MarkdownReport(flight, {*m}, {}).find("10/10 (100 %) / 5/10 (50 %)"),
            std::string::npos);
}

// The navigation solution on straight legs and in turns apart, beside the fixes on the same
// frames: the solution 1 m north of the truth on legs and 2 m in turns, the fixes 2 and 4 m.
TEST(Eval, NavigationSolutionOnLegsAndInTurns) {
  flight::Flight flight = MakeFlight(20);
  for (int k = 10; k < 20; ++k) flight.frames[size_t(k)].roll_deg = 28;
  flight::RunOutput run;
  run.has_fixes = run.has_nav = true;
  for (const flight::FramePose& p : flight.frames) {
    const bool turn = p.frame >= 10;
    run.fixes.push_back(FixAt(p, turn ? 4 : 2, 0, 0, 3));
    run.nav.push_back(UsedNavRow(FixAt(p, turn ? 2 : 1, 0, 0, 3)));
  }
  auto m = Evaluate(flight, run);
  ASSERT_TRUE(m.ok()) << m.status().message();
  EXPECT_NEAR(m->nav.leg_nav_on_fixes, 1, 1e-6);
  EXPECT_NEAR(m->nav.leg_fix_mean, 2, 1e-6);
  EXPECT_NEAR(m->nav.turn_nav_on_fixes, 2, 1e-6);
  EXPECT_NEAR(m->nav.turn_fix_mean, 4, 1e-6);
  EXPECT_NEAR(m->nav.nav_on_fixes, 1.5, 1e-6);
  const std::string csv = MetricsCsv({*m});
  EXPECT_NE(csv.find(",nav_leg_on_fixes_m,nav_leg_fix_mean_m,nav_turn_on_fixes_m,"
                     "nav_turn_fix_mean_m,"),
            std::string::npos);
  EXPECT_NE(MarkdownReport(flight, {*m}, {}).find("| 1.00 / 2.00; 2.00 / 4.00 |"),
            std::string::npos)
      << MarkdownReport(flight, {*m}, {});
  // Without turns: the turns' figures are none, empty in metrics.csv, "-" in the report.
  for (auto& p : flight.frames) p.roll_deg = 0;
  m = Evaluate(flight, run);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->nav.turn_nav_on_fixes, -1);
  EXPECT_NE(MetricsCsv({*m}).find(",,\n"), std::string::npos);
  EXPECT_NE(MarkdownReport(flight, {*m}, {}).find("; - |"), std::string::npos);
}

// The solution's attitude: the INS's corrected by the estimated INS error, against the truth.
// The INS is 0.5 deg off in pitch; the solution estimates 0.4 of it with a sigma of 0.05 on the
// first half (0.1 deg left: outside), 0.48 with 0.05 on the second (0.02: inside).
TEST(Eval, NavigationSolutionsAttitudeAgainstTheTruth) {
  flight::Flight flight = MakeFlight(20);
  for (auto& p : flight.frames) {
    p.ins.roll_deg = p.roll_deg;
    p.ins.pitch_deg = p.pitch_deg + 0.5;
    p.ins.yaw_deg = p.yaw_deg;
  }
  flight::RunOutput run;
  run.has_fixes = run.has_nav = true;
  for (const flight::FramePose& p : flight.frames) {
    run.fixes.push_back(FixAt(p, 1, 0, 0, 3));
    flight::NavRow n = UsedNavRow(FixAt(p, 0, 0, 0, 3));
    n.att_err_pitch_deg = p.frame < 10 ? 0.4 : 0.48;
    n.sigma_att_roll_deg = n.sigma_att_pitch_deg = n.sigma_att_yaw_deg = 0.05;
    run.nav.push_back(n);
  }
  auto m = Evaluate(flight, run);
  ASSERT_TRUE(m.ok()) << m.status().message();
  EXPECT_NEAR(m->nav.att_error_mean_deg, 0.06, 1e-9);
  EXPECT_NEAR(m->nav.att_error_p95_deg, 0.1, 1e-9);
  // Roll and yaw exact (inside), pitch inside on the second half only: 50 of 60 axes.
  EXPECT_NEAR(m->nav.att_within_1sigma, 50.0 / 60, 1e-12);
  const std::string csv = MetricsCsv({*m});
  EXPECT_NE(csv.find(",nav_att_err_mean_deg,nav_att_err_p95_deg,nav_att_within_1sigma\n"),
            std::string::npos);
  EXPECT_NE(csv.find("," + common::ExactText(m->nav.att_error_mean_deg) + "," +
                     common::ExactText(m->nav.att_error_p95_deg) + "," +
                     common::ExactText(m->nav.att_within_1sigma) + "\n"),
            std::string::npos)
      << csv;
  EXPECT_NE(MarkdownReport(flight, {*m}, {}).find("| 0.060 / 0.100, 83.3 % |"), std::string::npos)
      << MarkdownReport(flight, {*m}, {});
  // An INS error model without attitude: no sigma, no figure.
  for (auto& n : run.nav) n.sigma_att_roll_deg = n.sigma_att_pitch_deg = n.sigma_att_yaw_deg = 0;
  m = Evaluate(flight, run);
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->nav.att_error_mean_deg, -1);
  EXPECT_EQ(m->nav.att_within_1sigma, -1);
  EXPECT_NE(MarkdownReport(flight, {*m}, {}).find("| - |\n"), std::string::npos);
}

// A run with no fix has no errors and no 1-sigma shares: empty in metrics.csv and "-" in the
// report, not 0 (which would read as perfect accuracy and a dishonest covariance).
TEST(Eval, ARunWithoutFixesReportsNoFigures) {
  const flight::Flight flight = MakeFlight(5);
  flight::RunOutput run;
  run.label = "blind";
  run.has_fixes = true;
  for (const auto& p : flight.frames) run.fixes.push_back(Refused(p.frame));
  auto m = Evaluate(flight, run);
  ASSERT_TRUE(m.ok());
  EXPECT_LT(m->tracking.within_1sigma_n, 0);
  const std::string csv = MetricsCsv({*m});
  const std::string row = csv.substr(csv.find("\nblind,") + 1);
  // run, frames, fixes, fix rate, then eleven empty error and 1-sigma columns.
  EXPECT_EQ(row.rfind("blind,5,0,0,,,,,,,,,,,,", 0), 0u) << row;
  const std::string md = MarkdownReport(flight, {*m}, {});
  // North, east, down, horizontal, 3-D RSS, inliers: no figures; 1-sigma shares and beyond 5
  // sigma: none.
  EXPECT_NE(md.find("| - | - | - | - | - | - | - / - / - | - |"), std::string::npos) << md;
}

}  // namespace
}  // namespace navmark::eval
