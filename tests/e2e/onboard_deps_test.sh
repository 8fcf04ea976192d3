#!/usr/bin/env bash
# The aircraft binary links no database, GDAL, PROJ or simulator: its dynamic dependencies
# (ldd) name none of libpq, libgdal, libproj, and its symbols hold nothing of navmark::sim,
# navmark::server, navmark::geodata or navmark::eval. Then it runs: --help lists exactly the
# aircraft's commands.
# Usage: onboard_deps_test.sh PATH/TO/navmark-onboard
set -euo pipefail
bin=$1
fail() { echo "FAIL: $*" >&2; exit 1; }
[[ -x $bin ]] || fail "$bin is not an executable"
deps=$(ldd "$bin")
grep -q 'libgrpc++' <<<"$deps" || fail "ldd shows no libgrpc++: is this the right binary?"
for lib in libpq libgdal libproj libpostgres libecpg libspatialite; do
  if grep -q "$lib" <<<"$deps"; then
    echo "$deps" >&2
    fail "navmark-onboard links $lib"
  fi
done
syms=$(nm -C "$bin")
grep -q 'navmark::client::Navigator' <<<"$syms" || fail "no navmark::client::Navigator in the binary"
for ns in 'navmark::sim::' 'navmark::server::' 'navmark::geodata::' 'navmark::eval::'; do
  if grep -q "$ns" <<<"$syms"; then fail "navmark-onboard holds symbols of $ns"; fi
done
help=$("$bin" --help)
for cmd in preload cache locate upload; do
  grep -qE "^  $cmd( |$)" <<<"$help" || fail "--help does not list '$cmd'"
done
for cmd in db ingest sim world eval; do
  if grep -qE "^  $cmd( |$)" <<<"$help"; then fail "--help lists the ground command '$cmd'"; fi
done
# A ground command is refused, with an error naming it.
if out=$("$bin" ingest x.tif 2>&1); then fail "'ingest' ran on board"; fi
grep -qi 'ingest' <<<"$out" || fail "the refusal of 'ingest' does not name it: $out"
echo "navmark-onboard: no libpq, GDAL, PROJ or simulator; aircraft commands only"
