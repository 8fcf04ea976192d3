// The account a database server runs as and the folder it can reach: PostgreSQL (and Patroni,
// which starts it) refuses root, so a NavMark started as root runs them as `postgres`.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "server/embedded/process.h"

namespace navmark::server::embedded {

struct Placement {
  std::optional<UserId> run_as;  // set when NavMark runs as root
  std::filesystem::path root;    // `wanted`, or a folder under /tmp the account can enter
};

// As root: the `postgres` account, and `wanted` unless that account cannot enter one of its
// parent folders (a checkout under /root), in which case a folder named after `wanted` in the
// temporary directory. Otherwise: no account switch, `wanted` as is.
common::StatusOr<Placement> PlaceForServerAccount(const std::filesystem::path& wanted);

// Gives `root` and everything under it to `user`.
common::Status ChownTree(const std::filesystem::path& root, const UserId& user);

// The PostgreSQL server programs' folder: NAVMARK_PG_BINDIR, else the newest
// /usr/lib/postgresql/*/bin holding pg_ctl; empty when there is none.
std::string FindPgBinDir();

// A value quoted for a libpq key=value connection string.
std::string QuoteConnValue(const std::string& v);

// A unix socket folder for `dir` that fits sun_path (107 bytes) with a socket name appended:
// `dir` itself, or a folder named after it in the temporary directory.
std::filesystem::path SocketFolderFor(const std::filesystem::path& dir);

}  // namespace navmark::server::embedded
