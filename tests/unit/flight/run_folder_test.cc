// The run folder: WriteRun's tables read back as written, and RunStream (the live mode's
// writer, a row at a time) leaves byte for byte the files WriteRun leaves for the same rows,
// each row on disk as soon as it is added.
#include "flight/run_folder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "support/test_files.h"

namespace navmark::flight {
namespace {

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

RunOutput SomeRun() {
  RunOutput run;
  run.label = "r";
  run.settings_json = R"({"mode":"3dof","live":{"frames_seen":3}})";
  run.has_fixes = run.has_nav = run.has_search = true;
  for (int i = 0; i < 3; ++i) {
    FixRow f;
    f.frame = i;
    f.time_s = 0.1 + i;
    f.status = i == 1 ? "refused" : "fix";
    f.reason = i == 1 ? "too few inliers, 3 of 12" : "";
    f.mode = "3dof";
    f.lat_deg = 47.0123456789 + i * 1e-5;
    f.lon_deg = -99.1 - i * 1e-5;
    f.height_m = 1500.25;
    f.var_n_m2 = 1.0 / 3;
    f.inliers = 40 + i;
    f.extract_ms = 2.5;
    f.rms_px = 0.25 + i;
    f.noise_scale = 0.5 * i;
    f.map_sigma_m = 2.5 - 0.75 * i;
    f.passes = 1 + i % 2;
    run.fixes.push_back(f);
    NavRow n;
    n.frame = i;
    n.time_s = f.time_s;
    n.lat_deg = f.lat_deg;
    n.cov_ne_m2 = -0.125;
    n.map_err_n_m = 1.5 - i;
    n.sigma_map_e_m = 2.25;
    n.map_off_p = 0.125 * i;
    n.fix = i == 1 ? "" : "used";
    n.reason = i == 2 ? "INS sample skipped: out of order\nand more" : "";
    run.nav.push_back(n);
    SearchRow s;
    s.frame = i;
    s.peak_mass = 0.25 * i;
    s.confident = i == 2;
    s.event = i == 2 ? "handover" : "searching";
    run.search.push_back(s);
  }
  return run;
}

TEST(RunFolder, WriteRunReadsBackAsWritten) {
  navmark::testing::TempDir dir;
  const RunOutput run = SomeRun();
  ASSERT_TRUE(WriteRun(dir.Path("run"), run).ok());
  auto back = ReadRun(dir.Path("run"));
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->label, "r");
  ASSERT_EQ(back->fixes.size(), 3u);
  EXPECT_EQ(back->fixes[1].reason, "too few inliers; 3 of 12") << "commas cannot stay in a cell";
  EXPECT_EQ(back->fixes[2].lat_deg, run.fixes[2].lat_deg) << "numbers exactly";
  EXPECT_EQ(back->fixes[1].passes, 2);
  EXPECT_EQ(back->nav[0].cov_ne_m2, -0.125);
  EXPECT_EQ(back->nav[2].map_err_n_m, -0.5);
  EXPECT_EQ(back->nav[1].sigma_map_e_m, 2.25);
  EXPECT_EQ(back->nav[2].map_off_p, 0.25);
  EXPECT_EQ(back->search, run.search);
}

// A run written before the map's columns (map_err_*, sigma_map_*, map_off_p) still reads:
// they are 0, the rest as written.
// Rewrites a CSV table without the named columns, as a run written before them; returns how
// many it dropped.
long DropColumns(const std::string& path, const std::vector<std::string>& dropped) {
  std::ifstream in(path);
  std::string line, old;
  std::vector<bool> keep;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (line.back() == ',') cells.push_back("");
    if (keep.empty()) {
      for (const auto& c : cells) {
        keep.push_back(std::find(dropped.begin(), dropped.end(), c) == dropped.end());
      }
    }
    std::string out;
    for (size_t k = 0; k < cells.size(); ++k) {
      if (keep[k]) out += (out.empty() ? "" : ",") + cells[k];
    }
    old += out + "\n";
  }
  in.close();
  std::ofstream(path) << old;
  return std::count(keep.begin(), keep.end(), false);
}

TEST(RunFolder, ANavTableWithoutTheMapsColumnsReads) {
  navmark::testing::TempDir dir;
  ASSERT_TRUE(WriteRun(dir.Path("run"), SomeRun()).ok());
  EXPECT_EQ(DropColumns(dir.Path("run/nav.csv"), {"map_err_n_m", "map_err_e_m", "sigma_map_n_m",
                                                  "sigma_map_e_m", "map_off_p"}),
            5);
  auto back = ReadRun(dir.Path("run"));
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_EQ(back->nav.size(), 3u);
  EXPECT_EQ(back->nav[0].cov_ne_m2, -0.125);
  EXPECT_EQ(back->nav[2].map_off_p, 0);
  EXPECT_EQ(back->nav[0].fix, "used");
}

TEST(RunFolder, AFixesTableWithoutTheResidualColumnsReads) {
  navmark::testing::TempDir dir;
  ASSERT_TRUE(WriteRun(dir.Path("run"), SomeRun()).ok());
  EXPECT_EQ(
      DropColumns(dir.Path("run/fixes.csv"), {"rms_px", "noise_scale", "map_sigma_m", "passes"}),
      4);
  auto back = ReadRun(dir.Path("run"));
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_EQ(back->fixes.size(), 3u);
  EXPECT_EQ(back->fixes[2].rms_px, 0);
  EXPECT_EQ(back->fixes[2].noise_scale, 0);
  EXPECT_EQ(back->fixes[2].map_sigma_m, 0);
  EXPECT_EQ(back->fixes[1].passes, 1) << "older runs matched each frame once";
  EXPECT_EQ(back->fixes[2].inliers, 42);
}

TEST(RunFolder, TheStreamWritesWhatWriteRunWritesARowAtATime) {
  navmark::testing::TempDir dir;
  const RunOutput run = SomeRun();
  ASSERT_TRUE(WriteRun(dir.Path("whole"), run).ok());
  auto stream = RunStream::Open(dir.Path("stream"), /*with_search=*/true);
  ASSERT_TRUE(stream.ok()) << stream.status().ToString();
  for (size_t i = 0; i < run.fixes.size(); ++i) {
    ASSERT_TRUE((*stream)->Add(run.fixes[i]).ok());
    ASSERT_TRUE((*stream)->Add(run.nav[i]).ok());
    ASSERT_TRUE((*stream)->Add(run.search[i]).ok());
    // On disk already, before the run ends: a flight cut short keeps its rows.
    EXPECT_EQ(
        Slurp(dir.Path("stream/fixes.csv")), FixesCsvHeader() + [&] {
          std::string s;
          for (size_t k = 0; k <= i; ++k) s += CsvLine(run.fixes[k]);
          return s;
        }());
  }
  EXPECT_FALSE(std::filesystem::exists(dir.Path("stream/run.json"))) << "run.json when it ends";
  ASSERT_TRUE((*stream)->Finish(run.label, run.settings_json, &run.posterior).ok());
  for (const char* f : {"fixes.csv", "nav.csv", "search.csv", "posterior_sum.csv", "run.json"}) {
    EXPECT_EQ(Slurp(dir.Path(std::string("stream/") + f)),
              Slurp(dir.Path(std::string("whole/") + f)))
        << f;
  }
}

TEST(RunFolder, AStreamWithoutSearchRefusesSearchRows) {
  navmark::testing::TempDir dir;
  auto stream = RunStream::Open(dir.Path("s"), /*with_search=*/false);
  ASSERT_TRUE(stream.ok());
  EXPECT_EQ((*stream)->Add(SearchRow{}).code(), common::StatusCode::kFailedPrecondition);
  EXPECT_FALSE(std::filesystem::exists(dir.Path("s/search.csv")));
  ASSERT_TRUE((*stream)->Finish("s", "{}", nullptr).ok());
  EXPECT_FALSE(std::filesystem::exists(dir.Path("s/posterior_sum.csv")));
}

}  // namespace
}  // namespace navmark::flight
