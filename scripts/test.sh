#!/usr/bin/env bash
# The whole test suite on a fresh machine: install, fetch sample data, build, run every test
# against a real PostgreSQL + PostGIS that the tests start themselves; then the aircraft side
# alone (the onboard-only configuration: it must build and pass without GDAL, PROJ or libpq).
# With --asan (as CI does) the suite runs a third time under AddressSanitizer +
# UndefinedBehaviorSanitizer, and every fuzz target runs for 10 s.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"
"$root/scripts/fetch-sample-data.sh"
"$root/scripts/build.sh" release
(cd "$root/build" && ctest --output-on-failure --parallel 2 --timeout 600)
"$root/scripts/build.sh" onboard
(cd "$root/build-onboard" && ctest --output-on-failure --parallel 2 --timeout 600)
if [[ ${1:-} == --asan ]]; then
  "$root/scripts/build.sh" asan
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  export LSAN_OPTIONS=suppressions=$root/tests/lsan.supp
  (cd "$root/build-asan" && ctest --output-on-failure --parallel 2 --timeout 1200)
  # A short, seeded run of every fuzz target (clang, libFuzzer, ASan + UBSan) from the seeds
  # the real writers make; the long runs are scripts/fuzz.sh's (README "Fuzzing").
  "$root/scripts/fuzz.sh" --seconds 10 --seed 1
fi
