#!/usr/bin/env bash
# The pose under a real INS attitude (issue: estimate the attitude, don't trust it), leave one
# year out, through the store, the server and the cache:
#   databases  every single year, per band and landmark kind
#   flights    every year, racetracks with 28 deg banked turns (640x480, fx 375, 1500 m AGL,
#              60 m/s) and sensor change, the INS attitude error a first-order Gauss-Markov
#              process of each sigma in --sigmas (deg) and correlation time --tau (s); sigma 0
#              is the exact attitude, the floor every other sigma is compared with
#   runs       each flight against its own year and every other year, `navmark locate` with
#              no tracking flag (the default), and once per extra mode in --modes
#              ("six-dof", "attitude-prior", "hold": the INS attitude held); with
#              --maps "single others" also against one map of every other year together
#              (leave one out: database 2012+2014 for the 2009 flights; "others" alone: only it)
# Prints one row per run: fixes (legs / turns), 3-D RSS mean and p95, attitude error of the
# fixes (deg, mean), 1-sigma coverage N / E, fixes beyond 5 sigma, ms per frame; then per kind,
# band and sigma the worst and the best cross-year pair beside the exact-attitude figure, and
# the navigation solution's mean horizontal error beside the fixes' on the same frames, and the
# fixes' and the solution's error on straight legs and in turns apart.
# Writes matrix.csv. --caches DIR reuses the databases' caches of an earlier run.
#
# Usage: scripts/attitude_matrix.sh IMAGE IMAGE [IMAGE...] [--terrain-height M] [--bands "1 4"]
#          [--kinds "brisk template"] [--sigmas "0 0.05 0.1 0.5 1 2"] [--tau S] [--modes ""]
#          [--seeds "14"] [--maps "single"] [--caches DIR] [--locate "FLAGS"] [--out DIR]
#   --locate "FLAGS": more navmark locate flags for every run, e.g. "--template-channels orientation"
#   e.g. scripts/attitude_matrix.sh naip_2009.tif naip_2012.tif naip_2014.tif --terrain-height 480
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
source "$root/scripts/experiment_lib.sh"
bands="1" kinds="brisk template" sigmas="0 0.05 0.1 0.5 1 2" tau=300 modes="" seeds="14"
terrain=(--terrain-height 0) caches="" out=$root/.navmark/attitude-matrix locate_flags=()
maps="single"
matrix_options 2 0 "--terrain-height:+terrain --bands:bands --kinds:kinds --sigmas:sigmas
  --tau:tau --modes:modes --seeds:seeds --maps:maps --caches:/caches
  --locate:@locate_flags --out:out" "$@"
experiment_out "$out"
cd "$out"
image_years
bbox=$("$navmark" sim "${images[0]}" --print-bbox)

# The databases a flight of year $1 is located against, one per line.
dbs_for() {
  local m o others=()
  for m in $maps; do
    case $m in
      single) printf '%s\n' "${years[@]}" ;;
      others)
        for o in "${years[@]}"; do [[ $o == "$1" ]] || others+=("$o"); done
        (IFS=+; echo "${others[*]}") ;;
      *) echo "unknown --maps entry $m (single, others)" >&2; exit 2 ;;
    esac
  done
}
mapfile -t all_dbs < <(for y in "${years[@]}"; do dbs_for "$y"; done | awk '!seen[$0]++')
[[ ${#all_dbs[@]} -gt 0 ]] || { echo "--maps names no database" >&2; exit 2; }
if [[ -z $caches ]]; then
  caches=$out/cache
  build_caches "$caches" "$bands" "$kinds" "${all_dbs[@]}"
else
  # An earlier run's caches, and those of the databases it did not have.
  missing=()
  for db in "${all_dbs[@]}"; do
    for band in $bands; do
      for kind in $kinds; do
        [[ -d $caches/b$band-$kind-$db ]] || { missing+=("$db"); break 2; }
      done
    done
  done
  [[ ${#missing[@]} -eq 0 ]] || build_caches "$caches" "$bands" "$kinds" "${missing[@]}"
fi

echo "rendering flights..." >&2
for band in $bands; do
  for y in "${years[@]}"; do
    for s in $sigmas; do
      for seed in $seeds; do
        "$navmark" sim "${image_of[$y]}" "${terrain[@]}" --band "$band" --image-size 640x480 \
          --fx 375 --agl 1500 --speed 60 --max-bank 28 --pattern racetrack --heading 90 \
          --length 1500 --rate 0.5 --blur 0.7 --noise 2 --gain 1.1 --jpeg 90 --seed "$seed" \
          --ins-attitude-sigma "$s" --ins-attitude-tau "$tau" -q \
          --out "$out/flight/b$band-$y-a$s-s$seed" >/dev/null
      done
    done
  done
done

mode_flags() {
  case $1 in
    default) ;;
    six-dof) echo --six-dof ;;
    attitude-prior) echo --attitude-prior ;;
    hold) echo --hold-attitude ;;
    *) echo "unknown mode $1" >&2; exit 2 ;;
  esac
}

echo "band,kind,mode,db,flight,sigma_deg,seed,frames,fixes,leg_frames,leg_fixes,turn_frames,turn_fixes,rss_mean_m,rss_p95_m,att_err_mean_deg,within_1sigma_n,within_1sigma_e,beyond_5sigma,track_ms_median,nav_on_fixes_m,nav_fix_mean_m,nav_nees_mean,leg_rss_mean_m,turn_rss_mean_m,nav_leg_m,nav_turn_m" >"$out/matrix.csv"
for band in $bands; do
  for y in "${years[@]}"; do
    for s in $sigmas; do
      for seed in $seeds; do
        flight=$out/flight/b$band-$y-a$s-s$seed
        runs=()
        mapfile -t dbs < <(dbs_for "$y")
        for kind in $kinds; do
          for db in "${dbs[@]}"; do
            for mode in default $modes; do
              run=$out/run/b$band-$kind-$mode-$db-$y-a$s-s$seed
              # shellcheck disable=SC2046
              "$navmark" locate "$flight" --cache "$caches/b$band-$kind-$db" --kind "$kind" \
                $(mode_flags "$mode") "${locate_flags[@]}" --out "$run" --label "$kind $mode $db" \
                -q >/dev/null
              runs+=(--run "$run")
            done
          done
        done
        "$navmark" eval "$flight" "${runs[@]}" --out "$out/report/b$band-$y-a$s-s$seed" --no-plots >/dev/null
        python3 - "$out/report/b$band-$y-a$s-s$seed/metrics.csv" "$band" "$y" "$s" "$seed" \
          "$flight" "$out/run" <<'PY' >>"$out/matrix.csv"
import csv, math, sys
path, band, year, sigma, seed, flight, runs = sys.argv[1:]
truth = {r["frame"]: r for r in csv.DictReader(open(flight + "/poses.csv"))}
def legs_turns(run):
    # Mean 3-D RSS of the fixes on straight legs and in turns (true roll under / over 5 deg),
    # the split navmark eval makes for the fix counts and the navigation solution.
    e = {"leg": [], "turn": []}
    for r in csv.DictReader(open(run + "/fixes.csv")):
        if r["status"] != "fix":
            continue
        q = truth[r["frame"]]
        lat = math.radians(float(q["lat_deg"]))
        dn = math.radians(float(r["lat_deg"]) - float(q["lat_deg"])) * 6378137
        de = math.radians(float(r["lon_deg"]) - float(q["lon_deg"])) * 6378137 * math.cos(lat)
        dd = float(r["height_m"]) - float(q["height_m"])
        e["turn" if abs(float(q["roll_deg"])) >= 5 else "leg"].append(math.sqrt(dn * dn + de * de + dd * dd))
    return ["%.4f" % (sum(v) / len(v)) if v else "" for v in (e["leg"], e["turn"])]
for r in csv.DictReader(open(path)):
    kind, mode, db = r["run"].split(" ")
    run = "%s/b%s-%s-%s-%s-%s-a%s-s%s" % (runs, band, kind, mode, db, year, sigma, seed)
    print(",".join([band, kind, mode, db, year, sigma, seed] + [r.get(k, "") for k in (
        "frames", "fixes", "leg_frames", "leg_fixes", "turn_frames", "turn_fixes",
        "rss_mean_m", "rss_p95_m", "att_err_mean_deg", "within_1sigma_n", "within_1sigma_e",
        "beyond_5sigma", "track_ms_median", "nav_on_fixes_m", "nav_fix_mean_m", "nav_nees_mean")]
        + legs_turns(run) + [r.get(k, "") for k in ("nav_leg_on_fixes_m", "nav_turn_on_fixes_m")]))
PY
      done
    done
  done
done

python3 - "$out/matrix.csv" <<'PY'
import csv, sys
from collections import defaultdict
rows = list(csv.DictReader(open(sys.argv[1])))
def f(v, fmt="%.2f"):
    return fmt % float(v) if v not in ("", None) else "-"
def pct(a, b):
    return "%d/%d" % (int(a), int(b))
print("| band | kind | mode | db -> flight | att σ° | fixes | legs | turns | RSS mean / p95 (m) | att err ° | within 1σ N / E | > 5σ | ms |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for r in rows:
    print("| %s | %s | %s | %s -> %s | %s | %s | %s | %s | %s / %s | %s | %s / %s | %s | %s |" % (
        r["band"], r["kind"], r["mode"], r["db"], r["flight"], r["sigma_deg"],
        pct(r["fixes"], r["frames"]), pct(r["leg_fixes"], r["leg_frames"]),
        pct(r["turn_fixes"], r["turn_frames"]), f(r["rss_mean_m"]), f(r["rss_p95_m"]),
        f(r["att_err_mean_deg"], "%.3f"), f(r["within_1sigma_n"]), f(r["within_1sigma_e"]),
        r["beyond_5sigma"] or "-", f(r["track_ms_median"], "%.1f")))
print()
print("| band | kind | mode | att σ° | same year RSS (exact att.) | same year RSS | across years worst pair (exact att.) | best pair | fixes | within 1σ N / E (min) | > 5σ | solution / fixes, horizontal (m): same year; across years | legs / turns RSS (m): same year; across years, worst pair | solution legs / turns, horizontal (m): same year; across years; their worst pair |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
groups = defaultdict(list)
for r in rows:
    groups[(r["band"], r["kind"], r["mode"], r["sigma_deg"])].append(r)
def exact(r):
    for e in rows:
        if (e["band"], e["kind"], e["mode"], e["db"], e["flight"], e["seed"]) == (
                r["band"], r["kind"], r["mode"], r["db"], r["flight"], r["seed"]) and float(e["sigma_deg"]) == 0:
            return e
    return None
def rss(r):
    return float(r["rss_mean_m"]) if r and r["rss_mean_m"] else float("inf")
for key in sorted(groups, key=lambda k: (k[0], k[1], k[2], float(k[3]))):
    sel = groups[key]
    same = [r for r in sel if r["db"] == r["flight"]]
    cross = [r for r in sel if r["db"] != r["flight"]]
    if not cross:
        continue
    worst, best = max(cross, key=rss), min(cross, key=rss)
    def show(r):
        e = exact(r)
        return "%s->%s %s (%s)" % (r["db"], r["flight"], f(r["rss_mean_m"]), f(e["rss_mean_m"]) if e else "-")
    same_m = sum(rss(r) for r in same) / len(same) if same else float("nan")
    same_e = [exact(r) for r in same]
    same_em = sum(rss(e) for e in same_e if e) / max(1, len([e for e in same_e if e]))
    cov = min(min(float(r["within_1sigma_n"] or 0), float(r["within_1sigma_e"] or 0)) for r in cross)
    # The navigation solution (nav.csv) against the fixes, on the frames with a fix.
    def nav(rs):
        rs = [r for r in rs if r.get("nav_on_fixes_m") and r.get("nav_fix_mean_m")]
        if not rs:
            return "-"
        return "%.2f / %.2f" % (sum(float(r["nav_on_fixes_m"]) for r in rs) / len(rs),
                                sum(float(r["nav_fix_mean_m"]) for r in rs) / len(rs))
    def legs_turns(rs, agg, keys=("leg_rss_mean_m", "turn_rss_mean_m")):
        out = []
        for k in keys:
            v = [float(r[k]) for r in rs if r.get(k)]
            out.append("%.2f" % agg(v) if v else "-")
        return " / ".join(out)
    mean = lambda v: sum(v) / len(v)
    nav_lt = ("nav_leg_m", "nav_turn_m")
    print("| %s | %s | %s | %s | %.2f | %.2f | %s | %s | %s | %.2f | %d | %s; %s | %s; %s | %s; %s; %s |" % (
        key[0], key[1], key[2], key[3], same_em, same_m, show(worst), show(best),
        pct(sum(int(r["fixes"]) for r in sel), sum(int(r["frames"]) for r in sel)), cov,
        sum(int(r["beyond_5sigma"] or 0) for r in sel), nav(same), nav(cross),
        legs_turns(same, mean), legs_turns(cross, max), legs_turns(same, mean, nav_lt),
        legs_turns(cross, mean, nav_lt), legs_turns(cross, max, nav_lt)))
PY
echo "matrix: $out/matrix.csv; reports: $out/report/"
