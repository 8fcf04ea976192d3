// The evaluation's tables, in the dissertation's terms, as markdown (report.md, for people)
// and CSV (metrics.csv, one row per run, for scripts).
#pragma once

#include <string>
#include <vector>

#include "common/status.h"
#include "eval/metrics.h"
#include "flight/flight_folder.h"

namespace navmark::eval {

std::string MarkdownReport(const flight::Flight& flight, const std::vector<RunMetrics>& runs,
                           const std::vector<std::string>& figures);
std::string MetricsCsv(const std::vector<RunMetrics>& runs);

// Writes report.md and metrics.csv into `dir` (write-then-rename).
common::Status WriteReport(const std::string& dir, const flight::Flight& flight,
                           const std::vector<RunMetrics>& runs,
                           const std::vector<std::string>& figures);

}  // namespace navmark::eval
