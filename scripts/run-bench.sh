#!/usr/bin/env bash
# run-bench.sh — `make bench`: runs every benchmark executable built in BUILD/bench.
# Each benchmark prints its own figures (wall time, throughput, iterations, ratios);
# results worth keeping go to bench/RESULTS.md by hand, with the date and machine.
set -uo pipefail
build=${1:-build}
echo "siloflow benchmarks on $(uname -n): $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
status=0
found=0
for exe in "$build"/bench/*; do
  [ -f "$exe" ] && [ -x "$exe" ] || continue
  found=1
  echo
  echo "=== $(basename "$exe")"
  "$exe" || status=$?
done
if [ $found -eq 0 ]; then echo "no benchmarks built in $build/bench"; fi
exit $status
