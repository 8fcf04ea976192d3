#!/usr/bin/env bash
# The dissertation's Tables 2-4 (wide-area search, §4.4) over a large simulated world:
#   1. `navmark world` composes a 40 x 40 km, 5 m orthoimage from the texture of the SOURCE
#      rasters (e.g. the three NAIP years);
#   2. three flights over it with `navmark sim` (an eastward line, a northward line and a
#      racetrack, 240 s each at 0.5 Hz), a 1280 x 960 camera at 5 m GSD (5,000 m above the
#      ground), INS starting 5 km (1 sigma) off, so the search extent (3 sigma) is ~900 km^2;
#   3. build/bin/bench_wide_area: detection rate, likelihood time and time to first fix for
#      k in {125K, 250K, 500K, 1M} x j in {1K, 5K, 10K, 20K}, in the dissertation's layout.
# Extra bench_wide_area flags go after `--` (e.g. -- --index exact --k 125000 --j 1000).
#
# Usage: scripts/wide_area_tables.sh OUT_DIR SOURCE [SOURCE...] [-- BENCH_FLAGS...]
# Needs a build (scripts/build.sh). About 15 minutes on 2 cores.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
navmark=$root/build/bin/navmark
bench=$root/build/bin/bench_wide_area
[[ $# -ge 2 ]] || { sed -n '2,15p' "$0"; exit 2; }
out=$1
shift
sources=()
while [[ $# -gt 0 && $1 != -- ]]; do
  sources+=(--source "$(realpath "$1")")
  shift
done
[[ ${1:-} == -- ]] && shift
[[ -x $navmark && -x $bench ]] || { echo "build first: scripts/build.sh" >&2; exit 1; }
mkdir -p "$out"
cd "$out"
[[ -f world.tif ]] || "$navmark" world "${sources[@]}" --out world.tif --size 40x40 --gsd 5 -q
centre=$("$navmark" sim world.tif --terrain-height 480 --print-bbox |
  awk -F, '{ printf "%.6f,%.6f", ($2 + $4) / 2, ($1 + $3) / 2 }')
sim=(world.tif --terrain-height 480 --agl 5000 --image-size 1280x960 --fx 1000 --rate 0.5
  --blur 0.7 --noise 2 --gain 1.1 --jpeg 90 --ins-position-sigma 5000 --frames 120 -q
  --center "$centre")
[[ -d east ]] || "$navmark" sim "${sim[@]}" --pattern line --heading 90 --length 14400 --seed 31 --out east >/dev/null
[[ -d north ]] || "$navmark" sim "${sim[@]}" --pattern line --heading 0 --length 14400 --seed 32 --out north >/dev/null
[[ -d racetrack ]] || "$navmark" sim "${sim[@]}" --pattern racetrack --length 6000 --heading 45 --seed 33 --out racetrack >/dev/null
"$bench" --world world.tif --flight east --flight north --flight racetrack "$@"
