#!/usr/bin/env bash
# The calibration experiment (scripts/calibration_experiment.sh) over every pair of years:
# database from one image, calibration and evaluation flights from another (or the same),
# so that no figure rests on one pair. Prints one row per pair and the worst beside the best.
#
# Usage: scripts/calibration_matrix.sh IMAGE... [--terrain-height M] [--band N] [OUT_DIR]
#   e.g. scripts/calibration_matrix.sh naip_2009.tif naip_2012.tif naip_2014.tif --terrain-height 480
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
images=()
opts=()
out=
while [[ $# -gt 0 ]]; do
  case $1 in
    --terrain-height | --band) opts+=("$1" "$2"); shift 2 ;;
    *.tif | *.tiff) images+=("$(realpath "$1")"); shift ;;
    *) out=$1; shift ;;
  esac
done
[[ ${#images[@]} -ge 1 ]] || { sed -n '2,8p' "$0"; exit 2; }
out=${out:-$(cd "$here/.." && pwd)/.navmark/calibration-matrix}
mkdir -p "$out"
year() { basename "$1" | grep -o '20[0-9][0-9]' | head -n 1 || basename "$1" .tif; }
: >"$out/rows.txt"
for db in "${images[@]}"; do
  for fl in "${images[@]}"; do
    name="db$(year "$db")-flight$(year "$fl")"
    row=$(FLIGHT_IMAGE=$fl "$here/calibration_experiment.sh" "$db" "${opts[@]}" "$out/$name" | grep '^row: ')
    echo "$name ${row#row: }" | tee -a "$out/rows.txt"
  done
done
echo "worst camera+bias / true-camera ratio: $(sort -t'|' -k5 "$out/rows.txt" | awk -F'ratio ' '{split($2, r, " "); print r[1]}' | sort -g | tail -n 1); best: $(awk -F'ratio ' '{split($2, r, " "); print r[1]}' "$out/rows.txt" | sort -g | head -n 1)"
