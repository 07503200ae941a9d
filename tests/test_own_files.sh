#!/usr/bin/env bash
# test_own_files.sh SILOFLOW — siloflow writes only regular files it created or owns: a
# --progress-file or a figure path that is a FIFO, a symbolic link, another program's file,
# one of the run's own files is refused (exit 2) and left as it was; one in a missing
# directory is an input/output error (exit 4). Only FIFOs and links made here are used; /dev/null is tried only once the FIFO was
# refused (the code that refuses it is then in place), never /dev/full.
set -u
exe=${1:?usage: test_own_files.sh SILOFLOW}
tmp=$(mktemp -d /tmp/sf_own_files.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp" || exit 1
export SILOFLOW_CACHE="$tmp/cache"
failures=0
check() { # check DESCRIPTION COMMAND...
  local what=$1
  shift
  if "$@"; then echo "ok      $what"; else echo "FAILED  $what"; failures=$((failures + 1)); fi
}
# a run of a few steps of 300 disks: too short for a steady discharge, so it ends with exit 3
# ("no result", docs/outputs.md); a progress file that is accepted is one the run wrote to the end
small=(discrete-2d-quick --set numerics.particles=300 --set numerics.steps=20 --set output.figures=false
       --set output.field_interval=0 --quiet)

mkfifo fifo
"$exe" run "${small[@]}" -o run_fifo --progress-file fifo > out.txt 2>&1
rc=$?
cp out.txt fifo_out.txt
check "--progress-file FIFO: exit 2" test $rc -eq 2
check "--progress-file FIFO: says why" grep -q "is a FIFO" out.txt
check "--progress-file FIFO: still a FIFO" test -p fifo
check "--progress-file FIFO: nothing beside it" test ! -e fifo.tmp

echo "fraction 0.5" > target
ln -s target link
"$exe" run "${small[@]}" -o run_link --progress-file link > out.txt 2>&1
rc=$?
check "--progress-file link: exit 2" test $rc -eq 2
check "--progress-file link: says why" grep -q "is a symbolic link" out.txt
check "--progress-file link: still a link" test -L link

echo "my notes" > notes.txt
"$exe" run "${small[@]}" -o run_notes --progress-file notes.txt > out.txt 2>&1
rc=$?
check "--progress-file another file: exit 2" test $rc -eq 2
check "--progress-file another file: untouched" grep -qx "my notes" notes.txt

"$exe" run "${small[@]}" -o run_missing --progress-file no/such/dir/p > out.txt 2>&1
rc=$?
check "--progress-file in a missing directory: exit 4" test $rc -eq 4
check "--progress-file in a missing directory: says so" grep -q "does not exist" out.txt

"$exe" run "${small[@]}" -o run_ok --progress-file progress > out.txt 2>&1
rc=$?
check "--progress-file new file: accepted (exit 3, no result)" test $rc -eq 3
check "--progress-file new file: written" grep -q '^fraction 1' progress
"$exe" run "${small[@]}" -o run_ok --force --progress-file progress > out.txt 2>&1
rc=$?
check "--progress-file its own earlier file: replaced (exit 3, no result)" test $rc -eq 3
"$exe" run "${small[@]}" -o run_ok --force --progress-file run_ok/case.ini > out.txt 2>&1
rc=$?
check "--progress-file RUN/case.ini: exit 2" test $rc -eq 2
check "--progress-file RUN/case.ini: says so" grep -q "run's own files" out.txt
check "--progress-file RUN/case.ini: the case is intact" grep -q '^\[case\]' run_ok/case.ini
"$exe" run "${small[@]}" -o run_new --progress-file run_new/summary.json > out.txt 2>&1
rc=$?
check "--progress-file NEWRUN/summary.json: exit 2" test $rc -eq 2
"$exe" run "${small[@]}" -o run_new2 --progress-file run_new2/progress > out.txt 2>&1
rc=$?
check "--progress-file inside a new run directory: accepted (exit 3, no result)" test $rc -eq 3

if test -p fifo && grep -q "is a FIFO" fifo_out.txt && test -c /dev/null; then
  "$exe" run "${small[@]}" -o run_null --progress-file /dev/null > out.txt 2>&1
  rc=$?
  check "--progress-file /dev/null: exit 2" test $rc -eq 2
  check "--progress-file /dev/null: says why" grep -q "is a device node" out.txt
  check "--progress-file /dev/null: still a device" test -c /dev/null
fi

# figures (predict --plot and fit --plot share the writer): NAME.png, NAME.dat, NAME.gp
plot=(predict --D 5mm:40mm:4 --W 10mm --d 190um)
mkfifo fig.dat
"$exe" "${plot[@]}" --plot fig.png > out.txt 2>&1
rc=$?
check "--plot beside a FIFO .dat: exit 2" test $rc -eq 2
check "--plot beside a FIFO .dat: still a FIFO" test -p fig.dat
mkfifo pic.png
"$exe" "${plot[@]}" --plot pic.png > out.txt 2>&1
rc=$?
check "--plot FIFO.png: exit 2" test $rc -eq 2
check "--plot FIFO.png: still a FIFO" test -p pic.png
"$exe" "${plot[@]}" --plot good.png > out.txt 2>&1
rc=$?
check "--plot new files: exit 0" test $rc -eq 0
"$exe" "${plot[@]}" --plot good.png > out.txt 2>&1
rc=$?
check "--plot its own earlier files: replaced (exit 0)" test $rc -eq 0

if [ $failures -ne 0 ]; then
  echo "$failures check(s) failed"
  exit 1
fi
echo "all checks passed"
