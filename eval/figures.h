// The evaluation's figures, after the dissertation's: error time series (Figure 31), error box
// plots per run (Figure 41), mean error by map tile with the ground track (Figure 43) and the
// wide-area posterior summed over the flight with the ground track (Figure 18).
#pragma once

#include <string>
#include <vector>

#include "common/status.h"
#include "eval/metrics.h"
#include "flight/flight_folder.h"
#include "flight/run_folder.h"

namespace navmark::eval {

// Writes the PNGs that the runs have data for into `out_dir`; returns their paths.
common::StatusOr<std::vector<std::string>> DrawFigures(const flight::Flight& flight,
                                                       const std::vector<flight::RunOutput>& runs,
                                                       const std::vector<RunMetrics>& metrics,
                                                       const std::string& out_dir);

// The Web Mercator zoom whose tiles split a track of this extent into about `tiles` columns.
int MapZoomFor(double min_lon, double max_lon, double min_lat, double max_lat, int tiles = 12);

}  // namespace navmark::eval
