#!/usr/bin/env bash
# The main job, end to end on a fresh machine, on the embedded default:
#   install and build; start the embedded PostGIS in .navmark/ of this checkout; ingest a real
#   orthoimage; start navmark-server; preload the area into a fresh onboard cache; simulate a
#   flight over it with sensor change (from another year's image when given: --flight-image);
#   locate it on board from the cache alone; upload the flight recorder (the server recomputes
#   NavRank); print the evaluation (fixes, errors, timings) with the plots' paths.
#   scripts/demo.sh                         the Landsat 7 scene + DEM of Olinda (Debian r-cran-stars)
#   scripts/demo.sh RASTER [ingest flags]   any GDAL raster, e.g. --dem DEM.tif --detector brisk
#   FLIGHT_IMAGE=other_year.tif scripts/demo.sh RASTER ...   fly over another year's image
# Everything the demo makes is under .navmark/demo/; the cluster is stopped at the end and its
# data stays in .navmark/db (navmark db start resumes).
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
server_pid=
cleanup() {
  [[ -n $server_pid ]] && kill "$server_pid" 2>/dev/null && wait "$server_pid" 2>/dev/null
  "$navmark" db stop
}
trap cleanup EXIT
"$navmark" ingest "$@"
echo
"$navmark" db summary
echo
raster=$1
shift
terrain=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --dem | --terrain-height) terrain+=("$1" "$2"); shift 2 ;;
    *) shift ;;
  esac
done
demo=$root/.navmark/demo
rm -rf "$demo"
mkdir -p "$demo"
chmod 755 "$demo"
# The ground service on a free loopback port, with one aircraft token.
echo "demo-aircraft-token-0001 aircraft demo" >"$demo/tokens"
echo "demo-aircraft-token-0001" >"$demo/aircraft.token"
: >"$demo/server.log"
"$root/build/bin/navmark-server" --db "$("$navmark" db url)" --tokens "$demo/tokens" \
  --listen 127.0.0.1:0 >"$demo/server.log" 2>&1 &
server_pid=$!
for _ in $(seq 50); do
  port=$(sed -n 's/.*listening on port \([0-9]*\).*/\1/p' "$demo/server.log" || true)
  [[ -n $port ]] && break
  sleep 0.2
done
[[ -n $port ]] || { cat "$demo/server.log"; echo "navmark-server did not start" >&2; exit 1; }
echo "navmark-server on 127.0.0.1:$port"
# Preload the whole image into a fresh cache (zoom 13 tiles: ~4.9 km).
bbox=$("$navmark" sim "$raster" --print-bbox)
"$navmark" preload --server "127.0.0.1:$port" --token-file "$demo/aircraft.token" --bbox "$bbox" \
  --zoom 13 --cache "$demo/cache"
# A racetrack over the image with sensor change: blur, gain, read-out noise, JPEG.
"$navmark" sim "${FLIGHT_IMAGE:-$raster}" "${terrain[@]}" --pattern racetrack --laps 1 \
  --length 3000 --agl 6000 --image-size 480x360 --fx 240 --rate 0.2 --blur 0.7 --gain 1.1 \
  --noise 2 --jpeg 90 --out "$demo/flight" -q
"$navmark" locate "$demo/flight" --cache "$demo/cache" --zoom 13 --out "$demo/run" -q
"$navmark" upload "$demo/run/flight.journal" --server "127.0.0.1:$port" \
  --token-file "$demo/aircraft.token" -q
echo
"$navmark" eval "$demo/flight" --run "$demo/run" --out "$demo/report"
