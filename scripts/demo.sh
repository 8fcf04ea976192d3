#!/usr/bin/env bash
# The main job, end to end on a fresh machine: install, build, start the embedded PostGIS in
# .navmark/ of this checkout, ingest an orthoimage, print what the database holds, and render a
# short simulated flight over the same image into .navmark/flights/demo.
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
echo
# A simulated flight over the ingested image (on its DEM when one was given), with sensor
# change: blur, read-out noise and JPEG. Wide-area search and fine tracking will locate it.
raster=$1
shift
sim_terrain=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --dem | --terrain-height) sim_terrain+=("$1" "$2"); shift 2 ;;
    *) shift ;;
  esac
done
"$navmark" sim "$raster" "${sim_terrain[@]}" --pattern racetrack --laps 1 --agl 1500 --fov 40 \
  --rate 0.5 --frames 30 --blur 0.8 --noise 2 --jpeg 90 --out "$root/.navmark/flights/demo" \
  --overwrite -q
