#!/usr/bin/env bash
# test_sweep_thin.sh SILOFLOW — the built-in quick sweep over D of the thin silo end to end
# (thin-D-quick: three 3D sphere runs of discrete-3d-thin-quick's silo, 800 spheres, 0.4 s, and
# their three pseudo-3D continuum twins; about 3 minutes on 2 loaded cores, slow tier). Checks:
# every run done; analysis/thin-silo.csv has one row per D in increasing order, with a positive
# flow rate and standard error for the spheres and for the twin at the same D and W, and the
# correlation equal to `siloflow predict --geometry rect` at the row's D, W, d and measured phi_b
# (its own evaluation; 1e-8 relative: the csv writes D, W, d and phi_b with 10 digits);
# the report's Q(D) section and the 3D figures are written (valid PNG); the results hold the 3D
# runs' dimension 3; a second invocation skips every run.
set -u
exe=${1:?usage: test_sweep_thin.sh SILOFLOW}
tmp=$(mktemp -d /tmp/sf_sweep_thin.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp" || exit 1
export OMP_NUM_THREADS=1 SILOFLOW_CACHE="$tmp/cache" OMP_WAIT_POLICY=passive
failures=0
check() {
  local what=$1
  shift
  if "$@"; then echo "ok      $what"; else echo "FAILED  $what"; failures=$((failures + 1)); fi
}
# column FILE NAME: the values of column NAME (header on the first non-comment line)
column() {
  awk -F, -v col="$2" '/^#/ { next } !h { for (i = 1; i <= NF; i++) if ($i == col) c = i; h = 1; next }
    { print $c }' "$1"
}

"$exe" sweep thin-D-quick -j 2 --threads 1 -o out > sweep.log 2>&1
rc=$?
check "the sweep succeeds (exit $rc)" test "$rc" -eq 0
check "six runs done" test "$(grep -c ',done,' out/results.csv)" -eq 6
csv=out/analysis/thin-silo.csv
check "thin-silo.csv has three rows" test "$(column "$csv" D | wc -l)" -eq 3
check "rows in increasing D" test "$(column "$csv" D | tr '\n' ' ')" = "0.006 0.008 0.01 "
paste -d' ' <(column "$csv" D) <(column "$csv" W) <(column "$csv" d) <(column "$csv" phi_b) \
  <(column "$csv" Q) <(column "$csv" Q_err) <(column "$csv" Q_correlation) \
  <(column "$csv" Q_pseudo3d) <(column "$csv" Q_pseudo3d_err) > rows.txt
while read -r D W d phi Q Qe Qc Qp Qpe; do
  check "D = $D: Q > 0 with a standard error" awk -v q="$Q" -v e="$Qe" 'BEGIN { exit !(q > 0 && e > 0 && e < q) }'
  check "D = $D: a pseudo-3D twin with Q > 0" awk -v q="$Qp" -v e="$Qpe" 'BEGIN { exit !(q > 0 && e >= 0) }'
  predicted=$("$exe" predict --geometry rect --D "$D" --W "$W" --d "$d" --phi "$phi" --json |
    sed -n 's/.*"mass_flow_rate"[^0-9.eE+-]*\([0-9.eE+-]*\).*/\1/p' | head -1)
  check "D = $D: the correlation is siloflow predict's ($Qc, $predicted)" \
    awk -v a="$Qc" -v b="$predicted" 'BEGIN { r = (a - b) / b; if (r < 0) r = -r; exit !(b > 0 && r < 1e-8) }'
done < rows.txt
check "report has the Q(D) section" grep -q 'Thin silo: Q(D) of the 3D spheres' out/report.md
for f in Q_vs_D_thin QA_vs_A_3d; do
  check "figure $f is a PNG" bash -c "head -c 8 out/analysis/figures/$f.png | od -An -c | grep -q 'P   N   G'"
done
check "comparison.csv names the group discrete-3d" grep -q ',discrete-3d,' out/analysis/comparison.csv
"$exe" sweep thin-D-quick -j 2 --threads 1 -o out > again.log 2>&1
check "a second invocation skips every run" grep -q '6 finished earlier, 0 done now' again.log
if [ "$failures" -ne 0 ]; then
  echo "--- sweep.log"
  tail -30 sweep.log
  exit 1
fi
