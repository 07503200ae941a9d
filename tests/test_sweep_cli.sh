#!/usr/bin/env bash
# test_sweep_cli.sh SILOFLOW — `siloflow sweep` and `siloflow sweeps` as processes, without
# needing a solver: listing, errors with file/line, --emit commands/slurm accepted by
# `bash -n`, a failing run reported with its reason and recorded in results.csv (the exit
# status says so), a finished run (a run directory with a complete summary.json written
# here as test input) skipped, and --collect on such directories.
set -u
exe=${1:?usage: test_sweep_cli.sh SILOFLOW}
tmp=$(mktemp -d /tmp/sf_sweep_cli.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp" || exit 1
failures=0
check() { # check DESCRIPTION COMMAND...
  local what=$1
  shift
  if "$@"; then echo "ok      $what"; else echo "FAILED  $what"; failures=$((failures + 1)); fi
}

# --- built-in sweeps are listed ---
"$exe" sweeps > list.txt 2>&1
rc=$?
check "sweeps exits 0" test $rc -eq 0
for name in table1-continuum-2d table1-pseudo3d table1-discrete-2d table1-continuum-2d-quick \
            table1-pseudo3d-quick table1-discrete-2d-quick; do
  check "sweeps lists $name" grep -q "^$name " list.txt
done
"$exe" sweeps --show table1-discrete-2d > show.txt
check "sweeps --show prints the sweep file" grep -q '^mode = zip' show.txt

# --- a bad sweep file: exit 2, message with file, line and key ---
printf '[sweep]\nbase = discrete-2d-quick\nmode = zip\n[vary]\norifice.D = 12mm, 16mm\nnumerics.steps = 10\n' > bad.ini
"$exe" sweep bad.ini > bad.out 2>&1
rc=$?
check "bad sweep exits 2" test $rc -eq 2
check "bad sweep names file, line and key" grep -q 'bad.ini:6.*numerics.steps' bad.out
# --- a combined sweep that names itself, or two that name each other: exit 2, no endless
# recursion (it ended in SIGSEGV, even with --list) ---
printf '[sweep]\nparts = selfref.ini\n' > selfref.ini
"$exe" sweep selfref.ini --list > selfref.out 2>&1
check "self-naming sweep exits 2" test $? -eq 2
check "self-naming sweep is reported" grep -q 'selfref.ini:2.*selfref.ini.*itself' selfref.out
mkdir -p pair
printf '[sweep]\nparts = b.ini\n' > pair/a.ini
printf '[sweep]\nparts = a.ini\n' > pair/b.ini
"$exe" sweep pair/a.ini --list > pair.out 2>&1
check "two sweeps naming each other exit 2" test $? -eq 2
check "the cycle is reported" grep -q 'cycle' pair.out
"$exe" sweep no-such-sweep > missing.out 2>&1
check "missing sweep exits 2" test $? -eq 2
"$exe" sweep bad.ini -j 0 > j.out 2>&1
check "-j 0 exits 2" test $? -eq 2

# --- a small sweep: two runs, one with a value out of range ---
cat > tiny.ini <<'EOF'
[sweep]
name = tiny
base = discrete-2d-quick
output = out
[vary]
numerics.particles = 200, -5
[set]
numerics.steps = 20
EOF
"$exe" sweep tiny.ini --list > runs.txt
check "--list prints both runs" test "$(grep -vc '^#' runs.txt)" -eq 2
check "--list shows the run directory" grep -q 'out/particles=200' runs.txt

"$exe" sweep tiny.ini --emit commands > emit.out 2>&1
check "--emit commands exits 0" test $? -eq 0
check "commands.txt is valid bash" bash -n out/commands.txt
check "commands.txt has one line per run" test "$(grep -vc '^#' out/commands.txt)" -eq 2
check "commands use this executable" grep -q "^$exe run discrete-2d-quick -o $tmp/out/particles=200 " out/commands.txt
"$exe" sweep tiny.ini --emit slurm --emit-file job.slurm --max-parallel 4 > slurm.out 2>&1
rc=$?
# The out-of-range run makes the resource estimate impossible: --emit slurm refuses it.
check "--emit slurm refuses a sweep with an invalid run (exit 2)" test $rc -eq 2
check "... naming the run" grep -q 'particles=-5' slurm.out
sed -i 's/200, -5/200, 300/' tiny.ini
"$exe" sweep tiny.ini --emit slurm --emit-file job.slurm --max-parallel 4 > slurm.out 2>&1
check "--emit slurm exits 0" test $? -eq 0
check "the SLURM script is valid bash" bash -n job.slurm
check "the SLURM script is a 2-task array" grep -q '^#SBATCH --array=0-1%4$' job.slurm
check "the SLURM script requests memory and time" grep -q '^#SBATCH --time=[0-9][0-9]:[0-9][0-9]:[0-9][0-9]$' job.slurm
bash job.slurm 7 > task7.out 2>&1
check "a task number out of range exits 2" test $? -eq 2
sed -i 's/200, 300/200, -5/' tiny.ini

# A finished run, as a run directory with a complete summary.json (test input).
mkdir -p out/particles=200
cat > out/particles=200/summary.json <<'EOF'
{"model": "discrete", "dimension": 2, "D": 0.012, "d": 0.002, "mass_flow_rate": 0.0625,
 "steady_window": [0.5, 1.0], "status": "ok"}
EOF
before=$(stat -c %Y out/particles=200/summary.json)
"$exe" sweep tiny.ini -j 2 > sweep.out 2>&1
rc=$?
check "a sweep with a failed run exits 2 (its case is invalid)" test $rc -eq 2
check "the finished run is skipped" grep -q '1 of 2 runs finished earlier' sweep.out
check "the skipped run was not rerun" test ! -e out/logs/particles=200.log
check "its summary is untouched" test "$(stat -c %Y out/particles=200/summary.json)" = "$before"
check "the failed run is reported" grep -q 'FAILED *particles=-5' sweep.out
check "... with its exit status and reason" grep -q 'particles=-5.*exit 2: .*particles' sweep.out
check "its exit is recorded" grep -q '^exit 2$' out/logs/particles=-5.exit
check "results.csv has a header and one row per run" test "$(wc -l < out/results.csv)" -eq 3
check "results.csv records the failure" grep -q '^particles=-5,failed,-5,.*exit 2' out/results.csv
check "results.csv carries the summary fields" grep -q '^particles=200,done,200,.*0.0625' out/results.csv
check "results.csv flattens steady_window" grep -q 'steady_window_start,steady_window_end' out/results.csv
check "the sweep file is copied beside the results" cmp -s tiny.ini out/sweep.ini
check "the sweep log records the failure" grep -q 'FAILED *particles=-5' out/sweep-log.txt

# --collect gathers the same without running anything.
rm -rf out/logs out/results.csv
"$exe" sweep tiny.ini --collect > collect.out 2>&1
check "--collect exits 0" test $? -eq 0
check "--collect lists the states" grep -q '^done *particles=200' collect.out
check "--collect writes results.csv" test "$(wc -l < out/results.csv)" -eq 3

echo "$failures failed"
test $failures -eq 0
