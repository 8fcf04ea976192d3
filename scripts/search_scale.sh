#!/usr/bin/env bash
# How the wide-area search's time and memory grow with the search extent (issue: find the
# aircraft over a map of another year, "Scale"):
#   worlds    `navmark world`, 40 x 40 km at 5 m, from DB_IMAGE and from FLIGHT_IMAGE with the
#             same seed and centre (the same ground in two years' appearance)
#   database  DB_IMAGE's world as templates (and as BRISK keypoints, for the keypoint search on a
#             same-year flight beside it)
#   flights   FLIGHT_IMAGE's world, 640x480 at 1500 m AGL, racetracks, the INS starting sigma
#             off with sigma 1667, 3333 and 6667 m, so that the search extent (3 sigma each way)
#             is about 100, 400 and 1,600 km^2
# Prints per extent: the map, its memory (MB and kB per km^2) and build time, the likelihood's
# time on the first frame (the whole extent) and its median and p95 over the flight, the
# geometric check's median, frames to the first fix, and the keypoint search's likelihood time
# on the same-year flight. One core: runs are sequential and the search is single-threaded.
#
# Usage: scripts/search_scale.sh DB_IMAGE FLIGHT_IMAGE [--terrain-height M] [--frames 40]
#          [--out DIR]
#   e.g. scripts/search_scale.sh naip_2012.tif naip_2014.tif --terrain-height 480
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
source "$root/scripts/experiment_lib.sh"
frames=40 terrain=(--terrain-height 0) out=$root/.navmark/search-scale images=()
matrix_options 2 2 "--terrain-height:+terrain --frames:frames --out:out" "$@"
experiment_out "$out"
cd "$out"
centre=$(bbox_centre "${images[0]}")
world_pair 40x40
bbox=$("$navmark" sim db.tif --print-bbox)
for kind in template brisk; do
  mkdir -p "db-$kind"
  start_stack "$kind" "$out/db-$kind"
  "$navmark" ingest db.tif "${terrain[@]}" --detector "$kind" -q >/dev/null
  start_server "$kind" "$out/db-$kind"
  "$navmark" preload "${link[@]}" --bbox "$bbox" --cache "cache-$kind" --zoom 15 --kind "$kind" \
    >/dev/null 2>>preload.log
  stop_stack
done
sim=("${terrain[@]}" --image-size 640x480 --fx 375 --agl 1500 --speed 50 --max-bank 20
  --pattern racetrack --heading 90 --length 3000 --rate 0.5 --frames "$frames" --blur 0.7
  --noise 2 --gain 1.1 --jpeg 90 --seed 14 -q --center "$centre")
for sigma in 1667 3333 6667; do
  "$navmark" sim flight.tif "${sim[@]}" --ins-position-sigma "$sigma" --out "flight-$sigma" >/dev/null
  "$navmark" sim db.tif "${sim[@]}" --ins-position-sigma "$sigma" --out "same-$sigma" >/dev/null
  "$navmark" locate "flight-$sigma" --cache cache-template --kind template --search \
    --out "run-template-$sigma" -q >/dev/null
  "$navmark" locate "same-$sigma" --cache cache-brisk --kind brisk --search \
    --out "run-brisk-$sigma" -q >/dev/null
done
python3 - "$out" <<'PY'
import csv, json, statistics, sys
out = sys.argv[1]
def p95(v):
    v = sorted(v)
    return v[min(len(v) - 1, int(0.95 * len(v)))]
print("| INS sigma (m) | extent (km^2) | map (px, m) | memory MB (kB/km^2) | build s | first frame ms | likelihood ms median / p95 | check ms median | first fix (frame) | keypoint search ms median |")
print("|---|---|---|---|---|---|---|---|---|---|")
for sigma in (1667, 3333, 6667):
    run = f"{out}/run-template-{sigma}"
    ts = json.load(open(f"{run}/run.json"))["settings"]["template_search"]
    rows = list(csv.DictReader(open(f"{run}/search.csv")))
    lik = [float(r["likelihood_ms"]) for r in rows]
    chk = [float(r["check_ms"]) for r in rows if float(r["check_ms"]) > 0]
    fixes = list(csv.DictReader(open(f"{run}/fixes.csv")))
    first = next((i for i, f in enumerate(fixes) if f["status"] == "fix"), None)
    brisk = [float(r["likelihood_ms"]) for r in csv.DictReader(open(f"{out}/run-brisk-{sigma}/search.csv"))]
    print(f"| {sigma} | {ts['extent_km2']:.0f} | {ts['map_width_px']} x {ts['map_height_px']}, {ts['gsd_m']:.0f} | "
          f"{ts['memory_mb']:.0f} ({1e3 * ts['memory_mb'] / ts['extent_km2']:.0f}) | {ts['build_ms'] / 1e3:.1f} | "
          f"{lik[0]:.0f} | {statistics.median(lik):.1f} / {p95(lik):.1f} | "
          f"{statistics.median(chk) if chk else 0:.1f} | {first if first is not None else 'never'} | "
          f"{statistics.median(brisk):.1f} |")
PY
