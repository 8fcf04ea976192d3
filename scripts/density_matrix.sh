#!/usr/bin/env bash
# Density control measured (issue: tools for planners and operators): the NavRank experiment
# (scripts/navrank_experiment.sh) for every ordered pair of different years (database of one,
# flights of another) and every ingest setting, so a default is chosen by fix rate and NavRank
# retention against store size over all pairs, not one. Prints one row per run (landmarks
# stored, fixes of L0 / L1 / L2 / L3, L2 as a share of L0) and, per setting, the worst and the
# best pair; writes matrix.csv.
#
# Usage: scripts/density_matrix.sh IMAGE IMAGE [IMAGE...] [--terrain-height M] [--band N]
#          [--settings "NAME=FLAGS;NAME=FLAGS"] [--out DIR]
#   e.g. scripts/density_matrix.sh naip_2009.tif naip_2012.tif naip_2014.tif --terrain-height 480 \
#          --band 4 --settings "t30=;t20=--detector-threshold 20;t10=--detector-threshold 10"
# FLAGS are navmark ingest's (an empty one is ingest's defaults). A year is the first 8-digit
# date (YYYYMMDD) in an image's file name, else the name itself.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
source "$root/scripts/experiment_lib.sh"
terrain=(--terrain-height 0) band=() out=$root/.navmark/density-matrix
settings="t30=;t20=--detector-threshold 20;t10=--detector-threshold 10"
matrix_options 2 0 "--terrain-height:+terrain --band:+band --settings:settings --out:out" "$@"
experiment_out "$out"
# "| L0 | 80 / 82 | ..." -> 80
fixes() { sed -n "s/^| $1 | *\([0-9]*\) *\/.*/\1/p" "$2" | head -n 1; }
echo "setting,db,flight,landmarks,L0,L1,L2,L3,frames,L2_of_L0" >"$out/matrix.csv"
printf '%-8s %-6s %-6s %10s %7s %7s %7s %7s %9s\n' setting db flight landmarks L0 L1 L2 L3 "L2/L0"
IFS=';' read -r -a entries <<<"$settings"
for entry in "${entries[@]}"; do
  name=${entry%%=*} flags=${entry#*=}
  for db in "${images[@]}"; do
    for flight in "${images[@]}"; do
      [[ $db == "$flight" ]] && continue
      run=$out/$name-$(year_of "$db")-$(year_of "$flight")
      "$root/scripts/navrank_experiment.sh" "$db" "$flight" "${terrain[@]}" "${band[@]}" \
        --ingest "$flags" "$run" >"$run.log" 2>&1 || { echo "failed: see $run.log" >&2; exit 1; }
      stored=$(sed -n 's/.*landmarks : \([0-9]*\) .*/\1/p' "$run.log" | head -n 1)
      r=$run/report/report.md
      frames=$(sed -n 's/^| L0 | *[0-9]* *\/ *\([0-9]*\).*/\1/p' "$r" | head -n 1)
      l0=$(fixes L0 "$r") l1=$(fixes L1 "$r") l2=$(fixes L2 "$r") l3=$(fixes L3 "$r")
      share=$(awk -v a="$l2" -v b="$l0" 'BEGIN { if (b > 0) printf "%.0f %%", 100 * a / b; else print "-" }')
      printf '%-8s %-6s %-6s %10s %7s %7s %7s %7s %9s\n' "$name" "$(year_of "$db")" "$(year_of "$flight")" \
        "$stored" "$l0/$frames" "$l1" "$l2" "$l3" "$share"
      echo "$name,$(year_of "$db"),$(year_of "$flight"),$stored,$l0,$l1,$l2,$l3,$frames,${share% %}" >>"$out/matrix.csv"
    done
  done
done
echo
echo "per setting, over every pair: L0 fixes worst / best, L2 as a share of L0 worst / best"
awk -F, 'NR > 1 {
  n = $1; f = $5 / $9; s = ($10 == "-") ? -1 : $10
  if (!(n in w0) || f < w0[n]) w0[n] = f
  if (!(n in b0) || f > b0[n]) b0[n] = f
  if (s >= 0 && (!(n in ws) || s < ws[n])) ws[n] = s
  if (s >= 0 && (!(n in bs) || s > bs[n])) bs[n] = s
  if (!(n in order)) { order[n] = ++k; names[k] = n }
} END {
  for (i = 1; i <= k; ++i) { n = names[i]
    printf "%-8s L0 %3.0f %% / %3.0f %%   L2/L0 %s / %s\n", n, 100 * w0[n], 100 * b0[n],
      (n in ws) ? ws[n] " %" : "-", (n in bs) ? bs[n] " %" : "-" }
}' "$out/matrix.csv"
echo "matrix: $out/matrix.csv"
