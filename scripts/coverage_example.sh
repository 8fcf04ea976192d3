#!/usr/bin/env bash
# The planner's view of docs/planner.md (`navmark coverage`): a database from IMAGE (BRISK), then a
# corridor across it, and past its east edge, for a 640 x 480 camera (f 800 px) at 800 m above
# ground, written as a GeoPackage and a PNG map over the image itself: the footprints past the
# imagery are blind.
#
# Usage: scripts/coverage_example.sh IMAGE [--terrain-height M] [--band N] [OUT_DIR]
#   e.g. scripts/coverage_example.sh naip_2012.tif --terrain-height 480
# Needs a build (scripts/build.sh); starts its own throw-away embedded PostGIS and server.
set -euo pipefail
source "$(dirname "$0")/experiment_lib.sh"
experiment_options "image" "$@"
experiment_out "${rest[0]:-$root/.navmark/coverage-example}"
serve coverage "$image"
# A corridor from the image's south-west, 10 % inside its box, to 15 % past its east edge.
IFS=, read -r w s e n <<<"$bbox"
line=$(awk -v w="$w" -v s="$s" -v e="$e" -v n="$n" 'BEGIN {
  printf "%.6f %.6f, %.6f %.6f, %.6f %.6f", w + 0.1 * (e - w), s + 0.1 * (n - s),
    w + 0.5 * (e - w), s + 0.3 * (n - s), e + 0.15 * (e - w), n - 0.2 * (n - s) }')
"$navmark" coverage "${link[@]}" --corridor "$line" --width 1000 --image-size 640,480 --focal 800 \
  --agl 800 --out "$out/coverage.gpkg" --png "$out/coverage.png" --png-size 720 --background "$image"
echo "map: $out/coverage.png; layers: ogrinfo -so $out/coverage.gpkg"
