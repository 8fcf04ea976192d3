// navmark eval FLIGHT --run RUN [--run RUN2 ...] [--out DIR]
#include <cstdio>
#include <filesystem>

#include "cli/commands.h"
#include "eval/figures.h"
#include "eval/report.h"

namespace navmark::cli {

void RegisterEval(CLI::App& app, GlobalFlags&, Action& action) {
  static std::string flight_dir, out;
  static std::vector<std::string> run_dirs;
  static bool no_plots = false;
  CLI::App* cmd = app.add_subcommand("eval", "metrics, tables and plots of runs over a flight");
  cmd->footer(
      "Reads a flight folder (`navmark sim`) and one or more run folders (`navmark locate`) and\n"
      "reports, in the dissertation's terms: fine-tracking N/E/D and 3-D RSS error (mean,\n"
      "median, p95), fixes per frame, inliers per fix and the share of errors inside the\n"
      "reported 1-sigma; wide-area search correct-detection rate, time to first fix and\n"
      "likelihood time. Several runs side by side compare settings (6-DoF against 3-DoF,\n"
      "scale filtering on and off): the report gives the ratios of their errors.\n\n"
      "Writes report.md, metrics.csv and PNG figures into --out (default: eval/ inside the\n"
      "first run folder).\n\n"
      "Examples:\n"
      "  navmark eval flights/pass --run runs/6dof --run runs/3dof --out reports/pass");
  cmd->add_option("flight", flight_dir, "flight folder")->required();
  cmd->add_option("--run", run_dirs, "run folder (repeat to compare runs)")->required();
  cmd->add_option("--out", out, "folder for the report and figures");
  cmd->add_flag("--no-plots", no_plots, "tables only");
  cmd->callback([&] {
    action = Command([&]() -> common::Status {
      auto flight = flight::ReadFlight(flight_dir, /*check_frames=*/false);
      if (!flight.ok()) return flight.status();
      std::vector<flight::RunOutput> runs;
      std::vector<eval::RunMetrics> metrics;
      for (const auto& d : run_dirs) {
        auto r = flight::ReadRun(d);
        if (!r.ok()) return r.status();
        auto m = eval::Evaluate(*flight, *r);
        if (!m.ok()) return m.status();
        runs.push_back(std::move(*r));
        metrics.push_back(std::move(*m));
      }
      const std::string dir =
          out.empty() ? (std::filesystem::path(run_dirs[0]) / "eval").string() : out;
      std::error_code ec;
      std::filesystem::create_directories(dir, ec);
      if (ec) return Failure("cannot create '" + dir + "': " + ec.message());
      std::vector<std::string> figures;
      if (!no_plots) {
        auto f = eval::DrawFigures(*flight, runs, metrics, dir);
        if (!f.ok()) return f.status();
        figures = *f;
      }
      auto s = eval::WriteReport(dir, *flight, metrics, figures);
      if (!s.ok()) return s;
      std::fputs(eval::MarkdownReport(*flight, metrics, figures).c_str(), stdout);
      std::printf("\nreport: %s/report.md, %s/metrics.csv, %zu figure(s)\n", dir.c_str(),
                  dir.c_str(), figures.size());
      return common::OkStatus();
    });
  });
}

}  // namespace navmark::cli
