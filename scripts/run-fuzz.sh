#!/usr/bin/env bash
# run-fuzz.sh BUILD_DIR [SECONDS] — runs each libFuzzer harness of fuzz/ for SECONDS
# (default 60) and fails if any finds a crash, a leak, undefined behaviour or a failed
# check (fuzz/fuzz_check.h).
#
# BUILD_DIR is a build configured with CC=clang -DSF_FUZZ=ON (see `make fuzz`). The seed
# corpus is the built-in cases (cases/*.ini) and fuzz/seeds/load for fuzz_case_load, and
# the --set strings of fuzz/seeds/set for fuzz_case_set, the built-in sweeps (sweeps/*.ini)
# and fuzz/seeds/sweep for fuzz_sweep_load (dictionary fuzz/sweep.dict); inputs that libFuzzer finds are
# kept in fuzz/corpus-work/ (ignored by git) and reused by the next run; a crashing input
# is saved there as crash-*, leak-* or timeout-*. Prints libFuzzer's final statistics,
# among them the number of inputs run (stat::number_of_executed_units), and its last status
# line (cov: coverage counters, ft: features, corp: corpus inputs/bytes).
set -uo pipefail

if [ $# -lt 1 ]; then
  echo "usage: $0 BUILD_DIR [SECONDS]" >&2
  exit 2
fi
build=$1
seconds=${2:-60}
root=$(cd "$(dirname "$0")/.." && pwd)
work=$root/fuzz/corpus-work
failed=0

run_harness() {
  local harness=$1 max_len=$2 dict=$3
  shift 3
  local exe=$build/fuzz/$harness
  if [ ! -x "$exe" ]; then
    echo "run-fuzz: $exe not found (build with CC=clang cmake -DSF_FUZZ=ON)" >&2
    return 1
  fi
  local corpus=$work/$harness artifacts=$work/artifacts-$harness/
  mkdir -p "$corpus" "$artifacts"
  rm -f "$artifacts"crash-* "$artifacts"leak-* "$artifacts"timeout-* "$artifacts"oom-*
  local log=$work/$harness.log
  echo "run-fuzz: $harness for ${seconds}s"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1 \
    "$exe" -max_total_time="$seconds" -max_len="$max_len" -timeout=10 -rss_limit_mb=2048 \
    -dict="$root/fuzz/$dict" -artifact_prefix="$artifacts" -print_final_stats=1 \
    "$corpus" "$@" >"$log" 2>&1
  local status=$?
  grep -E '^(stat::number_of_executed_units|stat::average_exec_per_sec|stat::peak_rss_mb|stat::new_units_added)' "$log" | sed "s/^/  $harness /"
  grep -E '^#[0-9]+' "$log" | tail -1 | sed "s/^/  $harness last: /"
  local found
  found=$(ls "$artifacts" 2>/dev/null | grep -E '^(crash|leak|timeout|oom)-' || true)
  if [ "$status" -ne 0 ] || [ -n "$found" ]; then
    echo "run-fuzz: $harness FAILED (exit $status) ${found:+inputs: $found}" >&2
    grep -E 'ERROR|SUMMARY|fuzz check failed|runtime error' "$log" | head -20 >&2
    echo "  full log: $log" >&2
    return 1
  fi
  echo "run-fuzz: $harness: no crash, no leak, no failed check (corpus now $(ls "$corpus" | wc -l) inputs)"
  return 0
}

run_harness fuzz_case_load 8192 case.dict "$root/cases" "$root/fuzz/seeds/load" || failed=1
run_harness fuzz_case_set 512 case.dict "$root/fuzz/seeds/set" || failed=1
run_harness fuzz_sweep_load 8192 sweep.dict "$root/sweeps" "$root/fuzz/seeds/sweep" || failed=1
exit $failed
