// The flags of the navigation itself (the wide-area search, the INS's error model for the
// navigation solution, the map's error), shared by `locate` (a flight folder) and `fly`
// (live), and what they make: the navigator's options and run.json's settings.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <utility>
#include <vector>

#include "cli/track_flags.h"
#include "client/navigator.h"
#include "common/tiles.h"

namespace navmark::cli {

struct NavFlags {
  bool search = false;
  int64_t search_k = 200000;
  int search_f = 1000, search_nprobe = 16;
  std::string search_index = "ivf";
  bool no_search_check = false;
  // The INS's error spec for the navigation solution; < 0: the flight folder's (flight.json
  // settings.ins, as navmark sim wrote it) or else a tactical-grade unit's.
  double ins_velocity_sigma = -1, ins_accel_bias = -1, ins_vrw = -1, ins_baro_bias = -1,
         ins_baro_sigma = -1, ins_baro_tau = -1, ins_attitude_sigma = -1, ins_attitude_tau = -1;
  double map_sigma = 2.5, map_tau = 30;  // the map's error under the footprint (fusion)
  double map_bias_sigma = 2;             // ... and its part that does not wander
  std::string map_error = "adapt";       // adapt | estimate | consider
  double good_map_sigma = 0.3;           // adapt's hypothesis of a good map
};

void AddNavFlags(CLI::App* cmd, NavFlags& f);

// The INS error spec: each flag given, else `settings` (flight.json's settings: its "ins"
// object, as navmark sim wrote it), else the defaults; and where it came from.
std::pair<client::fusion::InsErrorSpec, std::string> InsSpecFor(const NavFlags& f,
                                                                const std::string& settings);
client::NavigatorOptions NavigatorOptionsFor(const TrackFlags& t, const NavFlags& f,
                                             common::DescriptorKind kind, bool search,
                                             const client::fusion::InsErrorSpec& ins_spec);
// run.json's settings: how the run was tracked and navigated, the search's map, damaged tiles.
std::string SettingsJson(const TrackFlags& t, const NavFlags& f, const std::string& flight_name,
                         const std::vector<common::TileId>& damaged,
                         const client::search::TemplateSearch* ts,
                         const client::fusion::InsErrorSpec& ins, const std::string& ins_from);

}  // namespace navmark::cli
