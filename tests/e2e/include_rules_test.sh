#!/usr/bin/env bash
# The layout's include rules (docs/architecture.md, "What may include what"), checked on the
# sources so that a violation fails the suite rather than waiting for a reviewer's grep:
#   - the aircraft side (common, features, flight, client) includes nothing of server/,
#     geodata/, sim/, eval/ or plan/, and no GDAL, OGR, PROJ or libpq header;
#   - client/pose (the minimal solvers and refinement) includes no other part of client/;
#     client/match nothing above it; client/track (one frame's fix) nothing of the search,
#     the recorder, fusion or the navigator; cache, recorder and fusion nothing else of
#     client/;
#   - no library outside server/ includes server/ headers, except the ground tool's database
#     commands (cli/db_command.cc, cli/ingest_command.cc, cli/home.*);
#   - sim/, eval/ and plan/ include nothing of server/; the store, the service and the
#     embedded cluster nothing of geodata/ (navmark-server links no GDAL or PROJ).
# Usage: include_rules_test.sh SOURCE_DIR
set -uo pipefail
cd "$1" || exit 2
failed=0
# report NAME HITS: the check passed when HITS is empty, else it failed and they are named.
report() {
  if [[ -n $2 ]]; then
    echo "FAILED: $1:"
    sed 's/^/  /' <<<"$2"
    failed=1
  else
    echo "ok - $1"
  fi
}
# rule NAME DIRS... -- PATTERN: no file under DIRS has an #include matching PATTERN.
rule() {
  local name=$1 dirs=() pattern
  shift
  while [[ $1 != -- ]]; do dirs+=("$1"); shift; done
  pattern=$2
  report "$name" "$(grep -rnE --include='*.h' --include='*.cc' "^#include [<\"]($pattern)" \
    "${dirs[@]}" 2>/dev/null || true)"
}
rule "the aircraft side includes no ground-side code" common features flight client \
  -- 'server/|geodata/|sim/|eval/|plan/'
rule "the aircraft side includes no GDAL, OGR, PROJ or libpq" common features flight client \
  -- 'gdal|ogr_|ogrsf|cpl_|proj\.h|proj/|libpq|postgres'
rule "client/pose (the solvers) includes no other part of client/" client/pose \
  -- 'client/(match|search|cache|track|recorder|fusion|live)/|client/navigator|client/camera_check'
rule "client/match includes nothing above it" client/match \
  -- 'client/(pose|search|cache|track|recorder|fusion|live)/|client/navigator'
rule "client/track includes nothing of the search, the recorder, fusion or the navigator" client/track \
  -- 'client/(search|recorder|fusion|live)/|client/navigator|client/camera_check'
rule "client/cache, recorder and fusion stand alone in client/" client/cache client/recorder client/fusion \
  -- 'client/(match|pose|search|track)/|client/navigator'
rule "client/fusion includes no other part of client/" client/fusion \
  -- 'client/(match|pose|search|cache|recorder)/'
rule "sim, eval and plan include nothing of server" sim eval plan -- 'server/'
rule "the store, the service and the embedded cluster include no raster code (no GDAL)" \
  server/store server/service server/embedded -- 'geodata/|gdal|ogr_|cpl_|proj\.h'
# Outside server/: only the ground tool's database commands.
report "outside server/, only the ground tool's database commands include server/" "$(
  grep -rlE --include='*.h' --include='*.cc' '^#include "server/' common features flight client \
    sim eval plan geodata calib cli 2>/dev/null |
    grep -vE '^cli/(db_command|ingest_command|home)\.(cc|h)$' || true)"
exit $failed
