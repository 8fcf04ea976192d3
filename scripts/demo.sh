#!/usr/bin/env bash
# The main job, end to end on a fresh machine: install, build, start the embedded PostGIS in
# .navmark/ of this checkout, ingest an orthoimage and print what the database holds.
#   scripts/demo.sh                         the Landsat 7 scene + DEM of Olinda (Debian r-cran-stars)
#   scripts/demo.sh RASTER [ingest flags]   any GDAL raster, e.g. --dem DEM.tif --detector akaze
# The cluster is stopped at the end; its data stays in .navmark/db (navmark db start resumes).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"
"$root/scripts/build.sh" release
navmark=$root/build/bin/navmark
if [[ $# -eq 0 ]]; then
  "$root/scripts/fetch-sample-data.sh"
  data=$root/.navmark/sample-data
  set -- "$data/L7_ETMs.tif" --dem "$data/olinda_dem_utm25s.tif" --date 2002-07-30
fi
"$navmark" db start
trap '"$navmark" db stop' EXIT
"$navmark" ingest "$@"
echo
"$navmark" db summary
