#!/usr/bin/env bash
# End to end, as a test engineer would: build a world from Debian's real Landsat scene, fly a
# racetrack over the scene on its DEM, replay that flight's trajectory from its own poses.csv,
# evaluate a run that reports the truth, and refuse bad input without leaving anything behind.
# Usage: cli_sim_test.sh NAVMARK_BINARY SAMPLE_DATA_DIR
set -uo pipefail
navmark=$(realpath "$1")
data=$(realpath "$2")
source "$(dirname "${BASH_SOURCE[0]}")/check_lib.sh"
sample_data "$data"
work=$(mktemp -d /tmp/navmark-sim-e2e-XXXXXX)
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1

# A world: 6 x 5 km at 10 m from the Landsat texture.
out=$("$navmark" world --source "$tif" --size 6x5 --gsd 10 --patch 800 --out world.tif -q 2>&1)
check "world is written" test -s world.tif
check "world reports its size" grep -q "600 x 500 px at 10.00 m" <<<"$out"
check "world leaves no partial file" test -z "$(ls | grep partial)"

# A flight over the real scene and DEM.
out=$("$navmark" sim "$tif" --dem "$dem" --pattern racetrack --length 2000 --laps 1 --agl 1500 \
  --fov 40 --image-size 320x240 --rate 0.2 --frames 8 --blur 0.8 --noise 2 --jpeg 90 \
  --out flight -q 2>&1)
echo "$out"
check "sim writes a flight" grep -q "flight written to flight" <<<"$out"
check "flight.json" grep -q '"format": "navmark-flight"' flight/flight.json
check "poses.csv has a header and 8 frames" test "$(wc -l <flight/poses.csv)" -eq 9
check "8 frames rendered" test "$(ls flight/frames | wc -l)" -eq 8
check "sources included" test -s "flight/sources/L7_ETMs.tif"
check "terrain is the DEM" grep -q '"kind": "dem"' flight/flight.json

# Replaying the trajectory from the CSV flies the same truth.
"$navmark" sim "$tif" --dem "$dem" --pattern csv --trajectory flight/poses.csv --rate 0.2 \
  --image-size 320x240 --fov 40 --out replay -q --no-sources >/dev/null 2>&1
check "replay written" test -s replay/poses.csv
same=$(paste -d, <(cut -d, -f5,6,7 flight/poses.csv) <(cut -d, -f5,6,7 replay/poses.csv) |
  awk -F, 'NR > 1 { d = ($1 - $4) ^ 2 + ($2 - $5) ^ 2; if (d > 1e-18 || ($3 - $6) ^ 2 > 1e-10) bad++ }
           END { print bad + 0 }')
check "replayed truth equals the original" test "$same" -eq 0

# A run that reports the truth: zero error, every frame fixed.
mkdir -p run
awk -F, 'NR == 1 { print "frame,time_s,status,reason,mode,lat_deg,lon_deg,height_m,roll_deg,pitch_deg,yaw_deg,var_n_m2,var_e_m2,var_d_m2,inliers,candidates,extract_ms,match_ms,ransac_ms,refine_ms"; next }
         { print $1 "," $3 ",fix,,6dof," $5 "," $6 "," $7 ",0,0,0,1,1,1,50,100,1,1,1,1" }' \
  flight/poses.csv >run/fixes.csv
out=$("$navmark" eval flight --run run --out report 2>&1)
check "eval reports every frame fixed" grep -q "| run | 8 / 8 | 100.0 %" <<<"$out"
check "eval error is zero" grep -q "| 0.00 / 0.00 / 0.00 | 0.00 / 0.00 / 0.00 | 0.00 / 0.00 / 0.00 |" <<<"$out"
check "eval writes figures" test -s report/error_timeseries.png -a -s report/error_map_0_run.png
check "eval writes metrics.csv" test "$(wc -l <report/metrics.csv)" -eq 2

# Bad input: clear errors, nothing written.
out=$("$navmark" sim missing.tif --out bad1 2>&1)
check "missing orthoimage is an error" test $? -ne 0
check "it says so" grep -q "does not exist" <<<"$out"
check "no folder for a failed flight" test ! -e bad1
out=$("$navmark" sim "$tif" --pattern lawnmower --spacing 50 --out bad2 2>&1)
check "impossible lawnmower is refused" grep -q "tighter than a U-turn" <<<"$out"
check "nothing left of it" test -z "$(ls | grep bad2)"
out=$("$navmark" sim "$tif" --out flight --frames 1 2>&1)
check "existing flight is not overwritten" grep -q "already exists" <<<"$out"
check "the old flight is intact" test "$(ls flight/frames | wc -l)" -eq 8
out=$("$navmark" eval flight --run nowhere 2>&1)
check "eval of a missing run is an error" grep -q "does not exist" <<<"$out"

echo "$pass passed, $fail failed"
test "$fail" -eq 0
