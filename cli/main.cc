// navmark: the command-line front end (DESIGN.md "Command line").
#include "cli/commands.h"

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
      "  navmark eval flight --run run          metrics and plots of a run\n"
      "  navmark calibrate flight --out cam.json   camera and source bias from a calibration "
      "flight\n"
      "  navmark corrections list --token-file t   position corrections (operator)\n"
      "  navmark coverage --token-file t --corridor ... --agl 1500 --png c.png   blind spots\n"
      "\n"
      "The aircraft's commands (preload, cache, locate, upload) are also in navmark-onboard,\n"
      "which links no database, GDAL or simulator.",
      "navmark"};
  app.require_subcommand(1);
  GlobalFlags g;
  Action action;
  app.add_option("--home", g.home,
                 "folder of the embedded database (default: $NAVMARK_HOME, else .navmark in the "
                 "checkout the program was built in)");
  for (Register r : {RegisterDb, RegisterIngest, RegisterCache, RegisterSim, RegisterWorld,
                     RegisterEval, RegisterLocate, RegisterUpload, RegisterFly, RegisterReplay,
                     RegisterCalibrate, RegisterMaintenance, RegisterCoverage}) {
    r(app, g, action);
  }
  return Run(app, g, action, argc, argv);
}
