// navmark-server: the NavMark ground service (gRPC over the PostGIS landmark store).
#include <signal.h>

#include <CLI/CLI.hpp>
#include <cstdio>

#include "common/log.h"
#include "server/service/heap_tuning.h"
#include "server/service/server_builder.h"
#include "server/service/server_flags.h"
#include "server/store/migrations.h"

int main(int argc, char** argv) {
  using namespace navmark::server::service;
  CLI::App app{
      "navmark-server: serves tiles of landmarks, takes post-flight observation uploads and "
      "recomputes NavRank, over gRPC (health service and reflection included).\n\n"
      "Example:\n"
      "  navmark-server --db \"$(navmark db url)\" --tokens tokens.txt --listen 127.0.0.1:50051\n"
      "tokens.txt has one `TOKEN ROLE [NAME]` per line; roles planner, aircraft, operator.\n"
      "Every flag may also come from --config FILE (INI or TOML, `key = value`).",
      "navmark-server"};
  ServerFlags flags;
  AddServerFlags(app, flags);
  CLI11_PARSE(app, argc, argv);
  if (flags.verbose) navmark::common::log::SetLevel(navmark::common::log::Level::kInfo);
  auto st = FinishServerFlags(flags);
  if (!st.ok()) return std::fprintf(stderr, "error: %s\n", st.message().c_str()), 1;
  ServerOptions& o = flags.options;
  auto table = TokenTable::LoadFile(flags.tokens_file);
  if (!table.ok()) return std::fprintf(stderr, "error: %s\n", table.status().message().c_str()), 1;
  o.tokens = std::move(*table);
  {
    auto conn = navmark::server::store::Connection::Open(o.db);
    if (!conn.ok()) return std::fprintf(stderr, "error: %s\n", conn.status().message().c_str()), 1;
    auto mig =
        navmark::server::store::ApplyMigrations(*conn, navmark::server::store::BuiltinMigrations());
    if (!mig.ok()) return std::fprintf(stderr, "error: %s\n", mig.status().message().c_str()), 1;
  }
  navmark::server::service::KeepFreedHeapForReuse();
  // SIGTERM and SIGINT are taken by this thread only; gRPC's threads inherit the mask.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  auto server = NavmarkServer::Start(std::move(o));
  if (!server.ok())
    return std::fprintf(stderr, "error: %s\n", server.status().message().c_str()), 1;
  std::printf("navmark-server listening on port %d\n", (*server)->port());
  std::fflush(stdout);
  int sig = 0;
  sigwait(&signals, &sig);
  navmark::common::log::Info("server.stopping", {{"signal", std::to_string(sig)}});
  // In-flight calls finish (each is one transaction: nothing is left half-applied).
  (*server)->Shutdown(std::chrono::seconds(10));
  (*server)->Wait();
  std::printf("navmark-server stopped\n");
  return 0;
}
