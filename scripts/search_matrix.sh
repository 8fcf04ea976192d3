#!/usr/bin/env bash
# The wide-area search across years, leave one year out (issue: find the aircraft over a map of
# another year), through the store, the server and the cache:
#   worlds     `navmark world` from each YEAR's image with the same --seed and --center, so the
#              worlds of every year are the same ground in that year's appearance (one grey
#              band, mixed per patch); with --band N, no world: the images themselves in band N
#              (e.g. NAIP's near-infrared 4), a few km^2 that a wide INS prior overreaches
#   databases  each year's world, as templates and as BRISK keypoints
#   flights    each year's world, `navmark sim` with sensor change, racetracks with banked turns
#              (s50: 640x480, fx 375, 1500 m AGL, 20 deg; s60: the same at 60 m/s, 28 deg), the
#              INS starting --ins-sigma metres (1 sigma) off, so the search extent (3 sigma) is
#              (6 x ins-sigma)^2
#   runs       each flight against every database: `locate --search --kind template` (the new
#              search) and `--kind brisk` (the keypoint search) on the same frames
# Prints one row per run (detection, after the first correct peak, first fix, false handovers,
# fixes after the handover, their mean 3-D RSS, likelihood ms) and, per kind, the worst and
# the best cross-year pair. Writes matrix.csv and, per flight, navmark eval's report.
#
# Usage: scripts/search_matrix.sh IMAGE IMAGE [IMAGE...] [--terrain-height M] [--size 20x20]
#          [--ins-sigma 3000] [--frames 80] [--kinds "template brisk"] [--profiles "s50 s60"]
#          [--seeds "14"] [--band N] [--length 3000] [--cloud FIRST-LAST] [--sim "FLAGS"]
#          [--locate "FLAGS"] [--out DIR]
#   --sim "FLAGS": more navmark sim flags for every flight, e.g. "--ins-attitude-sigma 1"
#   --locate "FLAGS": more navmark locate flags for every run, e.g. "--template-channels orientation"
#   --cloud 30-59: frames 30 to 59 of every flight see only cloud (uniform grey), which breaks
#   tracking's lock: the search must find the aircraft again by itself
#   e.g. scripts/search_matrix.sh naip_2009.tif naip_2012.tif naip_2014.tif --terrain-height 480
# A year is the first 8-digit date (YYYYMMDD) in an image's file name, else the name itself.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
source "$root/scripts/experiment_lib.sh"
kinds="template brisk" profiles="s50 s60" size=20x20 ins_sigma=3000 frames=80 seeds=14
terrain=(--terrain-height 0) band=() length=3000 cloud= sim_flags=() locate_flags=()
out=$root/.navmark/search-matrix
matrix_options 2 0 "--terrain-height:+terrain --size:size --ins-sigma:ins_sigma --frames:frames
  --kinds:kinds --profiles:profiles --seeds:seeds --band:+band --length:length
  --cloud:cloud --sim:@sim_flags --locate:@locate_flags --out:out" "$@"
experiment_out "$out"
cd "$out"
declare -A world_of
image_years
centre=$(bbox_centre "${images[0]}")
mkdir -p "$out/world"
for y in "${years[@]}"; do
  world_of[$y]=$out/world/$y.tif
  if [[ ${#band[@]} -gt 0 ]]; then
    ln -s "${image_of[$y]}" "${world_of[$y]}"
  else
    "$navmark" world --source "${image_of[$y]}" --seed 7 --center "$centre" --size "$size" \
      --gsd 5 --out "${world_of[$y]}" -q >/dev/null
  fi
done
bbox=$("$navmark" sim "${world_of[${years[0]}]}" --print-bbox)


echo "building $(( ${#years[@]} * $(wc -w <<<"$kinds") )) databases and caches..." >&2
for kind in $kinds; do
  for y in "${years[@]}"; do
    name=$kind-$y
    mkdir -p "$out/db/$name"
    start_stack "$name" "$out/db/$name"
    "$navmark" ingest "${world_of[$y]}" "${terrain[@]}" "${band[@]}" --detector "$kind" -q >/dev/null
    start_server "$name" "$out/db/$name"
    "$navmark" preload "${link[@]}" --bbox "$bbox" --cache "$out/cache/$name" --zoom 15 \
      --kind "$kind" >/dev/null 2>>"$out/preload.log"
    stop_stack
  done
done

echo "rendering $(( ${#years[@]} * $(wc -w <<<"$profiles") * $(wc -w <<<"$seeds") )) flights..." >&2
for y in "${years[@]}"; do
  for p in $profiles; do
    for seed in $seeds; do
      # shellcheck disable=SC2046
      "$navmark" sim "${world_of[$y]}" "${terrain[@]}" "${band[@]}" $(profile_flags "$p") --pattern racetrack \
        --heading 90 --length "$length" --rate 0.5 --frames "$frames" --blur 0.7 --noise 2 --gain 1.1 \
        --jpeg 90 --ins-position-sigma "$ins_sigma" --seed "$seed" "${sim_flags[@]}" -q \
        --out "$out/flight/$y-$p-$seed" >/dev/null
      # Its twin with a good prior (INS 10 m off): the same frames, tracked without a search,
      # is what the error after a handover is measured against.
      "$navmark" sim "${world_of[$y]}" "${terrain[@]}" "${band[@]}" $(profile_flags "$p") --pattern racetrack \
        --heading 90 --length "$length" --rate 0.5 --frames "$frames" --blur 0.7 --noise 2 --gain 1.1 \
        --jpeg 90 --ins-position-sigma 10 --seed "$seed" "${sim_flags[@]}" -q \
        --out "$out/flight/$y-$p-$seed-good" >/dev/null
      if [[ -n $cloud ]]; then
        for f in "$out/flight/$y-$p-$seed" "$out/flight/$y-$p-$seed-good"; do
          cloud_frames "$f" "$cloud"
        done
      fi
    done
  done
done

echo "kind,db,flight,profile,seed,gap_years,frames,detection,after_first_peak,first_peak_s,first_fix_s,false_handovers,fixes,fixes_after_handover,frames_after_handover,rss_mean_m,good_prior_rss_mean_m,likelihood_ms_median,track_ms_median,nav_over_fixes,nav_nees_mean" >"$out/matrix.csv"
for y in "${years[@]}"; do
  for p in $profiles; do
    for seed in $seeds; do
      flight=$out/flight/$y-$p-$seed
      runs=()
      for kind in $kinds; do
        for db in "${years[@]}"; do
          run=$out/run/$kind-$db-$y-$p-$seed
          "$navmark" locate "$flight" --cache "$out/cache/$kind-$db" --kind "$kind" --search \
            --out "$run" --label "$kind $db->$y" "${locate_flags[@]}" -q >/dev/null
          runs+=(--run "$run")
          "$navmark" locate "$flight-good" --cache "$out/cache/$kind-$db" --kind "$kind" \
            --out "$run-good" --label "$kind $db->$y" "${locate_flags[@]}" -q >/dev/null
          "$navmark" eval "$flight-good" --run "$run-good" --out "$run-good/eval" --no-plots >/dev/null
        done
      done
      "$navmark" eval "$flight" "${runs[@]}" --out "$out/report/$y-$p-$seed" --no-plots >/dev/null
      python3 - "$out/report/$y-$p-$seed/metrics.csv" "$out/run" "$y" "$p" "$seed" <<'PY' >>"$out/matrix.csv"
import csv, sys
metrics, runs, year, profile, seed = sys.argv[1:]
for m in csv.DictReader(open(metrics)):
    kind, pair = m["run"].split(" ", 1)
    db = pair.split("->")[0]
    run = f"{runs}/{kind}-{db}-{year}-{profile}-{seed}"
    fixes = list(csv.DictReader(open(f"{run}/fixes.csv")))
    # After the handover: from the first fix on.
    first = next((i for i, f in enumerate(fixes) if f["status"] == "fix"), None)
    after = fixes[first:] if first is not None else []
    good = next(csv.DictReader(open(f"{run}-good/eval/metrics.csv")))
    gap = abs(int(year[:4]) - int(db[:4])) if year[:4].isdigit() and db[:4].isdigit() else 0
    print(",".join(str(v) for v in [
        kind, db, year, profile, seed, gap, m["frames"], m["detection_rate"],
        m["detection_rate_after_fix"], m["first_correct_peak_s"], m["time_to_first_fix_s"],
        m["confident_wrong"], m["fixes"], sum(f["status"] == "fix" for f in after), len(after),
        m["rss_mean_m"], good["rss_mean_m"], m["likelihood_ms_median"], m["track_ms_median"],
        (float(m["nav_on_fixes_m"]) / float(m["nav_fix_mean_m"])) if m.get("nav_fix_mean_m") else "",
        m.get("nav_nees_mean", "")]))
PY
    done
  done
done

python3 - "$out/matrix.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
def f(v, fmt="%.1f"):
    try:
        x = float(v)
    except (TypeError, ValueError):
        return "-"
    return "never" if x < 0 else fmt % x
def pct(v):
    try:
        return "%.0f %%" % (100 * float(v))
    except (TypeError, ValueError):
        return "-"
print("| kind | db -> flight | profile | seed | detection | after first peak | first fix (s) | false handovers | fixes after handover | mean 3-D RSS (m) | good prior (m) | likelihood ms |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for r in rows:
    print(f"| {r['kind']} | {r['db']} -> {r['flight']} | {r['profile']} | {r['seed']} | "
          f"{pct(r['detection'])} | {pct(r['after_first_peak'])} | {f(r['first_fix_s'], '%.0f')} | "
          f"{r['false_handovers']} | {r['fixes_after_handover']}/{r['frames_after_handover']} | "
          f"{f(r['rss_mean_m'])} | {f(r['good_prior_rss_mean_m'])} | {f(r['likelihood_ms_median'])} |")
def num(v, default=None):
    try:
        return float(v)
    except (TypeError, ValueError):
        return default
for kind in sorted({r["kind"] for r in rows}):
    for same in (True, False):
        sel = [r for r in rows if r["kind"] == kind and (r["db"] == r["flight"]) == same]
        if not sel:
            continue
        found = [r for r in sel if num(r["first_fix_s"], -1) >= 0]
        det = [num(r["after_first_peak"]) for r in found if num(r["after_first_peak"], -1) >= 0]
        after = [int(r["fixes_after_handover"]) / max(1, int(r["frames_after_handover"])) for r in found]
        ratio = [num(r["rss_mean_m"]) / num(r["good_prior_rss_mean_m"]) for r in found
                 if num(r["rss_mean_m"]) and num(r["good_prior_rss_mean_m"])]
        line = (f"{kind}, {'same year' if same else 'across years'}: found {len(found)}/{len(sel)} "
                f"flights, false handovers {sum(int(r['false_handovers']) for r in sel)}")
        if found:
            line += (f"; detection after the first peak worst {100 * min(det):.0f} % best "
                     f"{100 * max(det):.0f} %; first fix worst {max(num(r['first_fix_s']) for r in found):.0f} s; "
                     f"fixed after handover worst {100 * min(after):.0f} %")
        if ratio:
            line += f"; error / good prior worst {max(ratio):.2f} best {min(ratio):.2f}"
        nav = [num(r.get("nav_over_fixes")) for r in found if num(r.get("nav_over_fixes"))]
        nees = [num(r.get("nav_nees_mean")) for r in found if num(r.get("nav_nees_mean"))]
        if nav:
            line += (f"; navigation solution over the fixes worst {max(nav):.2f} best {min(nav):.2f}, "
                     f"NEES mean {min(nees):.1f}-{max(nees):.1f} (3 if honest)")
        print(line)
PY
echo "matrix: $out/matrix.csv; reports: $out/report/"
