// The run folder's rows of one frame (docs/formats.md: search.csv, nav.csv, fixes.csv) from
// what the navigator did: shared by `locate` (a flight folder) and `fly` (live).
#pragma once

#include <string>

#include "client/navigator.h"
#include "flight/run_folder.h"

namespace navmark::cli {

flight::SearchRow SearchRowOf(int64_t frame, double time_s, const client::FrameOutcome& o,
                              const client::search::SearchGrid& grid);
flight::NavRow NavRowOf(int64_t frame, double time_s, const client::NavOutcome& n);
flight::FixRow FixRowOf(int64_t frame, double time_s, const client::FrameOutcome& o,
                        const std::string& mode);

}  // namespace navmark::cli
