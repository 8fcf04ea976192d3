#!/usr/bin/env bash
# The NavRank experiment of the dissertation's §3.5.3 (Figures 15-16), with the navmark tools:
# a database from DB_IMAGE; three training flights over FLIGHT_IMAGE (an east-west line, a
# north-south line, a racetrack), each located from the cache and uploaded so the server
# learns NavRank; then a fourth flight (a lawnmower) located against three landmark lists:
#   L0  every landmark
#   L1  NavRank > tau_r2 (127): landmarks that were inliers before
#   L2  the top 10 % by NavRank
#   L3  the top 10 % by NavRank of each tile (the tile query's k: every tile keeps its best,
#       so ground the training flights never saw keeps landmarks too)
# and the evaluation of the fourth flight against each (fixes, errors), as report.md.
#
# Usage: scripts/navrank_experiment.sh DB_IMAGE FLIGHT_IMAGE [--terrain-height M] [--band N]
#          [--ingest "INGEST_FLAGS"] [OUT_DIR]
#   e.g. scripts/navrank_experiment.sh naip_2012.tif naip_2014.tif --terrain-height 480
# --band N builds the database from band N and renders the flights in it (a camera of that
# band; band 4 of NAIP is near-infrared, which lasts across years); --ingest passes flags to
# navmark ingest (density: "--detector-threshold 10 --max-per-tile 1500"). Flights render with
# sensor change (blur, gain, read-out noise, JPEG). Needs a build (scripts/build.sh); starts
# its own throw-away embedded PostGIS and server.
set -euo pipefail
source "$(dirname "$0")/experiment_lib.sh"
experiment_options "db_image flight_image" "$@"
experiment_out "${rest[0]:-$root/.navmark/navrank-experiment}"
serve experiment "$db_image"
sim=("${terrain[@]}" "${band[@]}" --agl 1500 --image-size 640x480 --fx 375 --rate 0.5 --blur 0.7 --noise 2
  --gain 1.1 --jpeg 90 -q)
cd "$out"
"$navmark" sim "$flight_image" "${sim[@]}" --out f1 --pattern line --heading 90 --length 3500 --seed 11 >/dev/null
"$navmark" sim "$flight_image" "${sim[@]}" --out f2 --pattern line --heading 0 --length 2600 --seed 12 >/dev/null
"$navmark" sim "$flight_image" "${sim[@]}" --out f3 --pattern racetrack --length 2000 --heading 45 --seed 13 >/dev/null
"$navmark" sim "$flight_image" "${sim[@]}" --out f4 --pattern lawnmower --heading 90 --length 3000 \
  --width 1400 --spacing 1400 --speed 50 --seed 14 >/dev/null
"$navmark" preload "${link[@]}" --bbox "$bbox" --cache c0 --zoom 15 >"$out/preload_c0.txt" 2>>"$out/preload.log"
tiles=$(sed -n 's/^preloaded \([0-9]*\) tiles.*/\1/p' "$out/preload_c0.txt")
total=$(sed -n 's/^ *\([0-9]*\) landmarks,.*/\1/p' "$out/preload_c0.txt")
for f in f1 f2 f3; do
  echo "training flight $f: $("$navmark" locate $f --cache c0 --out train_$f -q | head -n 1)"
  "$navmark" upload train_$f/flight.journal "${link[@]}" -q | tail -n 1
done
t2=$(psql "$url" -Atc "SELECT percentile_disc(0.9) WITHIN GROUP (ORDER BY navrank) FROM landmarks")
psql "$url" -Atc "SELECT 'lists: L0 ' || count(*) || ', L1 (NavRank > 127) ' ||
  count(*) FILTER (WHERE navrank > 127) || ', L2 (NavRank >= $t2) ' ||
  count(*) FILTER (WHERE navrank >= $t2) FROM landmarks"
"$navmark" preload "${link[@]}" --bbox "$bbox" --cache c1 --zoom 15 --min-navrank 128 >/dev/null 2>>"$out/preload.log"
"$navmark" preload "${link[@]}" --bbox "$bbox" --cache c2 --zoom 15 --min-navrank "$t2" >/dev/null 2>>"$out/preload.log"
# L3's k: a tenth of the landmarks of an average tile.
k3=$(((total + 10 * tiles - 1) / (10 * tiles)))
echo "L3: the best $k3 of each of $tiles tiles"
"$navmark" preload "${link[@]}" --bbox "$bbox" --cache c3 --zoom 15 -k "$k3" >/dev/null 2>>"$out/preload.log"
"$navmark" locate f4 --cache c0 --out L0 -q | head -n 1
"$navmark" locate f4 --cache c1 --out L1 --min-navrank 128 -q | head -n 1
"$navmark" locate f4 --cache c2 --out L2 --min-navrank "$t2" -q | head -n 1
"$navmark" locate f4 --cache c3 --out L3 -k "$k3" --frame-landmarks 10000 -q | head -n 1
"$navmark" eval f4 --run L0 --run L1 --run L2 --run L3 --out report | sed -n '/^| run /,/^$/p'
echo "report: $out/report/report.md"
