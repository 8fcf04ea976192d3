// navmark-onboard: the aircraft's commands alone (preload, cache, locate, upload, fly, replay).
// Links the onboard client, the flight-folder reader and the wire, and no libpq, GDAL, PROJ or
// simulator (tests/e2e/onboard_deps_test.sh checks it).
#include "cli/commands.h"

int main(int argc, char** argv) {
  using namespace navmark::cli;
  CLI::App app{
      "NavMark on board: the aircraft's side of vision navigation without GPS.\n"
      "\n"
      "Examples:\n"
      "  navmark-onboard preload --server HOST:PORT --token-file t --bbox W,S,E,N --cache c\n"
      "  navmark-onboard cache verify --cache c\n"
      "  navmark-onboard locate flight --cache c --out run [--search]\n"
      "  navmark-onboard upload run/flight.journal --server HOST:PORT --token-file t\n"
      "  navmark-onboard fly --frames /run/camera --ins 0.0.0.0:10120 --nmea pty:/tmp/gps ...",
      "navmark-onboard"};
  app.require_subcommand(1);
  GlobalFlags g;
  Action action;
  for (Register r : kAircraftCommands) r(app, g, action);
  return Run(app, g, action, argc, argv);
}
