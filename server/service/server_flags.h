// navmark-server's command line and --config file (INI or TOML, `key = value`): every flag, its
// default, and the checks beyond its type. main() and the config fuzzer (fuzz/) share it.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "common/status.h"
#include "server/service/server_builder.h"

namespace navmark::server::service {

struct ServerFlags {
  ServerOptions options;
  std::string tokens_file;
  bool verbose = false;
  int64_t tile_cache_mb = ServiceConfig{}.tile_cache_bytes >> 20;
};

// Adds every flag (and --config) to `app`, bound to `flags`, which must outlive the parse.
void AddServerFlags(CLI::App& app, ServerFlags& flags);
// After a parse: derived settings, and what the types alone do not check (NavRank thresholds).
common::Status FinishServerFlags(ServerFlags& flags);

}  // namespace navmark::server::service
