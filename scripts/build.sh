#!/usr/bin/env bash
# Configures and builds. Usage: scripts/build.sh [release|asan]   (default: release)
#   release -> build/        RelWithDebInfo, programs in build/bin/
#   asan    -> build-asan/   AddressSanitizer + UndefinedBehaviorSanitizer
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
kind=${1:-release}
case $kind in
  release) dir=$root/build; flags=(-DCMAKE_BUILD_TYPE=RelWithDebInfo) ;;
  asan) dir=$root/build-asan; flags=(-DCMAKE_BUILD_TYPE=Debug -DNAVMARK_SANITIZE=ON -DNAVMARK_BUILD_BENCHMARKS=OFF) ;;
  *) echo "usage: $0 [release|asan]" >&2; exit 2 ;;
esac
cmake -S "$root" -B "$dir" -G Ninja -DNAVMARK_WERROR=ON "${flags[@]}" >/dev/null
cmake --build "$dir" --parallel "$(nproc)"
