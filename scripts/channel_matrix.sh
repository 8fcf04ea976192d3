#!/usr/bin/env bash
# The template channel descriptors side by side (features/channel_kind.h: cfog, orientation)
# over every ordered pair of images (database year -> flight year, the same year included),
# each band given, level and banked frames: bench_template_tracking on the same frames for
# both, one core. Prints one row per pair, band and attitude (fixes and 3-D error p50 / p95 per
# descriptor, the time ratio), then per descriptor the worst and the best across years.
#
# Usage: scripts/channel_matrix.sh IMAGE IMAGE [IMAGE...] [--bands "1 4"] [--frames N]
#   e.g. scripts/channel_matrix.sh naip_2009.tif naip_2012.tif naip_2014.tif
# A year is the first 8-digit date (YYYYMMDD) in an image's file name, else the name itself.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
source "$root/scripts/experiment_lib.sh"
bench=$root/build/bin/bench_template_tracking
bands="1 4" frames=24
matrix_options 2 0 "--bands:bands --frames:frames" "$@"
[[ -x $bench ]] || { echo "no $bench: run scripts/build.sh release first" >&2; exit 2; }
rows=$(mktemp)
trap 'rm -f "$rows"' EXIT
printf '%-12s %-4s %-7s | %-22s | %-22s | %s\n' "db -> flight" band frames "cfog fixes p50 p95 m" \
  "orientation fixes p50 p95" "time o/c"
for band in $bands; do
  for db in "${images[@]}"; do
    for fl in "${images[@]}"; do
      out=$("$bench" "$db" "$fl" --band "$band" --frames "$frames" 2>/dev/null)
      ratio=$(awk '/orientation time over cfog time/ {print $NF}' <<<"$out")
      for att in level banked; do
        c=$(awk -v a="templates, cfog, $att" 'index($0, a) == 1 {print $(NF-4), $(NF-1), $NF}' <<<"$out")
        o=$(awk -v a="templates, orientation, $att" 'index($0, a) == 1 {print $(NF-4), $(NF-1), $NF}' <<<"$out")
        pair="$(year_of "$db")->$(year_of "$fl")"
        printf '%-12s %-4s %-7s | %-22s | %-22s | %s\n' "$pair" "$band" "$att" "$c" "$o" "$ratio"
        cross=0
        [[ $db != "$fl" ]] && cross=1
        echo "$cross $pair $band $att $c $o" >>"$rows"
      done
    done
  done
done
echo
# Per descriptor, across years only: the fewest fixes (then the largest p95) and the most.
for d in cfog orientation; do
  col=5
  [[ $d == orientation ]] && col=8
  awk -v c=$col -v d=$d '$1 == 1 {
      fixes = $(c); p50 = $(c + 1); p95 = $(c + 2); row = $2 " band " $3 " " $4
      if (worst == "" || fixes < wf || (fixes == wf && p95 + 0 > wp)) { worst = row; wf = fixes; wp = p95 + 0; w50 = p50 }
      if (best == "" || fixes > bf || (fixes == bf && p95 + 0 < bp)) { best = row; bf = fixes; bp = p95 + 0; b50 = p50 }
    } END {
      printf "%-12s across years: worst %s (%s frames fixed, p50 %s m, p95 %s m); best %s (%s, p50 %s m, p95 %s m)\n",
        d, worst, wf, w50, wp, best, bf, b50, bp
    }' "$rows"
done
