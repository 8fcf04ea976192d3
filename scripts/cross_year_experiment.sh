#!/usr/bin/env bash
# Fine tracking across years (issue: database from 2009 and/or 2012, flight from 2014), each
# remedy measured against the plain pipeline on the same flight, with the navmark tools:
#   plain       BRISK on band 1 (NAIP labels no R,G,B bands: band 1 is red), database from DB_IMAGE
#   nir         BRISK on the near-infrared band (band 4) for the database and the camera
#   akaze       AKAZE (MLDB) instead of BRISK
#   multi-year  BRISK, database from DB_IMAGE and EXTRA_IMAGE (two years of the same ground)
#   akaze-multi AKAZE with both years
# One flight (a lawnmower at 0.5 Hz with sensor change: blur, gain, noise, JPEG) rendered from
# FLIGHT_IMAGE; each configuration has its own throw-away embedded PostGIS, server and cache.
# Prints fixes and errors per configuration (navmark eval).
#
# Usage: scripts/cross_year_experiment.sh DB_IMAGE EXTRA_IMAGE FLIGHT_IMAGE [--terrain-height M] [OUT_DIR]
#   e.g. scripts/cross_year_experiment.sh naip_2012.tif naip_2009.tif naip_2014.tif --terrain-height 480
set -euo pipefail
source "$(dirname "$0")/experiment_lib.sh"
experiment_options "db_image extra_image flight_image" "$@"
experiment_out "${rest[0]:-$root/.navmark/cross-year-experiment}"
cd "$out"
sim=("${terrain[@]}" --agl 1500 --image-size 640x480 --fx 375 --rate 0.5 --blur 0.7 --noise 2
  --gain 1.1 --jpeg 90 --pattern lawnmower --heading 90 --length 3000 --width 1400
  --spacing 1400 --speed 50 --seed 14 -q)
"$navmark" sim "$flight_image" "${sim[@]}" --out flight >/dev/null
"$navmark" sim "$flight_image" "${sim[@]}" --band 4 --out flight-nir >/dev/null
bbox=$("$navmark" sim "$db_image" --print-bbox)
runs=()
# run NAME FLIGHT DETECTOR BAND IMAGE...
run() {
  local name=$1 flight=$2 detector=$3 band=$4
  shift 4
  mkdir -p "$out/$name"
  start_stack "$name" "$out/$name"
  local bandflag=()
  [[ $band != auto ]] && bandflag=(--band "$band")
  for image in "$@"; do
    "$navmark" ingest "$image" "${terrain[@]}" --detector "$detector" "${bandflag[@]}" -q >/dev/null
  done
  start_server "$name" "$out/$name"
  "$navmark" preload "${link[@]}" --bbox "$bbox" --cache "$out/$name/cache" --zoom 15 --kind "$detector" >/dev/null 2>>"$out/preload.log"
  echo "$name: $("$navmark" locate "$flight" --cache "$out/$name/cache" --kind "$detector" \
    --out "$out/$name/run" --label "$name" -q | head -n 1)"
  stop_stack
  runs+=(--run "$out/$name/run")
}
run plain flight brisk auto "$db_image"
run nir flight-nir brisk 4 "$db_image"
run akaze flight akaze auto "$db_image"
run multi-year flight brisk auto "$db_image" "$extra_image"
run akaze-multi flight akaze auto "$db_image" "$extra_image"
# The NIR run's frames are another rendering of the same poses: one evaluation covers all.
"$navmark" eval flight "${runs[@]}" --out report --no-plots | sed -n '/^| run /,/^$/p' | head -n 8
echo "report: $out/report/report.md"
