# Shared by the experiment scripts (sourced, not run): the navmark tools, the common options,
# and a throw-away embedded PostGIS with a navmark-server on a free port.
#   experiment_options "$@"   parses --terrain-height M, --band N and --ingest "FLAGS" (more
#                             flags for navmark ingest, e.g. "--detector-threshold 10") into
#                             the arrays `terrain`, `band` and `ingest_flags`; the rest is
#                             left in `rest`
#   experiment_out DIR        (re)creates DIR as `out`, absolute
#   start_stack NAME DIR      NAVMARK_HOME=DIR/home, db start, sets `url`; then
#   start_server NAME DIR     navmark-server on a free port for DIR/tokens, sets `link` (an
#                             aircraft's) and `operator_link` (an operator's)
#   stop_stack                stops the server and the cluster (also on exit)
#   cloud_frames FLIGHT A-B   frames A to B of a flight folder become uniform grey (cloud)
# NAVMARK_BIN (default build/bin) names the folder of the programs, e.g. a copy that a
# rebuild during a long experiment does not replace.
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
navmark=${NAVMARK_BIN:-$root/build/bin}/navmark
server=${NAVMARK_BIN:-$root/build/bin}/navmark-server
[[ -x $navmark && -x $server ]] || { echo "build first: scripts/build.sh" >&2; exit 1; }

experiment_options() {
  terrain=(--terrain-height 0)
  band=()
  ingest_flags=()
  rest=()
  while [[ $# -gt 0 ]]; do
    case $1 in
      --terrain-height) terrain=(--terrain-height "$2"); shift 2 ;;
      --band) band=(--band "$2"); shift 2 ;;
      --ingest) read -r -a ingest_flags <<<"$2"; shift 2 ;;
      --*) echo "unknown option $1" >&2; exit 2 ;;
      *) rest+=("$1"); shift ;;
    esac
  done
}

experiment_out() {
  rm -rf "$1"
  mkdir -p "$1"
  chmod 755 "$1"
  out=$(realpath "$1")
}

server_pid=
stop_stack() {
  [[ -n $server_pid ]] && kill "$server_pid" 2>/dev/null && wait "$server_pid" 2>/dev/null
  server_pid=
  [[ -n ${NAVMARK_HOME:-} ]] && "$navmark" db stop >/dev/null 2>&1 || true
}
trap stop_stack EXIT

start_stack() {
  export NAVMARK_HOME=$2/home
  mkdir -p "$NAVMARK_HOME"
  chmod 755 "$2" "$NAVMARK_HOME"
  "$navmark" db start >/dev/null
  url=$("$navmark" db url)
}

start_server() {
  local name=$1 dir=$2
  printf '%s\n' "$name-aircraft-0001 aircraft $name" "$name-operator-0001 operator $name" \
    >"$dir/tokens"
  echo "$name-aircraft-0001" >"$dir/aircraft.token"
  echo "$name-operator-0001" >"$dir/operator.token"
  : >"$dir/server.log"
  "$server" --db "$url" --tokens "$dir/tokens" --listen 127.0.0.1:0 >"$dir/server.log" 2>&1 &
  server_pid=$!
  local port=
  for _ in $(seq 50); do
    port=$(sed -n 's/.*listening on port \([0-9]*\).*/\1/p' "$dir/server.log" || true)
    [[ -n $port ]] && break
    sleep 0.2
  done
  [[ -n $port ]] || { cat "$dir/server.log" >&2; exit 1; }
  link=(--server "127.0.0.1:$port" --token-file "$dir/aircraft.token")
  operator_link=(--server "127.0.0.1:$port" --token-file "$dir/operator.token")
}

# Overwrites frames FIRST..LAST of a flight folder with uniform grey PNGs (cloud).
cloud_frames() {
  python3 - "$1" "$2" <<'PY'
import csv, struct, sys, zlib
folder, span = sys.argv[1], sys.argv[2]
first, last = (int(v) for v in span.split("-"))
rows = list(csv.DictReader(open(f"{folder}/poses.csv")))
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
for r in rows:
    if not first <= int(r["frame"]) <= last:
        continue
    path = f"{folder}/{r['image']}"
    with open(path, "rb") as f:
        w, h = struct.unpack(">II", f.read(24)[16:24])
    raw = b"".join(b"\0" + bytes([200]) * w for _ in range(h))
    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)) +
           chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
    open(path + ".tmp", "wb").write(png)
    import os
    os.replace(path + ".tmp", path)
PY
}
