// navmark-server's --config file (INI or TOML), parsed with the server's own flags
// (server/service/server_flags.h): any bytes give options that pass the server's checks, or a
// refusal as a CLI11 error (which main() prints as a usage error), never another exception.
#include <cstddef>
#include <cstdint>

#include "fuzz/fuzz_support.h"
#include "server/service/server_flags.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  navmark::fuzz::WriteSeedsIfAsked(
      {"db = \"host=/run/navmark port=5432 dbname=navmark\"\ntokens = \"tokens.txt\"\n"
       "listen = \"127.0.0.1:50051\"\npool = 4\nmax-k = 20000\ntile-cache-mb = 256\n"
       "tau-r0 = 0\ntau-r1 = 64\ntau-r2 = 128\ntau-max = 255\n",
       "[default]\ndb=x\ntokens=t\nverbose=true\nmax-message-bytes=1048576\n",
       "db = 'a'\ntokens = 'b'\ntls-cert = \"c.pem\"\ntls-key = \"k.pem\"\n"});
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = navmark::fuzz::ScratchDir() + "/server.ini";
  navmark::fuzz::WriteFileOrDie(path, {reinterpret_cast<const char*>(data), size});
  CLI::App app{"navmark-server", "navmark-server"};
  navmark::server::service::ServerFlags flags;
  navmark::server::service::AddServerFlags(app, flags);
  const char* argv[] = {"navmark-server", "--config", path.c_str()};
  try {
    app.parse(3, argv);
  } catch (const CLI::Error&) {
    return 0;  // refused with CLI11's message, as main() reports it
  }
  auto st = navmark::server::service::FinishServerFlags(flags);
  if (st.ok()) {
    const auto& t = flags.options.config.thresholds;
    navmark::fuzz::Check(t.Validate().ok(), "thresholds accepted that do not validate");
    navmark::fuzz::Check(flags.tile_cache_mb >= 0 && flags.options.config.tile_cache_bytes >= 0,
                         "a negative tile cache accepted");
  }
  return 0;
}
