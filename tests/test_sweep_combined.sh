#!/usr/bin/env bash
# test_sweep_combined.sh SILOFLOW — a combined sweep ([sweep] parts) of real runs: the built-in
# quick continuum 2D sweep (three coarse, short runs) and a sweep file of two small discrete 2D
# runs (800 disks of 6 mm, 1600 steps, NLGS cap 100: enough for a steady window, a few seconds
# each). Checks: the runs lie in each part's own layout (OUT/PART/RUN, logs and progress files
# in OUT/PART/logs)
# with their own base cases; results.csv has one row per run with the union of the varied keys,
# empty where a part does not vary a key; the comparison table and the report hold both
# solvers; re-running skips everything, and so does the part run alone on its directory (the
# layouts are the same), and another combination finds the part through [outputs]; the emitted commands and SLURM script pass `bash -n` and name each
# run's own base case.
set -u
exe=${1:?usage: test_sweep_combined.sh SILOFLOW}
tmp=$(mktemp -d /tmp/sf_sweep_combined.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp" || exit 1
export OMP_NUM_THREADS=1 SILOFLOW_CACHE="$tmp/cache"
failures=0
check() {
  local what=$1
  shift
  if "$@"; then echo "ok      $what"; else echo "FAILED  $what"; failures=$((failures + 1)); fi
}
# cell FILE ROW_PREFIX COLUMN: the value of COLUMN in the first row starting with ROW_PREFIX
cell() {
  awk -F, -v row="$2" -v col="$3" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == col) c = i; next }
    index($0, row) == 1 { print $c; exit }' "$1"
}

cat > disc.ini <<'INI'
[sweep]
name = disc
base = discrete-2d-quick
mode = zip
[vary]
orifice.D = 48mm, 60mm
geometry.L = 144mm, 180mm
[set]
material.d = 6mm
orifice.y0 = 23.1mm
numerics.particles = 800
numerics.steps = 1600
numerics.nlgs_max_iterations = 100
INI
# the continuum part: the built-in quick 2D sweep (3 runs, 16 cells, 1.6 s of flow)
printf '[sweep]\nname = both\nparts = table1-continuum-2d-quick, disc.ini\noutput = out\n' > both.ini
cont=table1-continuum-2d-quick

"$exe" sweep both.ini -j 2 > sweep1.out 2>&1
rc=$?
cat sweep1.out
check "the combined sweep succeeds" test $rc -eq 0
for run in $cont/D=0.4375 $cont/D=0.5625 $cont/D=0.75 disc/D=48mm_L=144mm disc/D=60mm_L=180mm; do
  part=${run%%/*} name=${run#*/}
  check "$run ran in its part's directory" grep -q '"status":[[:space:]]*"ok"' "out/$run/summary.json"
  check "... with its log beside it" test -s "out/$part/logs/$name.log"
done
check "a finished run's progress file says 1 (the runner's ETA reads it)" \
  grep -q '^fraction 1.000000$' out/disc/logs/D=48mm_L=144mm.progress
check "a continuum run used its part's base" grep -q "run continuum-2d -o out/$cont/D=0.75" out/$cont/logs/D=0.75.log
check "a discrete run used its part's base" grep -q 'run discrete-2d-quick -o out/disc/D=48mm_L=144mm' \
  out/disc/logs/D=48mm_L=144mm.log
check "results.csv: header + 5 rows" test "$(wc -l < out/results.csv)" -eq 6
check "results.csv: rows named PART/RUN" test "$(grep -c "^\($cont\|disc\)/.*,done," out/results.csv)" -eq 5
check "results.csv: the union of the keys" grep -q '^run,state,orifice.D,geometry.L,' out/results.csv
near() { awk -v a="$1" -v b="$2" 'BEGIN { d = a - b; exit !(a != "" && d < 1e-12 && -d < 1e-12) }'; }
check "results.csv: a discrete run has its L (SI)" near "$(cell out/results.csv disc/D=48mm 'geometry.L')" 0.144
check "results.csv: a continuum run has no L of a part's" test -z "$(cell out/results.csv $cont/D=0.75 'geometry.L')"
check "results.csv: and its own D" near "$(cell out/results.csv $cont/D=0.75 'orifice.D')" 0.75
check "comparison: the continuum runs" test "$(grep -c "^$cont/.*,continuum-2d," out/analysis/comparison.csv)" -eq 3
check "comparison: the discrete runs" test "$(grep -c '^disc/.*,discrete-2d,' out/analysis/comparison.csv)" -eq 2
check "the report names the combination" grep -q 'Combined sweep both' out/report.md
check "... and both parts with their bases" \
  sh -c "grep -q 'Part $cont from builtin:$cont: base case continuum-2d' out/report.md && grep -q 'Part disc from .*base case discrete-2d-quick' out/report.md"
# the per-run figures of both solvers: the continuum runs' under the plain names, the discrete
# runs' with _discrete (fields are named by run index: the discrete runs are runs 3 and 4)
figs=out/analysis/figures
for f in outlet_u outlet_u_discrete outlet_phi_discrete stagnant_limits stagnant_limits_discrete \
  field_0 field_3 field_4 nu_vs_Dd; do
  check "figure $f.png is a PNG" sh -c "head -c 8 $figs/$f.png | od -An -tx1 | grep -q '89 50 4e 47 0d 0a 1a 0a'"
done
# stagnant_limits_discrete.dat holds every row of both discrete runs' stagnant.csv (awk: same
# numbers, whatever their format); the continuum figure none of them
rows() { awk -F, 'FNR > 1 { printf "%.12g %.12g\n", $1, $2 }' "$@" | sort; }
dat() { awk '!/^#/ && NF == 2 { printf "%.12g %.12g\n", $1, $2 }' "$1" | sort; }
rows out/disc/D=48mm_L=144mm/stagnant.csv out/disc/D=60mm_L=180mm/stagnant.csv > want.txt
dat $figs/stagnant_limits_discrete.dat > got.txt
check "stagnant_limits_discrete: the discrete runs' stagnant.csv, row for row" cmp -s want.txt got.txt
check "stagnant_limits: none of the discrete rows" test "$(dat $figs/stagnant_limits.dat | comm -12 - want.txt | wc -l)" -eq 0
check "nu_vs_Dd: nu_u of each run with a fitted profile (continuum and discrete)" \
  test "$(grep -c '^# index [0-9]*: series nu_u, ' $figs/nu_vs_Dd.dat)" -ge 2
# field figures show at most the bottom 4 L of the silo (flow_field.h): L = 0.144 m for the
# discrete runs
ytop() { sed -n 's/^set yrange \[0:\(.*\)\]$/\1/p' "$1"; }
check "the discrete field figure is at most 4 L tall" \
  awk -v h="$(ytop $figs/field_3.gp)" 'BEGIN { exit !(h > 0 && h <= 0.576) }'
check "... and the run's own" awk -v h="$(ytop out/disc/D=48mm_L=144mm/figures/speed_streamlines.gp)" \
  'BEGIN { exit !(h > 0 && h <= 0.576) }'

"$exe" sweep both.ini -j 2 > sweep2.out 2>&1
check "re-running skips all five" grep -q '5 of 5 runs finished earlier' sweep2.out
"$exe" sweep disc.ini -o out/disc > sweep3.out 2>&1
check "the part alone finds its runs finished" grep -q '2 of 2 runs finished earlier' sweep3.out
printf '[sweep]\nname = again\nparts = %s, disc.ini\noutput = out2\n[outputs]\ndisc = out/disc\n' "$cont" > again.ini
"$exe" sweep again.ini --collect > collect.out 2>&1
check "[outputs]: another combination collects the part where it was run" \
  test "$(grep -c '^done *disc/' collect.out)" -eq 2
check "... and the other part where its own output puts it" test "$(grep -c "^pending *$cont/" collect.out)" -eq 3

"$exe" sweep both.ini --emit commands > /dev/null 2>&1
check "--emit commands: one line per run" test "$(grep -vc '^#' out/commands.txt)" -eq 5
check "... each with its own base" \
  sh -c "grep -q ' run continuum-2d -o .*/out/$cont/D=0.4375 ' out/commands.txt && grep -q ' run discrete-2d-quick -o .*/out/disc/D=60mm_L=180mm ' out/commands.txt"
check "... and bash accepts them" bash -n out/commands.txt
"$exe" sweep both.ini --emit slurm > /dev/null 2>&1
check "--emit slurm: bash accepts the script" bash -n out/sweep.slurm
check "... its logs lie beside each run" grep -q 'logs="$(dirname -- "$dir")/logs"' out/sweep.slurm
check "... a finished task does nothing" sh -c "bash out/sweep.slurm 4 | grep -q 'finished already'"

echo "$failures failed"
test $failures -eq 0
