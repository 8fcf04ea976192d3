#include "server/embedded/account.h"

#include <sys/stat.h>
#include <unistd.h>

#include "common/log.h"
#include "digest/sha256.h"

namespace navmark::server::embedded {
namespace fs = std::filesystem;

namespace {

// Unix socket paths are limited to 107 bytes (sun_path).
constexpr size_t kMaxSocketPath = 100;

// Whether `user` may traverse every directory from / down to `dir`.
bool CanTraverse(const fs::path& dir, const UserId& user) {
  fs::path p;
  for (const auto& part : fs::absolute(dir)) {
    p /= part;
    struct stat st {};
    if (stat(p.c_str(), &st) != 0) return true;  // does not exist yet: we will create it
    mode_t need = st.st_uid == user.uid ? S_IXUSR : (st.st_gid == user.gid ? S_IXGRP : S_IXOTH);
    if ((st.st_mode & need) == 0) return false;
  }
  return true;
}

}  // namespace

common::StatusOr<Placement> PlaceForServerAccount(const fs::path& wanted) {
  Placement p;
  p.root = fs::absolute(wanted).lexically_normal();
  if (geteuid() != 0) return p;
  auto pg = LookupUser("postgres");
  if (!pg.ok()) {
    return common::FailedPrecondition(
        "running as root, but PostgreSQL refuses to run as root and there is no 'postgres' "
        "account to run it as: install postgresql-15 (scripts/setup.sh) or run as a normal user");
  }
  p.run_as = *pg;
  if (!CanTraverse(p.root.parent_path(), *pg)) {
    // E.g. a checkout under /root (mode 700): the server account cannot reach it.
    const fs::path fallback = fs::temp_directory_path() /
                              ("navmark-db-" + digest::Sha256Hex(p.root.string()).substr(0, 12));
    common::log::Warn("db.cluster_relocated",
                      {{"wanted", p.root.string()},
                       {"using", fallback.string()},
                       {"why", "the postgres account cannot enter a parent folder"}});
    p.root = fallback;
  }
  return p;
}

common::Status ChownTree(const fs::path& root, const UserId& user) {
  if (chown(root.c_str(), user.uid, user.gid) != 0) {
    return common::Internal("cannot give " + root.string() + " to the '" + user.name + "' account");
  }
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(root, ec);
       it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (lchown(it->path().c_str(), user.uid, user.gid) != 0) {
      return common::Internal("cannot give " + it->path().string() + " to '" + user.name + "'");
    }
  }
  return common::OkStatus();
}

std::string FindPgBinDir() {
  if (const char* env = std::getenv("NAVMARK_PG_BINDIR"); env && *env) return env;
  std::string best;
  int best_version = -1;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/usr/lib/postgresql", ec)) {
    const std::string name = entry.path().filename().string();
    int version = std::atoi(name.c_str());
    if (version > best_version && fs::exists(entry.path() / "bin" / "pg_ctl")) {
      best_version = version;
      best = (entry.path() / "bin").string();
    }
  }
  return best;
}

std::string QuoteConnValue(const std::string& v) {
  std::string out = "'";
  for (char c : v) {
    if (c == '\'' || c == '\\') out.push_back('\\');
    out.push_back(c);
  }
  return out + "'";
}

fs::path SocketFolderFor(const fs::path& dir) {
  if (dir.string().size() + 16 <= kMaxSocketPath) return dir;
  return fs::temp_directory_path() /
         ("navmark-sock-" + digest::Sha256Hex(dir.string()).substr(0, 12));
}

}  // namespace navmark::server::embedded
