#!/usr/bin/env bash
# test_sweep_e2e.sh SILOFLOW — an end-to-end sweep of real runs: five coarse (16 cells), short
# (1.6 s: at 16 cells the start-up creep lasts about 1.2 s) pseudo-3D continuum runs, the last
# one impossible (an orifice higher than the silo). Checks: results.csv has one row per run with
# the right states; the failing run is reported with its reason and the exit status says so;
# re-running skips the finished runs; the emitted commands and the SLURM script pass `bash -n`
# and reproduce a run (the same mass flow rate: same binary, case and thread count, and the
# solver is deterministic at a fixed thread count, so only the JSON round trip could differ, and
# it is exact; the 1e-9 relative tolerance is slack for that); the figures are PNG files; the
# report holds the fitted constants that the command printed.
set -u
exe=${1:?usage: test_sweep_e2e.sh SILOFLOW}
tmp=$(mktemp -d /tmp/sf_sweep_e2e.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp" || exit 1
export OMP_NUM_THREADS=1
failures=0
check() {
  local what=$1
  shift
  if "$@"; then echo "ok      $what"; else echo "FAILED  $what"; failures=$((failures + 1)); fi
}
q_of() { # the mass_flow_rate of a summary.json
  grep '"mass_flow_rate"' "$1" | head -1 | sed 's/.*:[[:space:]]*//; s/,$//'
}
same() { # same A B: |A - B| <= 1e-9 |B|
  awk -v a="$1" -v b="$2" 'BEGIN { d = a - b; if (d < 0) d = -d; m = b < 0 ? -b : b; exit !(a != "" && d <= 1e-9 * m) }'
}
is_png() { test "$(head -c 8 "$1" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a; }

cat > e2e.ini <<'EOF'
[sweep]
name = e2e
description = end-to-end test: 4 coarse short pseudo-3D runs and an impossible one
base = continuum-pseudo3d
mode = zip
output = out
name_keys = D, W
[vary]
orifice.D = 0.4375, 0.75, 0.4375, 0.75, 9
geometry.W = 0.25, 0.25, 1, 1, 1
[set]
material.d = 0.03333333333
numerics.cells = 16
numerics.t_end = 1.6
output.field_interval = 0.4
output.surface_interval = 0.4
EOF

start=$(date +%s)
"$exe" sweep e2e.ini -j 2 > sweep1.out 2>&1
rc=$?
cat sweep1.out
check "the sweep exits 2: a run's case is invalid" test $rc -eq 2
check "the impossible run is reported with its reason" grep -q 'FAILED *D=9_W=1 .*exit 2: .*orifice' sweep1.out
check "results.csv: header + 5 rows" test "$(wc -l < out/results.csv)" -eq 6
check "results.csv: 4 runs done" test "$(grep -c '^D=[0-9.]*_W=[0-9.]*,done,' out/results.csv)" -eq 4
check "results.csv: the impossible run failed" grep -q '^D=9_W=1,failed,9,1,.*exit 2' out/results.csv
# results.csv reads back as a table (text columns such as state_hash included) and fits
"$exe" fit --law 3.4 out/results.csv > fit.out 2>&1
rc=$?
cat fit.out
check "results.csv: siloflow fit reads it (exit 0)" test $rc -eq 0
for run in D=0.4375_W=0.25 D=0.75_W=0.25 D=0.4375_W=1 D=0.75_W=1; do
  check "$run has a summary with status ok" grep -q '"status":[[:space:]]*"ok"' "out/$run/summary.json"
done

# Re-running skips the finished runs (and retries only the failed one).
stamp=$(stat -c %Y out/D=0.75_W=1/summary.json)
"$exe" sweep e2e.ini -j 2 --no-analyse > sweep2.out 2>&1
check "the re-run exits 2 again" test $? -eq 2
check "the re-run skips the 4 finished runs" grep -q '4 of 5 runs finished earlier' sweep2.out
check "the re-run starts only the failed run" test "$(grep -c '^started' sweep2.out)" -eq 1
check "a finished run is untouched" test "$(stat -c %Y out/D=0.75_W=1/summary.json)" = "$stamp"

# The analysis and the report.
c_D=$(sed -n 's/.*law 3.4  c_D *= *\([0-9.e+-]*\).*/\1/p' sweep1.out)
check "the sweep printed the fitted c_D" test -n "$c_D"
check "report.md holds c_D = $c_D" grep -q "| 3.4 | c_D | $c_D |" out/report.md
check "report.html holds c_D = $c_D" grep -q "<td>c_D</td><td>$c_D</td>" out/report.html
check "report.html embeds its figures" grep -q 'src="data:image/png;base64,iVBORw0KGgo' out/report.html
check "fits.json has standard errors" grep -q '"standard_errors"' out/analysis/fits.json
check "fits.json flags fits below the R^2 threshold" grep -q '"r2_below_threshold"' out/analysis/fits.json
check "comparison.csv has the R^2 of the profile fits" grep -q ',nu_phi_r2,nu_u_r2$' out/analysis/comparison.csv
check "the report gives the R^2 of each profile exponent" grep -q '^| D=0.75_W=0.25 |.*| [0-9.]* +- [0-9.]*, R^2 [0-9.]*' out/report.md
check "the report flags an exponent fitted below the R^2 threshold" grep -q 'R^2 0\.[0-8][0-9]*: not trusted' out/report.md
npng=0
for png in out/analysis/figures/*.png; do
  check "$(basename "$png") is a PNG with its script and data" is_png "$png"
  test -f "${png%.png}.gp" && test -f "${png%.png}.dat" || { echo "FAILED  ${png%.png}.gp/.dat"; failures=$((failures + 1)); }
  npng=$((npng + 1))
done
check "at least 8 figures" test $npng -ge 8

# --emit commands: valid bash, and a line reproduces its run.
"$exe" sweep e2e.ini --emit commands > emit.out 2>&1
check "--emit commands exits 0" test $? -eq 0
check "commands.txt passes bash -n" bash -n out/commands.txt
line=$(grep -F -- "-o $tmp/out/D=0.75_W=0.25 " out/commands.txt)
check "commands.txt has the line of D=0.75_W=0.25" test -n "$line"
bash -c "${line/-o $tmp\/out\/D=0.75_W=0.25 /-o $tmp/again }" > again.out 2>&1
check "the command line runs" test $? -eq 0
check "... and reproduces the run's flow rate" same "$(q_of again/summary.json)" "$(q_of out/D=0.75_W=0.25/summary.json)"

# --emit slurm: valid bash; a task of a finished run does nothing; a task reruns a run.
"$exe" sweep e2e.ini --emit slurm --emit-file job.slurm > slurm.out 2>&1
check "--emit slurm refuses a sweep with an invalid run" test $? -eq 2
sed -i 's/^orifice.D = .*/orifice.D = 0.4375, 0.75, 0.4375, 0.75, 0.5/' e2e.ini
"$exe" sweep e2e.ini --emit slurm --emit-file job.slurm > slurm.out 2>&1
check "--emit slurm exits 0" test $? -eq 0
check "job.slurm passes bash -n" bash -n job.slurm
bash job.slurm 0 > task0.out 2>&1
check "a finished run's task does nothing" grep -q 'finished already' task0.out
q_before=$(q_of out/D=0.4375_W=1/summary.json)
rm -rf out/D=0.4375_W=1
bash job.slurm 2 > task2.out 2>&1
check "task 2 runs" test $? -eq 0
check "... and records its exit" grep -q '^exit 0$' out/logs/D=0.4375_W=1.exit
check "... and reproduces the run's flow rate" same "$(q_of out/D=0.4375_W=1/summary.json)" "$q_before"

# --collect gathers the runs (the last one, never run, is pending).
"$exe" sweep e2e.ini --collect > collect.out 2>&1
check "--collect exits 0" test $? -eq 0
check "--collect lists 4 done runs" test "$(grep -c '^done' collect.out)" -eq 4
echo "wall time $(( $(date +%s) - start )) s"
echo "$failures failed"
test $failures -eq 0
