#!/usr/bin/env bash
# run-bench.sh — `make bench`: runs every benchmark executable built in BUILD/bench.
# Each benchmark prints its own figures (wall time, throughput, iterations, ratios) and
# writes them as CSV to BUILD/bench/results/NAME.csv (bench/bench_csv.h); the current
# figures are kept in bench/RESULTS.md, with the command and the machine.
set -uo pipefail
build=${1:-build}
echo "siloflow benchmarks on $(uname -n): $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
status=0
found=0
results="$build/bench/results"
mkdir -p "$results"
for exe in "$build"/bench/*; do
  [ -f "$exe" ] && [ -x "$exe" ] || continue
  found=1
  echo
  echo "=== $(basename "$exe")"
  "$exe" --csv "$results/$(basename "$exe").csv" || status=$?
done
if [ $found -eq 0 ]; then echo "no benchmarks built in $build/bench"; else echo; echo "CSV: $results/"; fi
exit $status
