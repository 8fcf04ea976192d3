#include "server/embedded/process.h"

#include <fcntl.h>
#include <pwd.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace navmark::server::embedded {

common::StatusOr<UserId> LookupUser(const std::string& name) {
  struct passwd pw {};
  struct passwd* result = nullptr;
  std::vector<char> buf(16384);
  if (getpwnam_r(name.c_str(), &pw, buf.data(), buf.size(), &result) != 0 || result == nullptr) {
    return common::NotFound("there is no '" + name + "' account on this machine");
  }
  return UserId{pw.pw_uid, pw.pw_gid, name};
}

// posix_spawn, not fork: glibc's posix_spawn starts the child with clone(CLONE_VFORK) and runs no
// fork handlers, where fork() in this multithreaded process (gRPC's threads, a test's) ran
// libproj's handler in the child, which deadlocked on an allocator lock (ASan's, then a hung
// e2e_postgres_kill_test) held by a thread that does not exist there. The account is switched by
// util-linux's setpriv (Debian: essential), so the child does nothing but exec.
namespace {

// setpriv's prefix that runs the rest of argv as `run_as`, and (`pdeathsig`) has it sent
// SIGTERM when the calling thread's process ends.
common::StatusOr<std::vector<std::string>> AsAccount(const std::vector<std::string>& argv,
                                                     const std::optional<UserId>& run_as,
                                                     bool pdeathsig = false) {
  constexpr const char* kSetpriv = "/usr/bin/setpriv";
  std::vector<std::string> full;
  if (run_as || pdeathsig) {
    if (access(kSetpriv, X_OK) != 0) {
      return common::FailedPrecondition(
          std::string("starting the database's processes needs ") + kSetpriv +
          " (Debian's util-linux): install it" +
          (run_as ? ", or start NavMark as the '" + run_as->name + "' account" : ""));
    }
    full = {kSetpriv};
    if (run_as) {
      full.insert(full.end(), {"--reuid=" + std::to_string(run_as->uid),
                               "--regid=" + std::to_string(run_as->gid), "--clear-groups"});
    }
    // setpriv sets it after the account switch (which clears it), so it holds for the program.
    if (pdeathsig) full.insert(full.end(), {"--pdeathsig", "TERM"});
    full.push_back("--");
  }
  full.insert(full.end(), argv.begin(), argv.end());
  return full;
}

}  // namespace

common::StatusOr<pid_t> SpawnDaemon(const std::vector<std::string>& argv,
                                    const std::optional<UserId>& run_as, const std::string& cwd,
                                    const std::string& log, bool end_with_caller) {
  if (argv.empty()) return common::InvalidArgument("SpawnDaemon needs a program");
  NAVMARK_ASSIGN_OR_RETURN(auto full, AsAccount(argv, run_as, end_with_caller));
  std::vector<char*> args;
  for (const auto& a : full) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  std::vector<std::string> env_text;
  for (char** e = environ; *e; ++e) {
    if (std::strncmp(*e, "HOME=", 5) != 0) env_text.emplace_back(*e);
  }
  env_text.push_back("HOME=" + cwd);
  std::vector<char*> env;
  for (auto& e : env_text) env.push_back(e.data());
  env.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0640);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  posix_spawn_file_actions_addchdir_np(&actions, cwd.c_str());
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSID);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, args[0], &actions, &attr, args.data(), env.data());
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) return common::Internal("cannot start " + argv[0] + ": " + strerror(rc));
  return pid;
}

bool IsAlive(pid_t pid) {
  if (pid <= 0) return false;
  int status = 0;
  const pid_t r = waitpid(pid, &status, WNOHANG);
  if (r == pid) return false;  // our child, and it has exited
  if (r == 0) return true;     // our child, running
  return kill(pid, 0) == 0 || errno == EPERM;
}

common::StatusOr<ProcessResult> RunProcess(const std::vector<std::string>& argv,
                                           const std::optional<UserId>& run_as,
                                           const std::string& cwd) {
  if (argv.empty()) return common::InvalidArgument("RunProcess needs a program");
  NAVMARK_ASSIGN_OR_RETURN(auto full, AsAccount(argv, run_as));
  std::vector<char*> args;
  for (const auto& a : full) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) return common::Internal(std::string("pipe: ") + strerror(errno));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, fds[1], 1);
  posix_spawn_file_actions_adddup2(&actions, fds[1], 2);
  posix_spawn_file_actions_addchdir_np(&actions, cwd.c_str());
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    close(fds[0]);
    close(fds[1]);
    return common::Internal("cannot run " + full[0] + " in " + cwd + ": " + strerror(rc));
  }
  close(fds[1]);
  ProcessResult result;
  char buf[4096];
  for (;;) {
    ssize_t n = read(fds[0], buf, sizeof buf);
    if (n > 0) {
      result.output.append(buf, static_cast<size_t>(n));
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else {
      break;
    }
  }
  close(fds[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

}  // namespace navmark::server::embedded
