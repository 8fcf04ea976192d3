#!/usr/bin/env bash
# The whole test suite on a fresh machine: install, fetch sample data, build, run every test
# against a real PostgreSQL + PostGIS that the tests start themselves; then the aircraft side
# alone (the onboard-only configuration: it must build and pass without GDAL, PROJ or libpq).
# With --asan (as CI does) the suite runs a third time under AddressSanitizer +
# UndefinedBehaviorSanitizer, and every fuzz target runs for 10 s.
# Each stage's time is printed at the end (and on a failure, up to the stage that failed).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
# ctest runs this many tests at once: the suite's tests wait on servers, clusters and child
# processes for much of their time, so one more than the cores keeps both busy (docs/development.md).
jobs=${NAVMARK_TEST_JOBS:-$(($(nproc) + 1))}

stages=()
stage() {  # stage NAME command...: runs it and records its wall time
  local name=$1 start=$SECONDS
  shift
  "$@"
  stages+=("$(printf '%-16s %5d s' "$name" $((SECONDS - start)))")
}
report() {
  local rc=$?
  echo "test.sh: stage times (wall)"
  for s in "${stages[@]}"; do echo "  $s"; done
  printf '  %-16s %5d s%s\n' total "$SECONDS" "$([[ $rc -ne 0 ]] && echo " (failed, exit $rc)")"
}
trap report EXIT
run_ctest() {  # run_ctest BUILD_DIR TIMEOUT
  (cd "$1" && ctest --output-on-failure --parallel "$jobs" --timeout "$2")
}

stage setup "$root/scripts/setup.sh"
stage sample-data "$root/scripts/fetch-sample-data.sh"
stage build-release "$root/scripts/build.sh" release
stage test-release run_ctest "$root/build" 600
stage build-onboard "$root/scripts/build.sh" onboard
stage test-onboard run_ctest "$root/build-onboard" 600
if [[ ${1:-} == --asan ]]; then
  stage build-asan "$root/scripts/build.sh" asan
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  export LSAN_OPTIONS=suppressions=$root/tests/lsan.supp
  stage test-asan run_ctest "$root/build-asan" 1200
  # A short, seeded run of every fuzz target (clang, libFuzzer, ASan + UBSan) from the seeds
  # the real writers make; the long runs are scripts/fuzz.sh's (docs/development.md, "Fuzzing").
  stage fuzz "$root/scripts/fuzz.sh" --seconds 10 --seed 1
fi
