#!/usr/bin/env bash
# End to end, as an operator would: start the embedded database, ingest the real Landsat
# scene and DEM that Debian's r-cran-stars ships, re-ingest (no-op), refuse bad input, survive
# a SIGKILL in the middle of an ingest with nothing half-written, stop the database.
# Then serve it: navmark-server, navmark preload (twice: the second changes nothing),
# navmark cache list / verify (with a corrupted entry) / clear; then the mission: sim,
# locate from the cache, upload (NavRank recomputed), eval; SIGTERM.
# Then calibration: a flight whose true camera differs from its nominal one, calibrate (camera
# and the template source's bias), locate --camera, and the operator's corrections apply / list
# / undo (positions restored exactly) and NavRank recompute through the server.
# Usage: cli_ingest_test.sh NAVMARK_BINARY SAMPLE_DATA_DIR NAVMARK_SERVER_BINARY
set -uo pipefail
navmark=$1
data=$2
server_bin=$3
source "$(dirname "${BASH_SOURCE[0]}")/check_lib.sh"
sample_data "$data"
home=$(mktemp -d /tmp/navmark-e2e-XXXXXX)
chmod 755 "$home"
export NAVMARK_HOME=$home
cleanup() { "$navmark" db stop >/dev/null 2>&1; [[ -n ${NAVMARK_E2E_KEEP:-} ]] || rm -rf "$home"; }
trap cleanup EXIT

out=$("$navmark" db start 2>&1)
check "db start" grep -q "embedded PostGIS running" <<<"$out"
check "db status says running" "$navmark" db status
url=$("$navmark" db url)
check "db url works with psql" psql "$url" -Atc "SELECT 1" -o /dev/null

out=$("$navmark" ingest "$tif" --dem "$dem" --date 2002-07-30 -q 2>&1)
check "ingest succeeds" grep -q "ingested .* as source #1" <<<"$out"
echo "$out"
n=$(psql "$url" -Atc "SELECT count(*) FROM landmarks")
check "landmarks stored ($n)" test "$n" -gt 100
inside=$(psql "$url" -Atc "SELECT bool_and(ST_Contains(s.footprint, l.position)) FROM landmarks l JOIN reference_sources s ON s.id = l.source_id")
check "every landmark inside the scene footprint" test "$inside" = t
out=$("$navmark" ingest "$tif" --dem "$dem" --date 2002-07-30 -q 2>&1)
check "re-ingest is a no-op" grep -q "already ingested" <<<"$out"
check "count unchanged" test "$(psql "$url" -Atc "SELECT count(*) FROM landmarks")" = "$n"

out=$("$navmark" ingest "$tif" --detector surf 2>&1)
check "SURF refused with a reason (exit 1)" test $? -eq 1
check "SURF message names the non-free module" grep -q "non-free" <<<"$out"
out=$("$navmark" ingest /no/such/file.tif 2>&1)
check "missing file is an error" grep -q "does not exist" <<<"$out"
out=$("$navmark" ingest "$tif" --band 9 2>&1)
check "missing band is an error" grep -q "band 9 does not exist" <<<"$out"

# SIGKILL mid-ingest: an upscaled copy of the scene gives the ingest something to chew on.
big=$home/big.tif
gdal_translate -q -outsize 1000% 1000% -r bilinear "$tif" "$big"
"$navmark" ingest "$big" --block-size 512 >"$home/ingest.log" 2>&1 &
pid=$!
for _ in $(seq 1 600); do
  grep -q "ingest big.tif:  *[1-9][0-9]*%" "$home/ingest.log" 2>/dev/null && break
  kill -0 $pid 2>/dev/null || break
  sleep 0.1
done
kill -9 $pid 2>/dev/null
killed=$?
wait $pid 2>/dev/null
check "ingest was killed while running" test $killed -eq 0
sleep 0.5
check "killed ingest left no source" test "$(psql "$url" -Atc "SELECT count(*) FROM reference_sources")" = 1
check "killed ingest left no landmarks" test "$(psql "$url" -Atc "SELECT count(*) FROM landmarks")" = "$n"

# Serve the store and preload the scene into an onboard cache.
printf '%s\n' "aircraft-e2e-token-01 aircraft e2e" "operator-e2e-token-01 operator e2e" >"$home/tokens"
echo "aircraft-e2e-token-01" >"$home/aircraft.token"
echo "operator-e2e-token-01" >"$home/operator.token"
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
"$server_bin" --db "$url" --tokens "$home/tokens" --listen "127.0.0.1:$port" >"$home/server.log" 2>&1 &
spid=$!
for _ in $(seq 1 100); do grep -q "listening" "$home/server.log" && break; sleep 0.1; done
check "navmark-server started" grep -q "listening on port $port" "$home/server.log"
bbox="-34.911,-8.036,-34.831,-7.956"
# The plan first: what the preload would fetch, with nothing fetched or written.
out=$("$navmark" preload --server "127.0.0.1:$port" --token-file "$home/aircraft.token" --bbox "$bbox" --cache "$home/cache" --dry-run 2>&1)
echo "$out"
plan_tiles=$(sed -n 's/^  would fetch : \([0-9,]*\) tiles.*/\1/p' <<<"$out" | tr -d ,)
plan_landmarks=$(sed -n 's/^  would fetch : [0-9,]* tiles, \([0-9,]*\) landmarks.*/\1/p' <<<"$out" | tr -d ,)
check "preload --dry-run counts every landmark of the store ($plan_landmarks of $n)" test "$plan_landmarks" = "$n"
check "preload --dry-run writes no cache folder" test ! -e "$home/cache"
out=$("$navmark" preload --server "127.0.0.1:$port" --token-file "$home/aircraft.token" --bbox "$bbox" --cache "$home/cache" 2>&1)
check "preload fetched the scene's tiles" grep -qE "fetched [1-9][0-9]*, unchanged 0, failed 0" <<<"$out"
echo "$out" | tail -3
cached=$(grep -oE "^  [0-9]+ landmarks" <<<"$out" | grep -oE "[0-9]+")
check "preloaded every landmark of the store ($cached of $n)" test "$cached" = "$n"
check "the plan named the tiles the preload fetched ($plan_tiles)" grep -q "^preloaded $plan_tiles tiles" <<<"$out"
out=$("$navmark" preload --server "127.0.0.1:$port" --token-file "$home/aircraft.token" --bbox "$bbox" --cache "$home/cache" --dry-run 2>&1)
check "after the preload, the plan fetches nothing" grep -q "would fetch : 0 tiles, 0 landmarks" <<<"$out"
check "and finds every tile current in the cache" grep -q "current     : $plan_tiles tiles already in" <<<"$out"
# The planner's coverage: every landmark when the scale window is open; a corridor's
# footprints; GIS layers that OGR opens and a PNG over the scene.
out=$("$navmark" coverage --server "127.0.0.1:$port" --token-file "$home/aircraft.token" --bbox "$bbox" \
  --image-size 480,360 --focal 240 --agl 6000 --min-scale 0 --max-scale 1e6 --out "$home/cov.gpkg" 2>&1)
echo "$out"
covered=$(sed -n 's/^  tiles     : \([0-9,]*\) landmarks in all.*/\1/p' <<<"$out" | tr -d ,)
check "coverage of an open scale window counts every landmark ($covered of $n)" test "$covered" = "$n"
check "coverage tiles layer has the plan's tiles" grep -q "Feature Count: $plan_tiles\$" <<<"$(ogrinfo -ro -so "$home/cov.gpkg" tiles 2>&1)"
out=$("$navmark" coverage --server "127.0.0.1:$port" --token-file "$home/aircraft.token" \
  --corridor "-34.905 -8.030, -34.840 -7.965" --width 3000 --image-size 480,360 --focal 240 --agl 6000 --spacing 1000 \
  --out "$home/cov.geojson" --png "$home/cov.png" --background "$tif" 2>&1)
echo "$out"
nfp=$(sed -n 's/^  corridor  : \([0-9]*\) footprints.*/\1/p' <<<"$out")
check "coverage lays a footprint every 1 km of the 10.2 km corridor and one at its end ($nfp)" test "${nfp:-0}" -eq 12
check "the footprints layer holds them" grep -q "Feature Count: $nfp\$" <<<"$(ogrinfo -ro -so "$home/cov.footprints.geojson" footprints 2>&1)"
check "coverage draws its PNG map" test -s "$home/cov.png"
out=$("$navmark" coverage --server "127.0.0.1:$port" --token-file "$home/aircraft.token" --bbox "$bbox" --agl 6000 2>&1)
check "coverage without a camera says which flags to give" grep -q "image-size W,H and --focal" <<<"$out"
out=$("$navmark" preload --server "127.0.0.1:$port" --token-file "$home/aircraft.token" --bbox "$bbox" --cache "$home/cache" 2>&1)
check "second preload changes nothing" grep -qE "fetched 0, unchanged [1-9][0-9]*, failed 0" <<<"$out"
out=$("$navmark" cache list --cache "$home/cache" 2>&1)
check "cache list shows tiles" grep -qE "^15/[0-9]+/[0-9]+ " <<<"$out"
victim=$(find "$home/cache" -name '*.tile' | head -n 1)
printf 'garbage' | dd of="$victim" bs=1 seek=100 conv=notrunc 2>/dev/null
out=$("$navmark" cache verify --cache "$home/cache" 2>&1)
check "cache verify finds the corrupt entry (exit 1)" test $? -eq 1
check "cache verify drops it" grep -q "1 corrupt dropped" <<<"$out"
out=$("$navmark" cache clear --cache "$home/cache" 2>&1)
check "cache clear" grep -q "removed" <<<"$out"
out=$("$navmark" preload --server "127.0.0.1:$port" --token-file /dev/null --bbox "$bbox" --cache "$home/cache" 2>&1)
check "preload without a token says so" grep -q "cannot read a token" <<<"$out"

# The mission: preload at zoom 13, fly over the scene with sensor change, locate on board from
# the cache alone, upload the recorder, see NavRank change, evaluate.
"$navmark" preload --server "127.0.0.1:$port" --token-file "$home/aircraft.token" --bbox "$bbox" \
  --zoom 13 --cache "$home/cache13" >/dev/null 2>&1
"$navmark" sim "$tif" --dem "$dem" --pattern racetrack --laps 1 --length 3000 --agl 6000 \
  --image-size 480x360 --fx 240 --rate 0.2 --blur 0.7 --gain 1.1 --noise 2 --jpeg 90 \
  --out "$home/flight" -q >/dev/null 2>&1
out=$("$navmark" locate "$home/flight" --cache "$home/cache13" --zoom 13 --out "$home/run" -q 2>&1)
echo "$out"
fixes=$(sed -n 's/.*: \([0-9]*\) fixes.*/\1/p' <<<"$out")
check "locate fixes most frames from the cache alone ($fixes of 34)" test "${fixes:-0}" -ge 17
check "locate writes the recorder's journal" test -s "$home/run/flight.journal"
check "and the navigation solution, a row per frame" test "$(wc -l <"$home/run/nav.csv")" -eq 35
check "nav.csv has the columns an autopilot reads" grep -q \
  "^frame,time_s,lat_deg,lon_deg,height_m,var_n_m2,var_e_m2,var_d_m2,cov_ne_m2," "$home/run/nav.csv"
check "locate says how many fixes the solution used" grep -qE "navigation solution \(nav.csv\): used [1-9][0-9]* fixes" <<<"$out"
out=$("$navmark" locate "$home/flight" --cache "$home/nocache" --out "$home/run2" 2>&1)
check "locate without a preloaded cache says what to do" grep -q "navmark preload" <<<"$out"
before=$(psql "$url" -Atc "SELECT count(*) FROM landmark_stats")
out=$("$navmark" upload "$home/run/flight.journal" --server "127.0.0.1:$port" \
  --token-file "$home/aircraft.token" -q 2>&1)
echo "$out"
check "upload sends the flight" grep -qE "sent [1-9]" <<<"$out"
check "the server recomputed NavRank" grep -qE "NavRank changed for [1-9]" <<<"$out"
after=$(psql "$url" -Atc "SELECT count(*) FROM landmark_stats")
check "landmark statistics arrived ($before -> $after)" test "$after" -gt "$before"
out=$("$navmark" upload "$home/run/flight.journal" --server "127.0.0.1:$port" \
  --token-file "$home/aircraft.token" -q 2>&1)
check "a second upload sends nothing" grep -q "sent 0" <<<"$out"
check "and changes no statistics" test "$(psql "$url" -Atc "SELECT count(*) FROM landmark_stats")" -eq "$after"
out=$("$navmark" eval "$home/flight" --run "$home/run" --out "$home/report" 2>&1)
check "eval reports the run" grep -q "| run | $fixes / 34 |" <<<"$out"
check "and its navigation solution" grep -q "## Navigation solution" <<<"$out"
check "with a figure" test -s "$home/report/nav_0_run.png"
# Wide-area search first, tracking after its confident peak.
"$navmark" locate "$home/flight" --cache "$home/cache13" --zoom 13 --out "$home/runs" --search -q \
  >/dev/null 2>&1
check "search writes a row per frame" test "$(wc -l <"$home/runs/search.csv")" -eq 35
check "and the summed posterior" test -s "$home/runs/posterior_sum.csv"
out=$("$navmark" eval "$home/flight" --run "$home/runs" --out "$home/report_s" 2>&1)
check "eval reports the search" grep -q "| runs | 34 |" <<<"$out"
check "and draws its posterior" test -s "$home/report_s/posterior_0_runs.png"
out=$("$navmark" locate "$home/flight" --cache "$home/cache13" --zoom 13 --out "$home/runx" \
  --search --search-index nearest 2>&1 || true)
check "an unknown search index is refused" grep -q "search-index" <<<"$out"
check "and leaves no run folder" test ! -e "$home/runx"
out=$("$navmark" locate "$home/flight" --cache "$home/cache13" --zoom 13 --out "$home/runx" \
  --kind sift 2>&1 || true)
check "a sift database is refused on board, saying what to use" grep -q "ingest with --detector" <<<"$out"
# Template landmarks of the same scene: served, preloaded and located as keypoints are.
out=$("$navmark" ingest "$tif" --dem "$dem" --date 2002-07-30 --detector template -q 2>&1)
check "template ingest succeeds" grep -q "ingested .* as source #" <<<"$out"
templates=$(psql "$url" -Atc "SELECT count(*) FROM landmarks WHERE descriptor_kind = 5")
check "templates are stored as their own kind ($templates)" test "$templates" -gt 100
check "each template is 32 x 32 bytes at the scene's GSD" test "$(psql "$url" -Atc \
  "SELECT count(*) FROM landmarks WHERE descriptor_kind = 5 AND (length(descriptor) <> 1024 OR abs(abs_scale_m - 32 * 28.5) > 1)")" = 0
"$navmark" preload --server "127.0.0.1:$port" --token-file "$home/aircraft.token" --bbox "$bbox" \
  --zoom 13 --kind template --cache "$home/cachet" >/dev/null 2>&1
out=$("$navmark" locate "$home/flight" --cache "$home/cachet" --zoom 13 --kind template \
  --out "$home/runt" -q 2>&1)
echo "$out"
tfixes=$(sed -n 's/.*: \([0-9]*\) fixes.*/\1/p' <<<"$out")
check "locate with templates fixes most frames ($tfixes of 34)" test "${tfixes:-0}" -ge 30
out=$("$navmark" upload "$home/runt/flight.journal" --server "127.0.0.1:$port" \
  --token-file "$home/aircraft.token" -q 2>&1)
check "the templates' statistics upload and change NavRank" grep -qE "NavRank changed for [1-9]" <<<"$out"
# The wide-area search over the template preload alone, on the channel descriptor offered
# instead of CFOG (search and tracking both correlate it).
out=$("$navmark" locate "$home/flight" --cache "$home/cachet" --zoom 13 --kind template \
  --out "$home/runts" --search --template-channels orientation 2>&1)
echo "$out"
check "the search over templates builds its map" grep -q "template search: .* map at" <<<"$out"
tsfixes=$(sed -n 's/.*: \([0-9]*\) fixes.*/\1/p' <<<"$out")
check "and, handed over, fixes most frames ($tsfixes of 34)" test "${tsfixes:-0}" -ge 30
check "search.csv says when it handed over" test "$(grep -c ',handover,' "$home/runts/search.csv")" -ge 1
check "run.json names the search's map" grep -q '"template_search"' "$home/runts/run.json"
check "run.json names the channels" grep -q '"template_channels": *"orientation"' "$home/runts/run.json"
check "run.json says how the image's noise was taken" grep -q '"image_noise": *"residuals"' "$home/runts/run.json"
check "fixes.csv gives each fix's residuals and their noise factor" python3 -c "
import csv, sys
rows = [r for r in csv.DictReader(open('$home/runts/fixes.csv')) if r['status'] == 'fix']
sys.exit(0 if rows and all(float(r['noise_scale']) > 0 and float(r['rms_px']) > 0 for r in rows) else 1)"
# Over its own year's map the flight's landmarks repeat no miss beyond their scatter: the map
# sigma the fixes carry starts at --map-sigma and falls to what the flight learned.
check "fixes.csv states the map's sigma: --map-sigma first, then learned (own year: < 1 m)" python3 -c "
import csv, sys
rows = [r for r in csv.DictReader(open('$home/runts/fixes.csv')) if r['status'] == 'fix']
s = [float(r['map_sigma_m']) for r in rows]
sys.exit(0 if len(s) > 10 and s[0] == 2.5 and 0 < s[-1] < 1.0 else 1)"
check "the summary says what the flight learned of its map" grep -qE "the map as the flight saw it: its landmarks' misses repeat by [0-9.]+ m per axis; the fixes carried 0\.[0-9]+ m" <<<"$out"
check "run.json records the map sigma per spread" grep -q '"map_sigma_per_spread": *0.3' "$home/runts/run.json"
"$navmark" locate "$home/flight" --cache "$home/cachet" --zoom 13 --kind template --out "$home/runms" \
  --map-sigma-per-spread 0 -q >/dev/null 2>&1
check "with --map-sigma-per-spread 0 every fix keeps --map-sigma" python3 -c "
import csv, sys
rows = [r for r in csv.DictReader(open('$home/runms/fixes.csv')) if r['status'] == 'fix']
sys.exit(0 if len(rows) > 10 and all(float(r['map_sigma_m']) == 2.5 for r in rows) else 1)"
# An AHRS's 2 degrees: a fix that moves the attitude more than --rematch-attitude from the INS's
# is matched again where it puts the landmarks (fixes.csv passes 2); with 0 never.
"$navmark" sim "$tif" --dem "$dem" --pattern racetrack --laps 1 --length 3000 --agl 6000 \
  --image-size 480x360 --fx 240 --rate 0.2 --blur 0.7 --gain 1.1 --noise 2 --jpeg 90 \
  --ins-attitude-sigma 2 --out "$home/flight2deg" -q >/dev/null 2>&1
"$navmark" locate "$home/flight2deg" --cache "$home/cachet" --zoom 13 --kind template \
  --out "$home/runr2" -q >/dev/null 2>&1
"$navmark" locate "$home/flight2deg" --cache "$home/cachet" --zoom 13 --kind template \
  --rematch-attitude 0 --out "$home/runr0" -q >/dev/null 2>&1
check "with the INS 2 degrees off frames are matched twice, none with --rematch-attitude 0" python3 -c "
import csv, sys
p2 = [int(r['passes']) for r in csv.DictReader(open('$home/runr2/fixes.csv')) if r['status'] == 'fix']
p0 = [int(r['passes']) for r in csv.DictReader(open('$home/runr0/fixes.csv')) if r['status'] == 'fix']
print('matched twice', p2.count(2), 'of', len(p2), 'and', p0.count(2), 'of', len(p0))
sys.exit(0 if len(p2) > 10 and p2.count(2) >= 1 and len(p0) > 10 and set(p0) == {1} else 1)"
check "run.json records --rematch-attitude" grep -q '"rematch_attitude_deg": *0' "$home/runr0/run.json"
# The navigation solution's sigma takes the learned offset too; its position does not change.
"$navmark" locate "$home/flight" --cache "$home/cachet" --zoom 13 --kind template --out "$home/runml" \
  -q >/dev/null 2>&1
check "over its own year's map the solution's sigma is the learned one's, smaller; its position the same" python3 -c "
import csv, sys
a = list(csv.DictReader(open('$home/runml/nav.csv')))
b = list(csv.DictReader(open('$home/runms/nav.csv')))
same = len(a) == len(b) > 10 and all(x['lat_deg'] == y['lat_deg'] and x['lon_deg'] == y['lon_deg'] for x, y in zip(a, b))
va, vb = float(a[-1]['var_n_m2']), float(b[-1]['var_n_m2'])
print('last var_n', va, 'against', vb)
sys.exit(0 if same and 0 < va < vb else 1)"
out=$("$navmark" locate "$home/flight" --cache "$home/cachet" --kind template --out "$home/runx" \
  --image-noise guessed 2>&1 || true)
check "an unknown way to take the image's noise is refused, naming the choices" grep -q "residuals" <<<"$out"
out=$("$navmark" locate "$home/flight" --cache "$home/cachet" --kind template --out "$home/runx" \
  --template-channels hog 2>&1 || true)
check "an unknown channel descriptor is refused, naming the choices" grep -q "cfog" <<<"$out"
out=$("$navmark" eval "$home/flight" --run "$home/runts" --out "$home/report_ts" 2>&1)
check "eval counts the handovers" grep -qE "runts: [1-9] handover\(s\), 0 of them at a wrong cell" <<<"$out"

# A calibration flight: the true camera (which renders) differs from the nominal (believed) one.
"$navmark" sim "$tif" --dem "$dem" --pattern racetrack --laps 1 --length 3000 --agl 6000 \
  --image-size 480x360 --fx 240 --rate 0.2 --true-mount-error 0.8,-0.8,0.5 --true-focal-error 0.02 \
  --true-principal-point-error 5,-5 --seed 5 --out "$home/calflight" -q >/dev/null 2>&1
check "the flight records the nominal camera beside the true one" python3 -c "
import json, sys
j = json.load(open('$home/calflight/flight.json'))
sys.exit(0 if j['nominal_camera']['fx'] == 240 and abs(j['camera']['fx'] - 244.8) < 1e-9 else 1)"
out=$("$navmark" locate "$home/calflight" --cache "$home/cachet" --zoom 13 --kind template \
  --out "$home/runcal-nominal" -q 2>&1)
nominal_fixes=$(sed -n 's/.*: \([0-9]*\) fixes.*/\1/p' <<<"$out")
# A camera mounted 0.3-0.4 degrees off what its file says: every frame fixes, 40 m off, each fix
# refused by the navigation solution, and the summary names the camera.
"$navmark" sim "$tif" --dem "$dem" --pattern racetrack --laps 1 --length 3000 --agl 6000 \
  --image-size 480x360 --fx 240 --rate 0.2 --true-mount-error 0.4,0.4,0.3 --seed 5 \
  --out "$home/mountflight" -q >/dev/null 2>&1
out=$("$navmark" locate "$home/mountflight" --cache "$home/cachet" --zoom 13 --kind template \
  --out "$home/runmount" -q 2>&1)
check "locate names the miscalibrated camera in its summary" \
  grep -qE "camera looks miscalibrated: run navmark calibrate. the image's roll is \+0\.[345][0-9] deg off" <<<"$out"
check "run.json records the camera check" grep -q '"camera_check": *"camera looks miscalibrated' \
  "$home/runmount/run.json"
check "the navigation solution refuses the miscalibrated camera's fixes" \
  grep -qE "used [0-4] fixes, refused (3[0-9]|2[0-9]) by its gate" <<<"$out"
out=$("$navmark" calibrate "$home/calflight" --cache "$home/cachet" --zoom 13 --kind template \
  --out "$home/cal/camera.json" -q 2>&1)
echo "$out" | tail -n 9
check "calibrate converges" grep -q "^converged after" <<<"$out"
check "calibrate estimates the focal length (true +2 %)" grep -qE "fx 244\.[0-9]+ \(\+(1\.[6-9]|2\.[0-4])[0-9]* %\)" <<<"$out"
template_source=$(psql "$url" -Atc "SELECT DISTINCT source_id FROM landmarks WHERE descriptor_kind = 5")
check "calibrate reports a bias for the template source" grep -q "bias   : source $template_source:" <<<"$out"
check "calibrate writes the camera file" grep -q '"format": "navmark-camera"' "$home/cal/camera.json"
check "calibrate writes the bias report and figures" test -s "$home/cal/camera-report/bias.csv" -a \
  -s "$home/cal/camera-report/residuals.png" -a -s "$home/cal/camera-report/bias_map.png"
out=$("$navmark" locate "$home/calflight" --cache "$home/cachet" --zoom 13 --kind template \
  --camera "$home/cal/camera.json" --out "$home/runcal" -q 2>&1)
cal_fixes=$(sed -n 's/.*: \([0-9]*\) fixes.*/\1/p' <<<"$out")
echo "$out" | grep "camera looks" || true
check "after calibration the camera check is quiet" test "$(grep -c 'camera looks miscalibrated' <<<"$out")" = 0
check "run.json says the calibrated camera is consistent" grep -q '"camera_check": *"consistent"' \
  "$home/runcal/run.json"
check "locate --camera fixes at least as many frames ($cal_fixes, nominal $nominal_fixes)" \
  test "${cal_fixes:-0}" -ge "${nominal_fixes:-99}"
out=$("$navmark" locate "$home/calflight" --cache "$home/cachet" --camera /no/such.json \
  --kind template --zoom 13 --out "$home/runbad" 2>&1)
check "a missing camera file is refused, saying what to write" grep -q "navmark calibrate" <<<"$out"
out=$("$navmark" calibrate "$home/calflight" --cache "$home/cachet" --zoom 13 --kind template \
  --frames 3 --out "$home/cal/short.json" -q 2>&1)
check "a calibration flight too short is refused" grep -q "too short" <<<"$out"

# The operator's corrections through the server: one source's landmarks, undone exactly.
positions() { psql "$url" -Atc "SELECT md5(string_agg(id || ':' || encode(ST_AsEWKB(position), 'hex') || ':' || base_tile, ',' ORDER BY id)) FROM landmarks"; }
before=$(positions)
ops=(--server "127.0.0.1:$port" --token-file "$home/operator.token")
out=$("$navmark" corrections apply --source "$template_source" --bias 1.5,-2,0.5 --origin "e2e calibration" \
  --server "127.0.0.1:$port" --token-file "$home/aircraft.token" 2>&1)
check "an aircraft token cannot apply a correction" grep -q "operator token" <<<"$out"
out=$("$navmark" corrections apply --source "$template_source" --bias 1.5,-2,0.5 --origin "e2e calibration" "${ops[@]}" 2>&1)
check "corrections apply moves exactly the source's landmarks" grep -q "moved $templates landmarks" <<<"$out"
check "only the template source moved" test "$(psql "$url" -Atc "SELECT count(*) FROM correction_landmarks c JOIN landmarks l ON l.id = c.landmark_id WHERE l.source_id <> $template_source")" = 0
out=$("$navmark" corrections list "${ops[@]}" 2>&1)
check "corrections list shows it in force" grep -qE "^ +1 .* in force .* e2e calibration" <<<"$out"
out=$("$navmark" corrections undo 1 "${ops[@]}" 2>&1)
check "corrections undo" grep -q "undid correction 1" <<<"$out"
check "undo restores every position bit for bit" test "$(positions)" = "$before"
out=$("$navmark" corrections undo 1 "${ops[@]}" 2>&1)
check "a second undo is refused" grep -q "already undone" <<<"$out"
zero_before=$(psql "$url" -Atc "SELECT count(*) FROM landmarks WHERE navrank = 0")
# Five ranks spoiled behind the store's back: recompute --all puts them right.
spoiled=$(psql "$url" -Atqc "WITH s AS (SELECT id FROM landmarks WHERE navrank > 0 ORDER BY id LIMIT 5) UPDATE landmarks l SET navrank = 0 FROM s WHERE s.id = l.id RETURNING l.id" | wc -l)
out=$("$navmark" navrank recompute --all "${ops[@]}" 2>&1)
echo "$out"
check "navrank recompute --all through the server mends the $spoiled spoiled ranks" \
  grep -qE "NavRank recomputed: $spoiled landmarks changed rank" <<<"$out"
check "no landmark is left at the spoiled rank" test "$(psql "$url" -Atc "SELECT count(*) FROM landmarks WHERE navrank = 0")" = "$zero_before"
kill -TERM $spid
wait $spid
check "navmark-server stops on SIGTERM with exit 0" test $? -eq 0

out=$("$navmark" db summary --db "$url" 2>&1)
check "summary through an explicit --db connection string" grep -q "sources   : 2" <<<"$out"
out=$("$navmark" db summary --db "host=/nonexistent dbname=x" 2>&1)
check "unreachable --db says what to do" grep -q "cannot connect to PostgreSQL" <<<"$out"
out=$("$navmark" db summary 2>&1)
check "summary lists the source" grep -q "L7_ETMs.tif" <<<"$out"
total=$((n + templates))
# Grouped by thousands with commas, whatever the locale.
grouped=$(sed ':a;s/\B[0-9]\{3\}\>/,&/;ta' <<<"$total")
check "summary counts the landmarks" grep -q "landmarks : $grouped in" <<<"$out"
check "summary gives each source its density" grep -qE "landmarks over [0-9.]+ km2: [0-9]+ per km2" <<<"$out"
check "summary gives each source its NavRank histogram" grep -q "NavRank by 32s" <<<"$out"
check "summary gives the date the image was taken" grep -q "imaged 2002-07-30" <<<"$out"
# The store in GIS: OGR's PostgreSQL driver sees the raw table and the view with human columns.
layers=$(ogrinfo -ro -q "PG:$url" 2>&1)
check "ogrinfo lists the landmarks table and the landmarks_gis view" \
  grep -qE "landmarks_gis \(Point\)" <<<"$layers"
gis=$(ogrinfo -ro -so "PG:$url" landmarks_gis 2>&1)
echo "$gis" | head -n 12
check "ogrinfo counts every landmark in landmarks_gis ($total)" grep -q "Feature Count: $total\$" <<<"$gis"
check "landmarks_gis is in WGS 84 with its NavRank column" grep -q "navrank: Integer" <<<"$gis"
# Two template sources of the same ground, the second registered 4 m north and 3 m west of the
# first: compare-sources measures that and keeps it.
out=$("$navmark" db compare-sources 2>&1)
check "compare-sources with one template source says there is nothing to compare" \
  grep -q "no two template sources overlap" <<<"$out"
"$navmark" ingest "$tif" --dem "$dem" --detector template --offset-ned 4,-3,0 -q >/dev/null 2>&1
shifted=$(psql "$url" -Atc "SELECT max(id) FROM reference_sources")
out=$("$navmark" db compare-sources 2>&1)
echo "$out" | tail -n 7
check "compare-sources measures the second template source's registration against the first" \
  grep -qE "^  $template_source +$shifted +\+(3\.[6-9]|4\.[0-4])[0-9] +-(2\.[6-9]|3\.[0-4])[0-9] " <<<"$out"
check "compare-sources keeps the pair's offset in the store" test "$(psql "$url" -Atc \
  "SELECT count(*) FROM source_offsets WHERE source_a = $template_source AND source_b = $shifted AND abs(offset_north_m - 4) < 0.4")" = 1
check "compare-sources places each source half the pair's offset from their consensus" \
  grep -qE "^  $shifted +\+(1\.[89]|2\.[01])[0-9] +-1\.[3-6][0-9] " <<<"$out"
out=$("$navmark" db compare-sources --samples 0 2>&1 || true)
check "compare-sources refuses zero samples" grep -q "samples" <<<"$out"
"$navmark" db stop >/dev/null
"$navmark" db status >/dev/null
check "db status exits 3 when stopped" test $? -eq 3

echo "$pass passed, $fail failed"
test "$fail" -eq 0
