#!/usr/bin/env bash
# Automatic calibration and bias correction (dissertation §5.5.2, issue "Automatic camera
# calibration and landmark bias correction"), with the navmark tools over one orthoimage:
#   the true camera that renders both flights is off the nominal one by 1.5 degrees of mount
#   rotation in each axis, 2 % of focal length and 10 px of principal point; the database is
#   the image ingested with a known bias (--offset-ned, about 10 m horizontally, 5 m down).
#   A calibration flight (lawnmower, banked turns) estimates the camera and the source's bias
#   (`navmark calibrate`); the bias is applied through the server as an operator correction
#   (`navmark corrections apply`), the aircraft preloads again (new etags), and a separate
#   evaluation flight (another pattern, heading and INS seed) is located four ways:
#     nominal         the nominal camera over the biased database
#     camera-only     the camera calibrated without bias terms, biased database
#     camera+bias     the camera calibrated with the bias, corrected database
#     true-camera     the true camera over the image ingested without bias (the best case)
# Prints the table (mean 3-D RSS, fixes, 1-sigma coverage) and the bias estimate.
#
# Usage: scripts/calibration_experiment.sh IMAGE [--terrain-height M] [--band N] [OUT_DIR]
#   e.g. scripts/calibration_experiment.sh naip_2012.tif --terrain-height 480
# Env: KIND (template; or brisk), OFFSET (6,-8,5: north,east,down metres), FLIGHT_IMAGE (the
# flights rendered from another year's image of the ground than the database's; default IMAGE).
# The last line, "row: ...", is the table in one line (scripts/calibration_matrix.sh).
set -euo pipefail
source "$(dirname "$0")/experiment_lib.sh"
experiment_options "image" "$@"
flight_image=$(realpath "${FLIGHT_IMAGE:-$image}")
experiment_out "${rest[0]:-$root/.navmark/calibration-experiment}"
cd "$out"
mkdir -p cal
kind=${KIND:-template}
offset=${OFFSET:-6,-8,5}
camera=(--image-size 640x480 --fx 375 --true-mount-error 1.5,1.5,1.5 --true-focal-error 0.02
  --true-principal-point-error 10,10)
look=(--blur 0.7 --noise 2 --jpeg 90)
"$navmark" sim "$flight_image" "${terrain[@]}" "${band[@]}" "${camera[@]}" "${look[@]}" --agl 1500 \
  --pattern lawnmower --heading 90 --length 3000 --width 1400 --spacing 1400 --speed 50 \
  --rate 0.5 --seed 21 -q --out cal-flight >/dev/null
"$navmark" sim "$flight_image" "${terrain[@]}" "${band[@]}" "${camera[@]}" "${look[@]}" --agl 1500 \
  --pattern racetrack --heading 30 --length 2500 --speed 50 --rate 0.5 --seed 22 -q \
  --out eval-flight >/dev/null
bbox=$("$navmark" sim "$image" --print-bbox)
track=(--kind "$kind" --zoom 15)
preload() { "$navmark" preload "${link[@]}" --bbox "$bbox" --cache "$1" "${track[@]}" >/dev/null 2>>"$out/preload.log"; }

# The biased database: calibrate, correct, evaluate.
mkdir -p biased
start_stack biased "$out/biased"
"$navmark" ingest "$image" "${terrain[@]}" "${band[@]}" --detector "$kind" --offset-ned "$offset" -q >/dev/null
start_server biased "$out/biased"
preload biased/cache
"$navmark" locate eval-flight --cache biased/cache "${track[@]}" --out runs/nominal -q >/dev/null
"$navmark" calibrate cal-flight --cache biased/cache "${track[@]}" --no-bias \
  --out cal/camera-only.json -q >cal/camera-only.txt 2>&1 || { cat cal/camera-only.txt; exit 1; }
"$navmark" locate eval-flight --cache biased/cache "${track[@]}" --camera cal/camera-only.json \
  --out runs/camera-only -q >/dev/null
"$navmark" calibrate cal-flight --cache biased/cache "${track[@]}" --out cal/camera.json -q \
  >cal/camera.txt 2>&1 || { cat cal/camera.txt; exit 1; }
apply=$(grep -m1 '^  apply : ' cal/camera.txt | sed 's/^  apply : navmark corrections apply //; s/ --server HOST:PORT --token-file OPERATOR//')
eval "\"$navmark\" corrections apply $apply ${operator_link[*]}" >cal/correction.txt
preload biased/cache  # the corrected tiles have new etags: refetched
"$navmark" locate eval-flight --cache biased/cache "${track[@]}" --camera cal/camera.json \
  --out runs/camera+bias -q >/dev/null
stop_stack

# The same image without bias, and the true camera: what calibration aims at.
mkdir -p unbiased
start_stack unbiased "$out/unbiased"
"$navmark" ingest "$image" "${terrain[@]}" "${band[@]}" --detector "$kind" -q >/dev/null
start_server unbiased "$out/unbiased"
preload unbiased/cache
"$navmark" locate eval-flight --cache unbiased/cache "${track[@]}" --camera truth \
  --out runs/true-camera -q >/dev/null
stop_stack

"$navmark" eval eval-flight --run runs/nominal --run runs/camera-only --run runs/camera+bias \
  --run runs/true-camera --out report --no-plots | sed -n '/^| run /,/^$/p' | head -n 7
echo "applied bias (N,E,D m): $offset"
grep '^  bias   :\|^  camera :\|^  mount  :\|^  held   :\|^  time   :\|^converged\|^stopped' cal/camera.txt
echo "report: $out/report/report.md; calibration: $out/cal/"
# One line: mean 3-D RSS (m) and fixes per run, the goal's ratio, the bias estimate's error.
awk -F, -v est="$(sed -n 2p cal/camera-report/bias.csv)" -v applied="$offset" '
  NR > 1 { rss[$1] = $8; fix[$1] = $3 "/" $2 }
  END {
    split(est, e, ","); split(applied, a, ",")
    printf "row: nominal %.2f (%s) | camera-only %.2f (%s) | camera+bias %.2f (%s) | true %.2f (%s) | ratio %.2f | bias error horizontal %.2f m, down %.2f m\n",
      rss["nominal"], fix["nominal"], rss["camera-only"], fix["camera-only"], rss["camera+bias"],
      fix["camera+bias"], rss["true-camera"], fix["true-camera"],
      rss["camera+bias"] / rss["true-camera"], sqrt((e[2] - a[1]) ^ 2 + (e[3] - a[2]) ^ 2),
      e[4] - a[3]
  }' report/metrics.csv
