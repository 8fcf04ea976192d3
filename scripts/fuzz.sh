#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/) with clang, ASan and UBSan in build-fuzz/, and runs each
# from its corpus (seeded on first use by the target itself, from the real writers).
# Usage: scripts/fuzz.sh [--runs N | --seconds S] [--seed N] [--ubsan-only] [TARGET...]
#   --runs N      stop each target after N executions (default: 60 s each, all targets)
#   --seconds S   stop each target after S seconds
#   --seed N      libFuzzer's random seed (CI: a short run with a fixed seed, so it is repeatable)
#   --ubsan-only  build without ASan (so no leak or memory-error checks), in build-fuzz-ubsan/,
#                 for long campaigns: about 2x the executions/s of fuzz_server_config
#   TARGET       fuzz_requests or requests, fuzz_flight_journal or flight_journal, ... (fuzz/)
# A crash, leak or failed property stops with the input saved in build-fuzz/crashes/TARGET/;
# replay it with build-fuzz/bin/TARGET FILE (or build-fuzz-ubsan/bin/). Corpora grow in
# build-fuzz/corpus/TARGET/, shared by both builds.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
limit=(-max_total_time=60)
seed=()
targets=()
sanitizers=address,undefined
while [[ $# -gt 0 ]]; do
  case $1 in
    --runs) limit=(-runs="$2"); shift 2 ;;
    --seconds) limit=(-max_total_time="$2"); shift 2 ;;
    --seed) seed=(-seed="$2"); shift 2 ;;
    --ubsan-only) sanitizers=undefined; shift ;;
    -h|--help) sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done
known="fuzz_requests fuzz_resume_token fuzz_tokens_file fuzz_server_config fuzz_flight_journal fuzz_tile_cache_entry fuzz_flight_folder"
for i in "${!targets[@]}"; do
  [[ ${targets[$i]} == fuzz_* ]] || targets[$i]=fuzz_${targets[$i]}  # flight_journal = fuzz_flight_journal
  [[ " $known " == *" ${targets[$i]} "* ]] ||
    { echo "fuzz.sh: unknown target ${targets[$i]} (known: $known)" >&2; exit 2; }
done
if [[ ${#targets[@]} -eq 0 ]]; then
  read -r -a targets <<<"$known"
fi
# The corpora and crashes are shared by both builds; only the binaries differ.
out=$root/build-fuzz
dir=$out
[[ $sanitizers == undefined ]] && dir=$root/build-fuzz-ubsan
command -v clang++-14 >/dev/null || { echo "fuzz.sh: clang++-14 is missing: run scripts/setup.sh" >&2; exit 1; }
cmake -S "$root" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 -DNAVMARK_FUZZ=ON \
  -DNAVMARK_FUZZ_SANITIZERS="$sanitizers" -DNAVMARK_LINE_TABLES_ONLY=ON \
  -DNAVMARK_BUILD_TESTS=OFF -DNAVMARK_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$dir" --target navmark_fuzzers --parallel "$(nproc)"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
printf '%-24s %12s %10s %8s %s\n' target executions exec/s corpus result
failed=0
for t in "${targets[@]}"; do
  corpus=$out/corpus/$t crashes=$out/crashes/$t log=$out/logs/$t.log
  mkdir -p "$corpus" "$crashes" "$(dirname "$log")"
  if [[ -z $(ls -A "$corpus") ]]; then NAVMARK_FUZZ_SEEDS=$corpus "$dir/bin/$t" -runs=0 "$corpus" >/dev/null 2>&1; fi
  result=clean
  "$dir/bin/$t" "${limit[@]}" "${seed[@]}" -rss_limit_mb=2048 -timeout=25 -print_final_stats=1 \
    -artifact_prefix="$crashes/" "$corpus" >"$log" 2>&1 || { result="FAILED: see $log"; failed=1; }
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  printf '%-24s %12s %10s %8s %s\n' "$t" "${execs:-?}" "${rate:-?}" "$(ls "$corpus" | wc -l)" "$result"
done
exit $failed
