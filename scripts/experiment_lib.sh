# Shared by the experiment scripts (sourced, not run): the navmark tools, the common options,
# and a throw-away embedded PostGIS with a navmark-server on a free port.
#   experiment_options "NAMES" "$@"
#                             an experiment's options: --terrain-height M, --band N and
#                             --ingest "FLAGS" (more flags for navmark ingest, e.g.
#                             "--detector-threshold 10") into the arrays `terrain`, `band` and
#                             `ingest_flags`; -h/--help prints the script's header. The first
#                             words after them become the variables NAMES, as absolute paths
#                             (too few: the header, exit 2); the words after those are left in
#                             `rest`
#   matrix_options MIN MAX "SPECS" "$@"
#                             a matrix's options, -h/--help and those SPECS name (white-space
#                             separated): --flag:var (the value), --flag:@var (its words),
#                             --flag:+var (the array (--flag value), e.g. --terrain-height:+terrain),
#                             --flag:/var (the value's absolute path). Every other word is an
#                             image, MIN to MAX of them (MAX 0: any number), into `images`,
#                             absolute
#   image_years               the year of each of `images` (the first 8-digit date, YYYYMMDD,
#                             in its file name, else the name) into `years`, and `image_of`
#                             (year -> image); two images of one year are refused
#   year_of FILE              prints that year of one file
#   experiment_out DIR        (re)creates DIR as `out`, absolute
#   bbox_centre IMAGE         prints the centre of IMAGE's box, LAT,LON
#   world_pair SIZE           `navmark world` of SIZE (km, e.g. 20x20) around the first image's
#                             centre from each of the first two images: db.tif and flight.tif
#   profile_flags PROFILE     the navmark sim flags of a flight profile: s50 (640x480, fx 375,
#                             1500 m AGL, 50 m/s, 20 deg bank), s60 (the same at 60 m/s, 28 deg),
#                             cam2 (800x600, fx 600, 2000 m AGL, 50 m/s, 20 deg)
#   build_caches DIR "BANDS" "KINDS" DB...
#                             per band, kind and DB (a year, or years joined by +), a throw-away
#                             database of those years' images (image_of, with their dates),
#                             preloaded over `bbox` at zoom 15 into DIR/b<band>-<kind>-<DB>
#   start_stack NAME DIR      NAVMARK_HOME=DIR/home, db start, sets `url`; then
#   start_server NAME DIR     navmark-server on a free port for DIR/tokens, sets `link` (an
#                             aircraft's) and `operator_link` (an operator's)
#   stop_stack                stops the server and the cluster (also on exit)
#   serve NAME IMAGE          start_stack NAME `out`, IMAGE ingested (with `terrain`, `band`
#                             and `ingest_flags`; its first line and landmark count printed),
#                             start_server NAME `out`, and `bbox` the box of IMAGE
#   cloud_frames FLIGHT A-B   frames A to B of a flight folder become uniform grey (cloud)
# NAVMARK_BIN (default build/bin) names the folder of the programs, e.g. a copy that a
# rebuild during a long experiment does not replace.
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
navmark=${NAVMARK_BIN:-$root/build/bin}/navmark
server=${NAVMARK_BIN:-$root/build/bin}/navmark-server
[[ -x $navmark && -x $server ]] || { echo "build first: scripts/build.sh" >&2; exit 1; }

# The script's header comment (its usage).
script_usage() { awk 'NR > 1 && /^#/ { print; next } NR > 1 { exit }' "$0"; }

experiment_options() {
  local -a names
  read -r -a names <<<"$1"
  shift
  terrain=(--terrain-height 0)
  band=()
  ingest_flags=()
  rest=()
  while [[ $# -gt 0 ]]; do
    case $1 in
      --terrain-height) terrain=(--terrain-height "$2"); shift 2 ;;
      --band) band=(--band "$2"); shift 2 ;;
      --ingest) read -r -a ingest_flags <<<"$2"; shift 2 ;;
      -h|--help) script_usage; exit 0 ;;
      --*) echo "unknown option $1 (see --help)" >&2; exit 2 ;;
      *) rest+=("$1"); shift ;;
    esac
  done
  [[ ${#rest[@]} -ge ${#names[@]} ]] || { script_usage; exit 2; }
  local name
  for name in "${names[@]}"; do
    printf -v "$name" '%s' "$(realpath "${rest[0]}")"
    rest=("${rest[@]:1}")
  done
}

matrix_options() {
  local min=$1 max=$2 specs=$3 spec flag var
  shift 3
  local -A kind_of=() var_of=()
  images=()
  for spec in $specs; do
    flag=${spec%%:*} var=${spec#*:}
    case $var in
      [@+/]*) kind_of[$flag]=${var:0:1} var_of[$flag]=${var:1} ;;
      *) kind_of[$flag]== var_of[$flag]=$var ;;
    esac
  done
  while [[ $# -gt 0 ]]; do
    case $1 in
      -h|--help) script_usage; exit 0 ;;
      --*)
        [[ -n ${var_of[$1]:-} ]] || { echo "unknown option $1 (see --help)" >&2; exit 2; }
        [[ $# -ge 2 ]] || { echo "$1 needs a value (see --help)" >&2; exit 2; }
        var=${var_of[$1]}
        case ${kind_of[$1]} in
          =) printf -v "$var" '%s' "$2" ;;
          /) printf -v "$var" '%s' "$(realpath "$2")" ;;
          @) read -r -a "$var" <<<"$2" ;;
          +) eval "$var=(\"\$1\" \"\$2\")" ;;
        esac
        shift 2 ;;
      *) images+=("$(realpath "$1")"); shift ;;
    esac
  done
  local n=${#images[@]}
  [[ $n -ge $min && ($max -eq 0 || $n -le $max) ]] || { script_usage; exit 2; }
}

year_of() {
  local y
  y=$(basename "$1" | grep -oE '[12][0-9]{7}' | head -n 1 | cut -c1-4 || true)
  echo "${y:-$(basename "$1" .tif)}"
}

image_years() {
  declare -gA image_of=()
  years=()
  local image y
  for image in "${images[@]}"; do
    y=$(year_of "$image")
    [[ -z ${image_of[$y]:-} ]] || { echo "two images of $y" >&2; exit 2; }
    image_of[$y]=$image
    years+=("$y")
  done
}

experiment_out() {
  rm -rf "$1"
  mkdir -p "$1"
  chmod 755 "$1"
  out=$(realpath "$1")
}

bbox_centre() {
  "$navmark" sim "$1" --print-bbox | awk -F, '{ printf "%.6f,%.6f", ($2 + $4) / 2, ($1 + $3) / 2 }'
}

world_pair() {
  local centre
  centre=$(bbox_centre "${images[0]}")
  "$navmark" world --source "${images[0]}" --seed 7 --center "$centre" --size "$1" --gsd 5 \
    --out db.tif -q >/dev/null
  "$navmark" world --source "${images[1]}" --seed 7 --center "$centre" --size "$1" --gsd 5 \
    --out flight.tif -q >/dev/null
}

profile_flags() {
  case $1 in
    s50) echo --image-size 640x480 --fx 375 --agl 1500 --speed 50 --max-bank 20 ;;
    s60) echo --image-size 640x480 --fx 375 --agl 1500 --speed 60 --max-bank 28 ;;
    cam2) echo --image-size 800x600 --fx 600 --agl 2000 --speed 50 --max-bank 20 ;;
    *) echo "unknown profile $1 (s50, s60 or cam2)" >&2; exit 2 ;;
  esac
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

build_caches() {
  local dir=$1 bands=$2 kinds=$3 band kind db y name date
  shift 3
  echo "building $(($# * $(wc -w <<<"$bands") * $(wc -w <<<"$kinds"))) databases and caches..." >&2
  for band in $bands; do
    for kind in $kinds; do
      for db in "$@"; do
        name=b$band-$kind-$db
        mkdir -p "$out/db/$name"
        start_stack "$name" "$out/db/$name"
        for y in ${db//+/ }; do
          date=$(basename "${image_of[$y]}" | grep -oE '[12][0-9]{7}' | head -n 1 |
            sed -E 's/(....)(..)(..)/--date \1-\2-\3/' || true)
          # shellcheck disable=SC2086 # $date is empty or two words
          "$navmark" ingest "${image_of[$y]}" "${terrain[@]}" --detector "$kind" --band "$band" \
            $date -q >/dev/null
        done
        start_server "$name" "$out/db/$name"
        "$navmark" preload "${link[@]}" --bbox "$bbox" --cache "$dir/$name" --zoom 15 \
          --kind "$kind" >/dev/null 2>>"$out/preload.log"
        stop_stack
        rm -rf "$out/db/$name"
      done
    done
  done
}

serve() {
  start_stack "$1" "$out"
  "$navmark" ingest "$2" "${terrain[@]}" "${band[@]}" "${ingest_flags[@]}" -q | sed -n '1p;/landmarks :/p'
  start_server "$1" "$out"
  bbox=$("$navmark" sim "$2" --print-bbox)
}
