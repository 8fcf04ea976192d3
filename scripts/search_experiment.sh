#!/usr/bin/env bash
# The wide-area search (dissertation ch. IV) on real imagery, with the navmark tools, each
# addition measured against the seed's algorithm on the same frames:
#   seed     exact 2-NN, handover on the posterior alone (mass and stability)
#   ivf      the inverted-file index (nprobe 16), posterior-only handover
#   check    exact 2-NN with the geometric check of the top cells
#   default  the index and the check (what `navmark locate --search` does by default)
# A database from DB_IMAGE; a lawnmower over FLIGHT_IMAGE at 0.5 Hz whose INS starts with a
# 1.5 km (1 sigma) position error, so the search extent (3 sigma) is about 9 x 9 km; the
# camera (400 x 300 px, 4 m GSD from 1200 m) gives zoom-14 cells, the finest grid whose cell
# still bounds the footprint over this 5 m imagery. Prints the evaluation (detection rate,
# time to first fix, false handovers, likelihood time, fixes) as report.md.
#
# Usage: scripts/search_experiment.sh DB_IMAGE FLIGHT_IMAGE [--terrain-height M] [--band N] [OUT_DIR]
# (--band N: database and camera in band N, e.g. NAIP's near-infrared band 4 across years)
#   e.g. scripts/search_experiment.sh naip_2012.tif naip_2014.tif --terrain-height 480
# Needs a build (scripts/build.sh); starts its own throw-away embedded PostGIS and server.
set -euo pipefail
source "$(dirname "$0")/experiment_lib.sh"
experiment_options "db_image flight_image" "$@"
experiment_out "${rest[0]:-$root/.navmark/search-experiment}"
serve search "$db_image"
cd "$out"
"$navmark" sim "$flight_image" "${terrain[@]}" "${band[@]}" --agl 1200 --image-size 400x300 --fx 300 \
  --rate 0.5 --blur 0.7 --noise 2 --gain 1.1 --jpeg 90 --pattern lawnmower --heading 90 \
  --length 3000 --width 2600 --spacing 1300 --ins-position-sigma 1500 --seed 21 --out flight -q \
  >/dev/null
# The extent is 3 sigma around the INS: preload all of it (tiles beyond the imagery are empty).
"$navmark" preload "${link[@]}" --bbox "$bbox" --cache cache --zoom 15 >/dev/null 2>>"$out/preload.log"
common=(flight --cache cache --search --search-k 200000 -q)
echo "seed:    $("$navmark" locate "${common[@]}" --search-index exact --no-search-check --out seed | head -n 1)"
echo "ivf:     $("$navmark" locate "${common[@]}" --search-index ivf --no-search-check --out ivf | head -n 1)"
echo "check:   $("$navmark" locate "${common[@]}" --search-index exact --out check | head -n 1)"
echo "default: $("$navmark" locate "${common[@]}" --out default | head -n 1)"
"$navmark" eval flight --run seed --run ivf --run check --run default --out report --no-plots \
  | sed -n '/^| run /,/^$/p'
echo "report: $out/report/report.md"
