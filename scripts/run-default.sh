#!/usr/bin/env bash
# run-default.sh — `make run`: runs the default case and says where its results are.
set -uo pipefail
exe=$1
case_name=$2
out="runs/${case_name}-$(date +%Y%m%d-%H%M%S)"
"$exe" run "$case_name" -o "$out"
status=$?
if [ $status -eq 0 ]; then
  echo
  echo "siloflow: results in $out/ (summary.json, flow.csv, outlet.csv, fields.pvd)"
  echo "siloflow: figures in $out/figures/"
fi
exit $status
