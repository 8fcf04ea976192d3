#!/usr/bin/env bash
# Configures and builds. Usage: scripts/build.sh [release|asan|onboard]   (default: release)
#   release -> build/          RelWithDebInfo, programs in build/bin/
#   asan    -> build-asan/     AddressSanitizer + UndefinedBehaviorSanitizer
#   onboard -> build-onboard/  the aircraft side alone (NAVMARK_ONBOARD_ONLY: no GDAL, PROJ or
#                              PostgreSQL looked for), navmark-onboard and its tests
# Each carries line tables only (NAVMARK_LINE_TABLES_ONLY) and compiles through ccache where it
# is installed; release and onboard use the same flags, so the onboard build's objects are the
# release build's, taken from the cache.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
kind=${1:-release}
case $kind in
  release) dir=$root/build; flags=(-DCMAKE_BUILD_TYPE=RelWithDebInfo) ;;
  # -O0: at -O1 the sanitized tests ran faster, but the build took longer than it saved (a clean
  # CI run 74 min against 61); sanitized tests get longer time limits instead (tests/CMakeLists).
  asan) dir=$root/build-asan; flags=(-DCMAKE_BUILD_TYPE=Debug -DNAVMARK_SANITIZE=ON -DNAVMARK_BUILD_BENCHMARKS=OFF) ;;
  onboard) dir=$root/build-onboard; flags=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DNAVMARK_ONBOARD_ONLY=ON) ;;
  *) echo "usage: $0 [release|asan|onboard]" >&2; exit 2 ;;
esac
cmake -S "$root" -B "$dir" -G Ninja -DNAVMARK_WERROR=ON -DNAVMARK_LINE_TABLES_ONLY=ON "${flags[@]}" >/dev/null
cmake --build "$dir" --parallel "$(nproc)"
