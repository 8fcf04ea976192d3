#include "server/embedded/process.h"

#include <fcntl.h>
#include <grp.h>
#include <pwd.h>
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

common::StatusOr<ProcessResult> RunProcess(const std::vector<std::string>& argv,
                                           const std::optional<UserId>& run_as,
                                           const std::string& cwd) {
  if (argv.empty()) return common::InvalidArgument("RunProcess needs a program");
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) return common::Internal(std::string("pipe: ") + strerror(errno));
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = fork();
  if (pid < 0) return common::Internal(std::string("fork: ") + strerror(errno));
  if (pid == 0) {
    // Child: only async-signal-safe calls from here on.
    int devnull = open("/dev/null", O_RDONLY);
    if (devnull >= 0) dup2(devnull, 0);
    dup2(fds[1], 1);
    dup2(fds[1], 2);
    if (run_as) {
      if (setgroups(0, nullptr) != 0 || setgid(run_as->gid) != 0 || setuid(run_as->uid) != 0) {
        const char msg[] = "cannot switch to the database account\n";
        (void)!write(2, msg, sizeof msg - 1);
        _exit(126);
      }
    }
    if (chdir(cwd.c_str()) != 0) _exit(126);
    execv(args[0], args.data());
    const char msg[] = "cannot execute program\n";
    (void)!write(2, msg, sizeof msg - 1);
    _exit(127);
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
