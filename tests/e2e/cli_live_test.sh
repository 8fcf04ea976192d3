#!/usr/bin/env bash
# End to end, as an integrator would: the live mode in the loop. A template store of Debian's
# real Landsat scene is served and preloaded; a flight over it is located offline, then played
# into `navmark-onboard fly` by `navmark-onboard replay` at its own pace (the fixes must equal
# the offline ones: nothing dropped) and 4x faster (frames dropped and counted, the solution
# within its sigma), and with the INS on a serial device; gpsd reads fly's NMEA from a
# pseudo-terminal and gpspipe -w shows the positions and errors fly sent; bad INS lines and
# frames are refused and the process goes on.
# Usage: cli_live_test.sh NAVMARK NAVMARK_ONBOARD NAVMARK_SERVER SAMPLE_DATA_DIR [GPSPIPE]
set -uo pipefail
navmark=$1
onboard=$2
server_bin=$3
data=$4
gpspipe=${5:-$(command -v gpspipe || true)}
source "$(dirname "${BASH_SOURCE[0]}")/check_lib.sh"
sample_data "$data"
home=$(mktemp -d /tmp/navmark-live-e2e-XXXXXX)
chmod 755 "$home"
export NAVMARK_HOME=$home
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  wait 2>/dev/null
  "$navmark" db stop >/dev/null 2>&1
  # NAVMARK_E2E_KEEP=1 keeps the folder (logs, runs, gpspipe's JSON) to look at.
  if [[ -z ${NAVMARK_E2E_KEEP:-} ]]; then rm -rf "$home"; else echo "kept $home"; fi
}
trap cleanup EXIT
free_udp_port() { python3 -c 'import socket; s=socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
free_tcp_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }

# The store, served, preloaded: templates of the scene.
"$navmark" db start >/dev/null 2>&1 || { echo "FAILED: db start"; exit 1; }
"$navmark" ingest "$tif" --dem "$dem" --date 2002-07-30 --detector template -q >/dev/null 2>&1
echo "aircraft-live-token-01 aircraft live" >"$home/tokens"
echo "aircraft-live-token-01" >"$home/aircraft.token"
: >"$home/server.log"
"$server_bin" --db "$("$navmark" db url)" --tokens "$home/tokens" --listen 127.0.0.1:0 \
  >"$home/server.log" 2>&1 &
pids+=($!)
port=
for _ in $(seq 100); do
  port=$(sed -n 's/.*listening on port \([0-9]*\).*/\1/p' "$home/server.log")
  [[ -n $port ]] && break
  sleep 0.1
done
bbox=$(gdalinfo -json "$tif" | python3 -c '
import json, sys
c = json.load(sys.stdin)["wgs84Extent"]["coordinates"][0]
xs, ys = [p[0] for p in c], [p[1] for p in c]
print(f"{min(xs)},{min(ys)},{max(xs)},{max(ys)}")')
"$onboard" preload --server "127.0.0.1:$port" --token-file "$home/aircraft.token" --bbox "$bbox" \
  --zoom 13 --kind template --cache "$home/cache" >/dev/null 2>&1
check "the template preload filled the cache" test -n "$(ls "$home/cache" 2>/dev/null)"
# A flight of 12 frames, one a second (real time: 12 s).
"$navmark" sim "$tif" --dem "$dem" --pattern racetrack --laps 1 --length 3000 --agl 6000 \
  --image-size 480x360 --fx 240 --rate 1 --frames 12 --blur 0.7 --noise 2 --jpeg 90 \
  --out "$home/flight" -q >/dev/null 2>&1
check "the flight is rendered" test "$(wc -l <"$home/flight/poses.csv")" -eq 13
track=(--cache "$home/cache" --zoom 13 --kind template)
"$onboard" locate "$home/flight" "${track[@]}" --out "$home/offline" -q >/dev/null 2>&1
check "offline locate fixes frames" test "$(grep -c ',fix,' "$home/offline/fixes.csv")" -ge 6

# fly FLAGS...: starts fly in the background on fresh ports; sets fly_pid, ins_port, frames.
start_fly() {
  local run=$1
  shift
  ins_port=$(free_udp_port)
  frames=$home/camera-$run
  mkdir -p "$frames"
  "$onboard" fly --frames "$frames" --ins "127.0.0.1:$ins_port" --like "$home/flight" \
    "${track[@]}" --out "$home/$run" --idle-exit 3 -q "$@" >"$home/$run.log" 2>&1 &
  fly_pid=$!
  pids+=($fly_pid)
  # Up to a minute: under the sanitizers on a loaded machine fly takes seconds to start.
  for _ in $(seq 1200); do grep -qs "^fly: INS lines" "$home/$run.log" && break; sleep 0.05; done
}

# At the flight's own pace: every frame navigated, the fixes the offline ones.
nmea_port=$(free_udp_port)
start_fly live1 --nmea "udp:127.0.0.1:$nmea_port"
python3 -c '
import socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("127.0.0.1", int(sys.argv[1])))
s.settimeout(30); out = open(sys.argv[2], "w")
try:
    while True: out.write(s.recv(4096).decode()); out.flush()
except socket.timeout: pass' "$nmea_port" "$home/live1.nmea" &
pids+=($!)
"$onboard" replay "$home/flight" --frames-to "$frames" --ins-to "127.0.0.1:$ins_port" --lead 2 -q \
  >"$home/replay1.log" 2>&1
check "replay plays the flight" grep -q "replayed 12 frames" "$home/replay1.log"
wait "$fly_pid"
check "fly stops when the stream ends, exit 0" test $? -eq 0
cat "$home/live1.log"
check "fly navigated all 12 frames, none dropped" grep -q "flew 12 frames: 12 navigated, .* 0 dropped" "$home/live1.log"
same=$(python3 - "$home/offline/fixes.csv" "$home/live1/fixes.csv" <<'EOF'
import csv, sys
a = list(csv.DictReader(open(sys.argv[1]))); b = list(csv.DictReader(open(sys.argv[2])))
keys = ["frame", "status", "lat_deg", "lon_deg", "height_m", "var_n_m2", "var_e_m2", "inliers"]
bad = [k for x, y in zip(a, b) for k in keys if x[k] != y[k]]
print("same" if len(a) == len(b) and not bad else f"differ: {len(a)} vs {len(b)} rows, {bad[:5]}")
EOF
)
check "live fixes equal offline locate's ($same)" test "$same" = same
check "and the navigation solution too" cmp -s <(cut -d, -f1-9 "$home/offline/nav.csv") \
  <(cut -d, -f1-9 "$home/live1/nav.csv")
check "the journal is written for the upload" test -s "$home/live1/flight.journal"
check "live.csv has a row per frame" test "$(wc -l <"$home/live1/live.csv")" -eq 13
sleep 0.5
check "NMEA went out: GGA, RMC and GST" test "$(grep -c '^\$GPGGA' "$home/live1.nmea")" -ge 12 -a \
  "$(grep -c '^\$GPRMC' "$home/live1.nmea")" -ge 12 -a "$(grep -c '^\$GPGST' "$home/live1.nmea")" -ge 12
check "with a fix (quality 1)" grep -qE '^\$GPGGA,[0-9.]+,[0-9.]+,[NS],[0-9.]+,[EW],1,' "$home/live1.nmea"

# 4x faster, the INS at 10 Hz between frames: the navigator cannot keep up on 2 cores under a
# sanitizer, or sometimes even without; whatever it drops is counted, and what it navigates
# stays within its sigma.
start_fly live4 --nmea "udp:127.0.0.1:$(free_udp_port)"
"$onboard" replay "$home/flight" --frames-to "$frames" --ins-to "127.0.0.1:$ins_port" --lead 2 \
  --speed 4 --ins-rate 10 -q >/dev/null 2>&1
wait "$fly_pid"
cat "$home/live4.log"
seen=$(sed -n 's/^flew \([0-9]*\) frames.*/\1/p' "$home/live4.log")
navd=$(sed -n 's/^flew [0-9]* frames: \([0-9]*\) navigated.*/\1/p' "$home/live4.log")
dropped=$(sed -n 's/.* \([0-9]*\) dropped.*/\1/p' "$home/live4.log")
check "at 4x every frame is seen ($seen) and navigated or dropped ($navd + $dropped)" \
  test "${seen:-0}" -eq 12 -a $((${navd:-0} + ${dropped:-0})) -eq 12
check "live.csv counts the dropped frames" test "$(awk -F, 'NR > 1 { s += $3 } END { print s + 0 }' \
  "$home/live4/live.csv")" -eq "${dropped:--1}"
within=$(python3 - "$home/flight/poses.csv" "$home/live4/nav.csv" <<'EOF'
import csv, math, sys
truth = {r["frame"]: r for r in csv.DictReader(open(sys.argv[1]))}
worst = 0
for r in csv.DictReader(open(sys.argv[2])):
    t = truth[r["frame"]]
    dn = (float(r["lat_deg"]) - float(t["lat_deg"])) * 111320
    de = (float(r["lon_deg"]) - float(t["lon_deg"])) * 111320 * math.cos(math.radians(float(t["lat_deg"])))
    worst = max(worst, abs(dn) / math.sqrt(float(r["var_n_m2"])), abs(de) / math.sqrt(float(r["var_e_m2"])))
print("yes" if worst < 4 else f"no: {worst:.1f} sigma")
EOF
)
check "the solution stays within its sigma at 4x ($within)" test "$within" = yes
# 100x (a frame every 10 ms): faster than the navigator on any machine; it drops frames.
start_fly live100 --nmea "udp:127.0.0.1:$(free_udp_port)"
"$onboard" replay "$home/flight" --frames-to "$frames" --ins-to "127.0.0.1:$ins_port" --lead 2 \
  --speed 100 -q >/dev/null 2>&1
wait "$fly_pid"
dropped=$(sed -n 's/.* \([0-9]*\) dropped.*/\1/p' "$home/live100.log")
check "at 100x the navigator takes the newest frame and drops the rest ($dropped dropped)" \
  test "${dropped:-0}" -ge 1
check "and says so in run.json" grep -qE "\"frames_dropped\": *${dropped:--1}," "$home/live100/run.json"

# gpsd reads fly's NMEA from a pseudo-terminal; gpspipe -w shows what fly sent.
if [[ -z $gpspipe ]] || ! command -v gpsd >/dev/null; then
  echo "FAILED: gpsd or gpspipe missing: run scripts/setup.sh"
  fail=$((fail + 1))
else
  start_fly livegps --nmea "pty:$home/gps" --nmea-rate 2
  for _ in $(seq 1200); do [[ -e $home/gps ]] && break; sleep 0.05; done
  gport=$(free_tcp_port)
  gpsd -N -n -b -S "$gport" -F "$home/gpsd.sock" "$home/gps" >"$home/gpsd.log" 2>&1 &
  pids+=($!)
  # gpspipe connects once: wait until gpsd listens (it takes seconds on a loaded machine).
  for _ in $(seq 200); do
    python3 -c 'import socket, sys; socket.create_connection(("127.0.0.1", int(sys.argv[1])), 1)' \
      "$gport" 2>/dev/null && break
    sleep 0.05
  done
  timeout 40 "$gpspipe" -w -n 200 "127.0.0.1:$gport" >"$home/gpspipe.json" 2>&1 &
  gp=$!
  # and until gpsd has the device open, so that the first sentences are not lost.
  for _ in $(seq 200); do grep -q '"class":"DEVICE"' "$home/gpspipe.json" && break; sleep 0.05; done
  "$onboard" replay "$home/flight" --frames-to "$frames" --ins-to "127.0.0.1:$ins_port" --lead 2 \
    --frames 6 -q >/dev/null 2>&1
  wait "$fly_pid"
  kill $gp 2>/dev/null
  wait $gp 2>/dev/null
  verdict=$(python3 - "$home/gpspipe.json" "$home/livegps/nav.csv" "$home/flight/poses.csv" <<'EOF'
import csv, json, math, sys
tpv, gst = [], []
for line in open(sys.argv[1]):
    try: m = json.loads(line)
    except ValueError: continue
    if m.get("class") == "TPV" and m.get("mode", 0) >= 2 and "lat" in m: tpv.append(m)
    if m.get("class") == "GST" and "lat" in m: gst.append(m)
nav = list(csv.DictReader(open(sys.argv[2])))
if not tpv or not gst or not nav:
    print(f"no: {len(tpv)} TPV with a fix, {len(gst)} GST, {len(nav)} nav rows"); sys.exit()
# Each reported position lies near one fly sent (the solution between frames moves with the
# INS, so compare with the nearest nav.csv row within what the aircraft flies in a second).
def near(m):
    return min(math.hypot((m["lat"] - float(r["lat_deg"])) * 111320,
                          (m["lon"] - float(r["lon_deg"])) * 111320 * math.cos(math.radians(m["lat"])))
               for r in nav)
worst = max(near(m) for m in tpv)
# gpsd's GST lat/lon are the sigmas fly sent, to the centimetre of the sentence: the
# solution's (nav.csv), or before the first frame the INS's own.
ins = next(csv.DictReader(open(sys.argv[3])))
sig = sorted([math.sqrt(float(r["var_n_m2"])) for r in nav] + [math.sqrt(float(ins["ins_var_n_m2"]))])
ok_gst = all(sig[0] - 0.5 <= g["lat"] <= sig[-1] * 1.5 + 1 for g in gst)
print("yes" if worst < 200 and ok_gst else f"no: worst {worst:.0f} m, gst {[g['lat'] for g in gst[:3]]} vs {sig[:3]}")
EOF
)
  check "gpsd reads fly's NMEA: gpspipe -w shows its positions and errors ($verdict)" test "$verdict" = yes
  if [[ $verdict != yes ]]; then
    echo "fly's log:"; cat "$home/livegps.log"; echo "gpsd's log:"; cat "$home/gpsd.log"; echo "gpspipe -w:"; head -c 2000 "$home/gpspipe.json"
  fi
fi

# The INS on a serial device: replay's lines bridged from UDP onto a pseudo-terminal, which fly
# reads as it would /dev/ttyUSB1.
bridge_port=$(free_udp_port)
python3 -c '
import os, pty, socket, sys, tty
m, s = pty.openpty(); tty.setraw(s)
open(sys.argv[2] + ".tmp", "w").write(os.ttyname(s)); os.rename(sys.argv[2] + ".tmp", sys.argv[2])
u = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); u.bind(("127.0.0.1", int(sys.argv[1]))); u.settimeout(30)
try:
    while True: os.write(m, u.recv(65536))
except socket.timeout: pass' "$bridge_port" "$home/serial.name" &
pids+=($!)
for _ in $(seq 100); do [[ -s $home/serial.name ]] && break; sleep 0.05; done
mkdir -p "$home/camera-serial"
"$onboard" fly --frames "$home/camera-serial" --ins "$(cat "$home/serial.name")" --ins-baud 115200 \
  --like "$home/flight" "${track[@]}" --out "$home/liveserial" --idle-exit 3 -q \
  --nmea "udp:127.0.0.1:$(free_udp_port)" >"$home/liveserial.log" 2>&1 &
fly_pid=$!
pids+=($fly_pid)
for _ in $(seq 100); do grep -qs "^fly: INS lines" "$home/liveserial.log" && break; sleep 0.05; done
"$onboard" replay "$home/flight" --frames-to "$home/camera-serial" --ins-to "127.0.0.1:$bridge_port" \
  --lead 2 --frames 4 --ins-rate 20 -q >/dev/null 2>&1
wait "$fly_pid"
cat "$home/liveserial.log"
check "fly reads the INS from a serial device" grep -q "^fly: INS lines on serial /dev/pts/" "$home/liveserial.log"
check "and navigates on it (4 frames, none dropped)" \
  grep -q "^flew 4 frames: 4 navigated, 4 fixes, 0 dropped" "$home/liveserial.log"

# Bad input: INS lines that do not parse, a frame of the wrong size: logged, navigating goes on.
start_fly livebad --nmea "udp:127.0.0.1:$(free_udp_port)"
python3 -c '
import socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
for line in [b"hello\n", b"ins,1,2,3\n", b"ins,nan,1,1,1,1,1,1,1,1,1,0,1,1,1,0,0,0\n"]:
    s.sendto(line, ("127.0.0.1", int(sys.argv[1])))' "$ins_port"
python3 -c 'import zlib, struct, sys
def chunk(t, d): return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d))
raw = b"".join(b"\0" + b"\x80" * 64 for _ in range(48))
open(sys.argv[1], "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 64, 48, 8, 0, 0, 0, 0)) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))' "$home/small.png"
"$onboard" replay "$home/flight" --frames-to "$frames" --ins-to "127.0.0.1:$ins_port" --lead 2 \
  --frames 3 -q >/dev/null 2>&1
cp "$home/small.png" "$frames/.x.tmp" && mv "$frames/.x.tmp" "$frames/2.500000.png"
"$onboard" replay "$home/flight" --frames-to "$frames" --ins-to "127.0.0.1:$ins_port" --lead 0 \
  --frames 1 -q >/dev/null 2>&1 || true
wait "$fly_pid"
rc=$?
cat "$home/livebad.log"
check "bad input does not stop fly (exit $rc)" test $rc -eq 0
check "the INS lines that do not parse are named" grep -q "ins_line_refused" "$home/livebad.log"
check "a frame of the wrong size is refused, saying why" grep -q "64x48 px, the camera is 480x360" "$home/livebad.log"
check "the other frames navigated" grep -qE "^flew [0-9]+ frames: [3-9] navigated" "$home/livebad.log"
out=$("$onboard" fly --frames "$home/nowhere" --out "$home/x" "${track[@]}" --like "$home/flight" 2>&1)
check "fly without its frame folder says what to do" grep -q "does not exist: create it" <<<"$out"
out=$("$onboard" fly --frames "$frames" --out "$home/x" "${track[@]}" 2>&1)
check "fly without a camera says what to give" grep -q "fly needs the camera" <<<"$out"
check "and leaves no run folder" test ! -e "$home/x"

echo "$pass passed, $fail failed"
test "$fail" -eq 0
