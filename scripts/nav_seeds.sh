#!/usr/bin/env bash
# The navigation solution's consistency over INS seeds (issue: fuse fixes with the INS): one
# database of templates from DB_IMAGE's world, the same racetrack flown over FLIGHT_IMAGE's
# world with --seeds different INS error draws (and sensor noise), each located from the search,
# optionally with a stretch of cloud; per seed and over all of them: the solution's mean
# horizontal error over the raw fixes' on the same frames, the INS alone's, the average NEES
# (3 degrees of freedom; the 95 % band of the mean over the seeds is printed beside it), the
# share inside 1 sigma per axis, and at the end of the cloud the error in sigmas and against
# the INS alone; the solution over the fixes on straight legs and in turns apart; the
# solution's attitude against the truth.
#
# Usage: scripts/nav_seeds.sh DB_IMAGE FLIGHT_IMAGE [--terrain-height M] [--seeds 20]
#          [--ins-sigma 3000] [--frames 120] [--cloud FIRST-LAST] [--locate "FLAGS"] [--out DIR]
#   e.g. scripts/nav_seeds.sh naip_2012.tif naip_2014.tif --terrain-height 480 --cloud 60-89
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
source "$root/scripts/experiment_lib.sh"
seeds=20 ins_sigma=3000 frames=120 cloud= terrain=(--terrain-height 0) locate_flags=()
out=$root/.navmark/nav-seeds images=()
matrix_options 2 2 "--terrain-height:+terrain --seeds:seeds --ins-sigma:ins_sigma
  --frames:frames --cloud:cloud --locate:@locate_flags --out:out" "$@"
experiment_out "$out"
cd "$out"
centre=$(bbox_centre "${images[0]}")
world_pair 20x20
mkdir -p db
start_stack nav "$out/db"
"$navmark" ingest db.tif "${terrain[@]}" --detector template -q >/dev/null
start_server nav "$out/db"
"$navmark" preload "${link[@]}" --bbox "$("$navmark" sim db.tif --print-bbox)" --cache cache \
  --zoom 15 --kind template >/dev/null 2>>preload.log
stop_stack
for seed in $(seq 1 "$seeds"); do
  "$navmark" sim flight.tif "${terrain[@]}" --image-size 640x480 --fx 375 --agl 1500 --speed 60 \
    --max-bank 28 --pattern racetrack --heading 90 --length 3000 --rate 0.5 --frames "$frames" \
    --blur 0.7 --noise 2 --gain 1.1 --jpeg 90 --ins-position-sigma "$ins_sigma" --seed "$seed" -q \
    --center "$centre" --out "flight-$seed" >/dev/null
  if [[ -n $cloud ]]; then
    cloud_frames "flight-$seed" "$cloud"
  fi
  "$navmark" locate "flight-$seed" --cache cache --kind template --search "${locate_flags[@]}" \
    --out "run-$seed" -q >/dev/null
  "$navmark" eval "flight-$seed" --run "run-$seed" --out "eval-$seed" --no-plots >/dev/null
done
python3 - "$out" "$seeds" "$cloud" <<'PY'
import csv, math, sys
out, seeds, cloud = sys.argv[1], int(sys.argv[2]), sys.argv[3]
rows = []
for s in range(1, seeds + 1):
    m = next(csv.DictReader(open(f"{out}/eval-{s}/metrics.csv")))
    rows.append(m)
def f(m, k):
    return float(m[k]) if m.get(k) not in (None, "") else float("nan")
ratio = [f(m, "nav_on_fixes_m") / f(m, "nav_fix_mean_m") for m in rows]
nees = [f(m, "nav_nees_mean") for m in rows]
print("| seed | solution / fixes (m) | ratio | NEES mean | within 1σ N / E | refused | coasts, worst σ at the end |")
print("|---|---|---|---|---|---|---|")
for s, m, r in zip(range(1, seeds + 1), rows, ratio):
    print(f"| {s} | {f(m, 'nav_on_fixes_m'):.2f} / {f(m, 'nav_fix_mean_m'):.2f} | {r:.2f} | "
          f"{f(m, 'nav_nees_mean'):.1f} | {100 * f(m, 'nav_within_1sigma_n'):.0f} % / "
          f"{100 * f(m, 'nav_within_1sigma_e'):.0f} % | {m['nav_fixes_refused']} | "
          f"{m['nav_coasts']}, {m['nav_coast_worst_sigmas'] or '-'} |")
# The mean of n chi-square(3) draws lies in [chi2(0.025, 3n), chi2(0.975, 3n)] / n; the
# Wilson-Hilferty approximation of the quantiles.
k = 3 * seeds
def q(z):
    return k * (1 - 2 / (9 * k) + z * math.sqrt(2 / (9 * k))) ** 3 / seeds
# On straight legs and in turns apart (navmark eval's split): the solution over the fixes on
# the same frames, mean over the seeds that have such frames.
def split(key):
    v = [f(m, f"nav_{key}_on_fixes_m") / f(m, f"nav_{key}_fix_mean_m") for m in rows
         if m.get(f"nav_{key}_on_fixes_m") and m.get(f"nav_{key}_fix_mean_m")]
    return f"{sum(v) / len(v):.2f} (worst {max(v):.2f})" if v else "-"
print(f"over {seeds} seeds: solution over fixes mean {sum(ratio) / seeds:.2f} "
      f"(worst {max(ratio):.2f}, best {min(ratio):.2f}); average NEES {sum(nees) / seeds:.2f} "
      f"(95 % band of the mean {q(-1.96):.2f}-{q(1.96):.2f}); within 1 sigma N "
      f"{100 * sum(f(m, 'nav_within_1sigma_n') for m in rows) / seeds:.0f} %, E "
      f"{100 * sum(f(m, 'nav_within_1sigma_e') for m in rows) / seeds:.0f} %; on legs "
      f"{split('leg')}, in turns {split('turn')}")
# The solution's attitude against the truth (navmark eval's nav_att_*), where the runs state it.
att = [m for m in rows if m.get("nav_att_err_mean_deg")]
if att:
    print(f"the solution's attitude: largest axis's error mean "
          f"{sum(f(m, 'nav_att_err_mean_deg') for m in att) / len(att):.3f} deg (worst seed "
          f"{max(f(m, 'nav_att_err_mean_deg') for m in att):.3f}), p95 "
          f"{sum(f(m, 'nav_att_err_p95_deg') for m in att) / len(att):.3f}; within 1 sigma "
          f"{100 * sum(f(m, 'nav_att_within_1sigma') for m in att) / len(att):.0f} % of axes")
PY
