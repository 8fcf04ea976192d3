// Runs a program to completion and captures its output, optionally as another user (the
// embedded cluster runs PostgreSQL as the `postgres` account when NavMark is started as root).
#pragma once

#include <sys/types.h>

#include <optional>
#include <string>
#include <vector>

#include "common/status.h"

namespace navmark::server::embedded {

struct UserId {
  uid_t uid;
  gid_t gid;
  std::string name;
};

struct ProcessResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr interleaved
};

// Looks up an account by name.
common::StatusOr<UserId> LookupUser(const std::string& name);

// Runs argv[0] (an absolute path) with stdin from /dev/null, in `cwd`, as `run_as` if given.
common::StatusOr<ProcessResult> RunProcess(const std::vector<std::string>& argv,
                                           const std::optional<UserId>& run_as,
                                           const std::string& cwd);

// Starts argv[0] (an absolute path) in the background, in a session of its own (so that the
// terminal's signals do not reach it), as `run_as` if given, with stdin from /dev/null and
// stdout and stderr appended to `log`, and HOME set to `cwd`. Returns its pid.
// `end_with_caller`: it is sent SIGTERM when the calling thread's process ends (tests: a test
// that aborts leaves no cluster running); otherwise it outlives the caller.
common::StatusOr<pid_t> SpawnDaemon(const std::vector<std::string>& argv,
                                    const std::optional<UserId>& run_as, const std::string& cwd,
                                    const std::string& log, bool end_with_caller = false);

// Whether the process runs (a child of ours that exited is reaped here).
bool IsAlive(pid_t pid);

}  // namespace navmark::server::embedded
