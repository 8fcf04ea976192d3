#!/usr/bin/env bash
# Leave one year out across years of the same ground (issue: navigate over imagery of another
# year, in visible light and in turns), through the store, the server and the cache:
#   databases  every single year and every pair of years, per band and landmark kind
#   flights    every year, rendered by `navmark sim` with sensor change (blur, gain, noise,
#              JPEG), racetracks with banked turns:
#                s50   640x480, fx 375, 1500 m AGL, 50 m/s, 20 deg bank
#                s60   the same camera at 60 m/s, 28 deg bank
#                cam2  800x600, fx 600, 2000 m AGL, 50 m/s, 20 deg bank
#   runs       each flight located against the database of its own year (the baseline) and
#              against every database that does not hold its year
# Prints one row per run (fixes all / legs / turns, 3-D RSS mean / median / p95, 1-sigma
# coverage N / E / D, fixes beyond 5 sigma) and, per band and kind, the worst and the best
# cross-year pair. Writes matrix.csv and, per flight, navmark eval's report.
#
# Usage: scripts/cross_year_matrix.sh IMAGE IMAGE [IMAGE...] [--terrain-height M]
#          [--bands "1 4"] [--kinds "brisk template"] [--profiles "s50 s60 cam2"] [--rate HZ]
#          [--out DIR]
#   e.g. scripts/cross_year_matrix.sh naip_2009.tif naip_2012.tif naip_2014.tif --terrain-height 480
# A year is the first 8-digit date (YYYYMMDD) in an image's file name, else the name itself.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
source "$root/scripts/experiment_lib.sh"
bands="1 4" kinds="brisk template" profiles="s50 s60 cam2" rate=0.5 terrain=(--terrain-height 0)
out=$root/.navmark/cross-year-matrix
matrix_options 2 0 "--terrain-height:+terrain --bands:bands --kinds:kinds --profiles:profiles
  --rate:rate --out:out" "$@"
experiment_out "$out"
cd "$out"
image_years
# Databases: each year alone and each pair.
dbs=()
for ((i = 0; i < ${#years[@]}; ++i)); do
  dbs+=("${years[i]}")
  for ((j = i + 1; j < ${#years[@]}; ++j)); do dbs+=("${years[i]}+${years[j]}"); done
done
bbox=$("$navmark" sim "${images[0]}" --print-bbox)


build_caches "$out/cache" "$bands" "$kinds" "${dbs[@]}"
du -sk "$out"/cache/* | sed "s|$out/cache/||" >"$out/cache_kb.txt"

echo "rendering $(( ${#years[@]} * $(wc -w <<<"$bands") * $(wc -w <<<"$profiles") )) flights..." >&2
for band in $bands; do
  for y in "${years[@]}"; do
    for p in $profiles; do
      # shellcheck disable=SC2046
      "$navmark" sim "${image_of[$y]}" "${terrain[@]}" --band "$band" $(profile_flags "$p") \
        --pattern racetrack --heading 90 --length 1500 --rate "$rate" --blur 0.7 --noise 2 \
        --gain 1.1 --jpeg 90 --seed 14 -q --out "$out/flight/b$band-$y-$p" >/dev/null
    done
  done
done

echo "band,kind,db,flight,profile,gap_years,frames,fixes,leg_frames,leg_fixes,turn_frames,turn_fixes,rss_mean_m,rss_median_m,rss_p95_m,within_1sigma_n,within_1sigma_e,within_1sigma_d,beyond_5sigma,track_ms_median" >"$out/matrix.csv"
for band in $bands; do
  for y in "${years[@]}"; do
    for p in $profiles; do
      flight=$out/flight/b$band-$y-$p
      runs=()
      for kind in $kinds; do
        for db in "${dbs[@]}"; do
          # Its own year alone (the baseline), or databases without its year.
          if [[ $db != "$y" && "+$db+" == *"+$y+"* ]]; then continue; fi
          run=$out/run/b$band-$kind-$db-$y-$p
          "$navmark" locate "$flight" --cache "$out/cache/b$band-$kind-$db" --kind "$kind" \
            --out "$run" --label "$kind $db->$y" -q >/dev/null
          runs+=(--run "$run")
        done
      done
      "$navmark" eval "$flight" "${runs[@]}" --out "$out/report/b$band-$y-$p" --no-plots >/dev/null
      # metrics.csv columns: see eval/report.cc (MetricsCsv).
      tail -n +2 "$out/report/b$band-$y-$p/metrics.csv" | while IFS=, read -r label frames fixes \
        _rate _n _e _d rss_mean rss_median rss_p95 _h _inl w_n w_e w_d ms _sf _dr _dra _ttf _cw \
        _lm _lmm leg_frames leg_fixes turn_frames turn_fixes beyond _rest; do
        kind=${label%% *} pair=${label#* } db=${pair%->*}
        gap=0
        for d in ${db//+/ }; do
          g=$(( ${y:0:4} > ${d:0:4} ? ${y:0:4} - ${d:0:4} : ${d:0:4} - ${y:0:4} ))
          (( gap == 0 || g < gap )) && gap=$g
        done
        echo "$band,$kind,$db,$y,$p,$gap,$frames,$fixes,$leg_frames,$leg_fixes,$turn_frames,$turn_fixes,$rss_mean,$rss_median,$rss_p95,$w_n,$w_e,$w_d,$beyond,$ms"
      done >>"$out/matrix.csv"
    done
  done
done

# The table, then the worst and best cross-year pair per band and kind.
python3 - "$out/matrix.csv" "$out/cache_kb.txt" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
def f(v, fmt="%.1f"):
    return fmt % float(v) if v not in ("", None) else "-"
def pct(a, b):
    return "%d/%d (%.0f%%)" % (int(a), int(b), 100.0 * int(a) / int(b)) if int(b) else "-"
print("| band | kind | db -> flight | profile | fixes | legs | turns | RSS mean / median / p95 (m) | within 1σ N / E / D | > 5σ | ms p50 |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for r in rows:
    print("| %s | %s | %s -> %s | %s | %s | %s | %s | %s / %s / %s | %s / %s / %s | %s | %s |" % (
        r["band"], r["kind"], r["db"], r["flight"], r["profile"], pct(r["fixes"], r["frames"]),
        pct(r["leg_fixes"], r["leg_frames"]), pct(r["turn_fixes"], r["turn_frames"]),
        f(r["rss_mean_m"]), f(r["rss_median_m"]), f(r["rss_p95_m"]),
        f(r["within_1sigma_n"], "%.2f"), f(r["within_1sigma_e"], "%.2f"),
        f(r["within_1sigma_d"], "%.2f"), r["beyond_5sigma"] or "-", f(r["track_ms_median"])))
print()
print("| band | kind | same year: fixes, RSS mean | across years: worst pair | best pair | all cross-year frames fixed | turns | legs | beyond 5σ |")
print("|---|---|---|---|---|---|---|---|---|")
for band in sorted({r["band"] for r in rows}):
    for kind in sorted({r["kind"] for r in rows}):
        sel = [r for r in rows if r["band"] == band and r["kind"] == kind]
        same = [r for r in sel if r["gap_years"] == "0"]
        cross = [r for r in sel if r["gap_years"] != "0"]
        if not cross:
            continue
        def rate(r):
            return int(r["fixes"]) / max(1, int(r["frames"]))
        # Per pair (database -> flight year), over the profiles.
        pairs = {}
        for r in cross:
            k = r["db"] + "->" + r["flight"]
            a = pairs.setdefault(k, [0, 0])
            a[0] += int(r["fixes"]); a[1] += int(r["frames"])
        worst = min(pairs.items(), key=lambda kv: kv[1][0] / max(1, kv[1][1]))
        best = max(pairs.items(), key=lambda kv: kv[1][0] / max(1, kv[1][1]))
        s = lambda key: sum(int(r[key]) for r in cross)
        sf, sn = sum(int(r["fixes"]) for r in same), sum(int(r["frames"]) for r in same)
        means = [float(r["rss_mean_m"]) for r in same if r["rss_mean_m"]]
        print("| %s | %s | %s, %s m | %s %s | %s %s | %s | %s | %s | %d of %d fixes |" % (
            band, kind, pct(sf, sn), "%.1f" % (sum(means) / len(means)) if means else "-",
            worst[0], pct(*worst[1]), best[0], pct(*best[1]), pct(s("fixes"), s("frames")),
            pct(s("turn_fixes"), s("turn_frames")), pct(s("leg_fixes"), s("leg_frames")),
            sum(int(r["beyond_5sigma"] or 0) for r in cross), s("fixes")))
print()
print("cache size per database (kB, the whole 4.7 x 3.6 km area at zoom 15):")
for line in open(sys.argv[2]):
    print("  " + line.strip())
PY
echo "matrix: $out/matrix.csv; reports: $out/report/"
