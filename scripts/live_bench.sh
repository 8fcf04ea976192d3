#!/usr/bin/env bash
# The live mode's latency and memory (issue: live on board, "Done when"):
#   map       `navmark world` 20 x 20 km at 5 m from DB_IMAGE, ingested as templates, served and
#             preloaded at zoom 15
#   flight    the same ground from FLIGHT_IMAGE (another year), 640x480 at 1500 m AGL, a frame a
#             second, racetracks with 20-degree turns, --minutes long (60: an hour)
#   offline   `navmark-onboard locate` on the flight, pinned to one core: the per-frame time of
#             the same navigator without the live plumbing (the baseline)
#   live      `navmark-onboard fly` pinned to one core (taskset -c 0), fed by `replay` on the
#             other at --speed times the flight's pace with a 50 Hz INS; its RSS sampled every
#             second from /proc, and its peak from /usr/bin/time -v
# Prints latency from a frame's arrival to its NMEA sentence (p50, p99, max) beside the offline
# per-frame time, frames dropped, fixes live against offline, and RSS at the start, the middle
# and the end of the flight with the peak (bounded: no growth with the flight's length).
#
# Usage: scripts/live_bench.sh DB_IMAGE FLIGHT_IMAGE [--terrain-height M] [--minutes 60]
#          [--speed 4] [--out DIR]
#   e.g. scripts/live_bench.sh naip_2012.tif naip_2014.tif --terrain-height 480
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
source "$root/scripts/experiment_lib.sh"
onboard=${NAVMARK_BIN:-$root/build/bin}/navmark-onboard
minutes=60 speed=4 terrain=(--terrain-height 0) out=$root/.navmark/live-bench images=()
matrix_options 2 2 "--terrain-height:+terrain --minutes:minutes --speed:speed --out:out" "$@"
[[ $(nproc) -ge 2 ]] || { echo "needs two cores: fly on one, replay on the other" >&2; exit 1; }
experiment_out "$out"
cd "$out"
frames=$((minutes * 60))
centre=$("$navmark" sim "${images[0]}" --print-bbox |
  awk -F, '{ printf "%.6f,%.6f", ($2 + $4) / 2, ($1 + $3) / 2 }')
echo "live bench: worlds, templates, preload"
"$navmark" world --source "${images[0]}" --seed 7 --center "$centre" --size 20x20 --gsd 5 --out db.tif -q >/dev/null
"$navmark" world --source "${images[1]}" --seed 7 --center "$centre" --size 20x20 --gsd 5 --out flight.tif -q >/dev/null
bbox=$("$navmark" sim db.tif --print-bbox)
start_stack live "$out"
"$navmark" ingest db.tif "${terrain[@]}" --detector template -q >/dev/null
start_server live "$out"
"$navmark" preload "${link[@]}" --bbox "$bbox" --cache cache --zoom 15 --kind template >/dev/null 2>&1
stop_stack
echo "live bench: a flight of $frames frames (640x480, 1 Hz)"
"$navmark" sim flight.tif "${terrain[@]}" --image-size 640x480 --fx 375 --agl 1500 --speed 50 \
  --max-bank 20 --pattern racetrack --heading 90 --length 6000 --laps $((frames / 300 + 1)) --rate 1 --frames "$frames" \
  --blur 0.7 --noise 2 --gain 1.1 --jpeg 90 --seed 14 --center "$centre" --out flight -q >/dev/null
track=(--cache cache --zoom 15 --kind template)
echo "live bench: offline locate on one core"
taskset -c 0 "$onboard" locate flight "${track[@]}" --out offline -q >/dev/null
echo "live bench: fly on one core, replay at ${speed}x on the other ($((frames / ${speed%.*} / 60)) min)"
ins_port=$(python3 -c 'import socket; s=socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
mkdir -p camera
taskset -c 0 /usr/bin/time -v -o fly.time "$onboard" fly --frames camera \
  --ins "127.0.0.1:$ins_port" --nmea "udp:127.0.0.1:9" --like flight "${track[@]}" --out live \
  --idle-exit 5 -q >fly.log 2>&1 &
fly_pid=$!
for _ in $(seq 200); do grep -q "^fly: INS lines" fly.log && break; sleep 0.05; done
# The RSS of fly itself (time's child), once a second.
pid=$(pgrep -P "$fly_pid" -f "navmark-onboard fly" || echo "$fly_pid")
(while kill -0 "$pid" 2>/dev/null; do
   awk -v t="$(date +%s.%N)" '/^VmRSS/ { print t "," $2 }' "/proc/$pid/status" 2>/dev/null
   sleep 1
 done) >rss.csv &
taskset -c 1 "$onboard" replay flight --frames-to camera --ins-to "127.0.0.1:$ins_port" \
  --speed "$speed" --ins-rate 50 --lead 2 -q >replay.log 2>&1
wait "$fly_pid"
python3 - "$out" "$speed" <<'PY'
import csv, json, statistics, sys
out, speed = sys.argv[1], sys.argv[2]
def pct(v, p):
    v = sorted(v)
    return v[min(len(v) - 1, int(p * len(v)))]
live = list(csv.DictReader(open(f"{out}/live/live.csv")))
lat = [float(r["latency_ms"]) for r in live]
proc = [float(r["process_ms"]) for r in live]
stats = json.load(open(f"{out}/live/run.json"))["settings"]["live"]
off = list(csv.DictReader(open(f"{out}/offline/fixes.csv")))
stage = [sum(float(r[k]) for k in ("extract_ms", "match_ms", "ransac_ms", "refine_ms")) for r in off]
fixes_off = sum(r["status"] == "fix" for r in off)
fixes_live = sum(r["status"] == "fix" for r in csv.DictReader(open(f"{out}/live/fixes.csv")))
rss = [int(l.split(",")[1]) / 1024 for l in open(f"{out}/rss.csv") if "," in l]
peak = next(int(l.split(":")[1]) / 1024 for l in open(f"{out}/fly.time") if "Maximum resident" in l)
n = len(rss)
third = lambda a, b: statistics.median(rss[a:b]) if b > a else float("nan")
print(f"| frames seen | navigated | dropped | fixes live / offline | latency ms p50 / p99 / max | live process ms p50 | offline per-frame ms p50 (baseline) | live / offline p50 |")
print("|---|---|---|---|---|---|---|---|")
print(f"| {stats['frames_seen']} | {len(live)} | {stats['frames_dropped']} | {fixes_live} / {fixes_off} | "
      f"{pct(lat, 0.5):.1f} / {pct(lat, 0.99):.1f} / {max(lat):.1f} | {pct(proc, 0.5):.1f} | "
      f"{statistics.median(stage):.1f} | {pct(lat, 0.5) / statistics.median(stage):.2f} |")
print()
print(f"RSS MB (fly, sampled each second over {n} s at {speed}x): first tenth {third(0, n // 10):.0f}, "
      f"middle tenth {third(n * 9 // 20, n * 11 // 20):.0f}, last tenth {third(n * 9 // 10, n):.0f}, "
      f"peak {peak:.0f} (/usr/bin/time -v)")
PY
