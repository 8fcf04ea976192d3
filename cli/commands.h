// Subcommands of the `navmark` tool. Each registers its options and returns the exit code.
// The aircraft's commands (cache, locate, upload) are also `navmark-onboard`'s.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <functional>
#include <string>

#include "common/status.h"

namespace navmark::cli {

using Action = std::function<int()>;

// Shared flags every database command takes.
struct GlobalFlags {
  std::string home;  // --home
  bool verbose = false;
};

using Register = void (*)(CLI::App& app, GlobalFlags& g, Action& action);
void RegisterDb(CLI::App& app, GlobalFlags& g, Action& action);
void RegisterIngest(CLI::App& app, GlobalFlags& g, Action& action);
void RegisterCache(CLI::App& app, GlobalFlags& g, Action& action);  // preload, cache
void RegisterSim(CLI::App& app, GlobalFlags& g, Action& action);
void RegisterWorld(CLI::App& app, GlobalFlags& g, Action& action);
void RegisterEval(CLI::App& app, GlobalFlags& g, Action& action);
void RegisterLocate(CLI::App& app, GlobalFlags& g, Action& action);
void RegisterUpload(CLI::App& app, GlobalFlags& g, Action& action);
void RegisterFly(CLI::App& app, GlobalFlags& g, Action& action);     // live on board
void RegisterReplay(CLI::App& app, GlobalFlags& g, Action& action);  // a flight into it
void RegisterCalibrate(CLI::App& app, GlobalFlags& g, Action& action);
void RegisterMaintenance(CLI::App& app, GlobalFlags& g, Action& action);  // corrections, navrank
void RegisterCoverage(CLI::App& app, GlobalFlags& g, Action& action);
// The aircraft's commands, as navmark-onboard has them (and navmark too).
inline constexpr Register kAircraftCommands[] = {RegisterCache, RegisterLocate, RegisterUpload,
                                                 RegisterFly, RegisterReplay};

// A command's failure: what was wrong and what to do (the message the user reads).
common::Status Failure(std::string message);
// The one place a command's result is reported: OK is exit code 0; otherwise "error:
// <message>" on stderr and exit code 1.
int Report(const common::Status& status);
// The action of a command that returns a Status, reported by Report.
Action Command(std::function<common::Status()> run);
// Prints "error: <message>" to stderr and returns 1 (for what is not a command's result: an
// unknown command word).
int Fail(const std::string& message);
// 1234567 -> "1,234,567", for counts a person reads.
std::string Thousands(int64_t v);
// For a --band option: "luminance" (any case) becomes geodata::ImageSource::kLuminance (-1).
CLI::Transformer LuminanceBand();

// Parses the command line into `app` (with -v,--verbose into `g`) and runs the chosen
// subcommand's action; the exit code.
int Run(CLI::App& app, GlobalFlags& g, Action& action, int argc, char** argv);

}  // namespace navmark::cli
