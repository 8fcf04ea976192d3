// navmark: the command-line front end (DESIGN.md "Command line").
#include <cstdio>

#include "cli/commands.h"
#include "common/log.h"

int main(int argc, char** argv) {
  using namespace navmark::cli;
  CLI::App app{
      "NavMark: a landmark database for vision navigation of aircraft without GPS.\n"
      "\n"
      "Examples:\n"
      "  navmark db start                       start the embedded PostGIS cluster\n"
      "  navmark ingest ortho.tif --dem dem.tif turn an orthoimage into landmarks\n"
      "  navmark db summary                     what the database holds\n"
      "  navmark sim ortho.tif --out flight     render a simulated flight\n"
      "  navmark world --source a.tif --out w.tif  build a large test world\n"
      "  navmark locate flight --out run        fine tracking over a flight, from the cache\n"
      "  navmark upload run/flight.journal --token-file t   post-flight upload\n"
      "  navmark eval flight --run run          metrics and plots of a run",
      "navmark"};
  app.require_subcommand(1);
  GlobalFlags g;
  Action action;
  app.add_option("--home", g.home,
                 "folder of the embedded database (default: $NAVMARK_HOME, else .navmark in the "
                 "checkout the program was built in)");
  app.add_flag("-v,--verbose", g.verbose, "log what happens (structured lines on stderr)");
  RegisterDb(app, g, action);
  RegisterIngest(app, g, action);
  RegisterCache(app, g, action);
  RegisterSim(app, g, action);
  RegisterWorld(app, g, action);
  RegisterEval(app, g, action);
  RegisterLocate(app, g, action);
  RegisterUpload(app, g, action);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (g.verbose) navmark::common::log::SetLevel(navmark::common::log::Level::kInfo);
  return action ? action() : 0;
}
