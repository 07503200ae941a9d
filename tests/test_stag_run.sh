#!/bin/sh
# test_stag_run.sh — `siloflow run` on the staggered engine (numerics.engine = staggered), end
# to end (docs/continuum-staggered.md, "Running it").
#
#   test_stag_run.sh serial SILOFLOW WORK_DIR ANSWER_JSON
#   test_stag_run.sh mpi|mpi-quick SILOFLOW WORK_DIR MPIRUN...
#
# serial: the built-in continuum-2d-quick-staggered (16 cells) runs to its result; its Q_hb
#   against the collocated engine's stored answer for the same silo (continuum-2d-quick):
#   both are first order in h at h = L/16 and approach the converged value from opposite
#   sides (continuum-2d at 16 cells: collocated 0.760, staggered 0.825, against about 0.78 – 0.79
#   for both from 64 cells up: errors of 3 % and 4 % that add to 8 %; on this silo 7 %), so the
#   two must agree within 12 % and the staggered one must be the larger; the volume balance to
#   round-off; the run directory's files; an interrupted run (SILOFLOW_STOP_AFTER_STEPS, exit
#   130) resumed to the same bits, flow.csv and surface.csv; bad values of the key exit 2 with
#   the key, the accepted values and the file's line.
# mpi: the same silo at 8 cells (1.4 s on 2 ranks) on 1 and on 2 ranks: Q_hb to 5 significant
#   digits (the ranks differ only by the solves' tolerance, 1e-10 and 1e-8 relative, and the
#   order of sums); the 2-rank volume balance to round-off; a 2-rank run interrupted and resumed
#   on 2 ranks gives the uninterrupted run's bits (a rank count reproduces its bits, in another
#   process too); the 2-rank checkpoint resumed on 1 rank gives the 1-rank Q_hb to 5 digits.
# mpi-quick (slow tier: 5 – 17 s on the loaded 2-core machine): the built-in 16-cell case on 1
#   and 2 ranks to 5 digits, where the driver's split of a step needs its margin (without it a
#   tie decided by the last bits gave 1 and 2 ranks 138 and 128 steps and Q_hb 2.7e-4 apart;
#   at 8 cells no tie arises). The collocated engine on 2 ranks is refused: stag.cmake,
#   stag.run_refuses_several_ranks.
set -u
mode=$1
exe=$2
work=$3
shift 3
fails=0
fail() {
  echo "FAILED: $*"
  fails=$((fails + 1))
}
# the number of a summary.json key (first match; "null" for none)
num() { sed -n "s/^[[:space:]]*\"$2\":[[:space:]]*\([^,]*\),*$/\1/p" "$1" | head -1 | tr -d '"'; }
expect_rc() { # expect_rc WANT GOT WHAT
  [ "$2" -eq "$1" ] || fail "$3: exit status $2, expected $1"
}
# rel_within A B TOL: |A - B| <= TOL |B|
rel_within() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= t * (b < 0 ? -b : b)) }'; }
below() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a < b) }'; }

rm -rf "$work"
mkdir -p "$work"
export OMP_NUM_THREADS=1 OMP_WAIT_POLICY=passive
quiet="--quiet --set output.figures=false"

if [ "$mode" = serial ]; then
  answer=$1
  "$exe" run continuum-2d-quick-staggered -o "$work/full" $quiet
  expect_rc 0 $? "continuum-2d-quick-staggered"
  s="$work/full/summary.json"
  q=$(num "$s" Q_hb)
  qc=$(sed -n 's/^[[:space:]]*"Q_hb":[[:space:]]*\([^,]*\),*$/\1/p' "$answer" | head -1)
  echo "Q_hb staggered $q, collocated $qc (stored answer)"
  rel_within "$q" "$qc" 0.12 || fail "Q_hb $q is not within 12 % of the collocated $qc"
  below "$qc" "$q" || fail "Q_hb $q is not above the collocated $qc (first-order errors of opposite sign)"
  [ "$(num "$s" status)" = ok ] || fail "status $(num "$s" status)"
  [ "$(num "$s" engine)" = staggered ] || fail "engine $(num "$s" engine)"
  below "$(num "$s" balance_drift)" 1e-12 || fail "balance_drift $(num "$s" balance_drift)"
  for f in case.ini log.txt flow.csv surface.csv outlet.csv fields.pvd fields/fields_000000.pvti \
           fields/fields_000000_p0000.vti fields/mean.vti; do
    [ -s "$work/full/$f" ] || fail "no $f in the run directory"
  done
  [ ! -e "$work/full/checkpoint.h5" ] || fail "the finished run kept checkpoint.h5"
  # interrupted after step 60 of 127, resumed
  SILOFLOW_STOP_AFTER_STEPS=60 "$exe" run continuum-2d-quick-staggered -o "$work/cut" $quiet
  expect_rc 130 $? "interrupted run"
  [ -s "$work/cut/checkpoint.h5" ] || fail "the interrupted run left no checkpoint.h5"
  "$exe" run --resume -o "$work/cut" --quiet
  expect_rc 0 $? "resumed run"
  h1=$(num "$s" state_hash)
  h2=$(num "$work/cut/summary.json" state_hash)
  echo "state_hash uninterrupted $h1, resumed $h2"
  [ -n "$h1" ] && [ "$h1" = "$h2" ] || fail "resumed state_hash $h2, uninterrupted $h1"
  cmp -s "$work/full/flow.csv" "$work/cut/flow.csv" || fail "resumed flow.csv differs"
  cmp -s "$work/full/surface.csv" "$work/cut/surface.csv" || fail "resumed surface.csv differs"
  # bad values of the key
  out=$("$exe" run continuum-2d-quick -o "$work/bad1" --set numerics.engine=staggerd 2>&1)
  expect_rc 2 $? "--set numerics.engine=staggerd"
  echo "$out"
  case "$out" in *numerics.engine*collocated*staggered*) ;; *) fail "message: $out" ;; esac
  printf '[model]\ntype = continuum\n[numerics]\nengine = mac\n' > "$work/bad.ini"
  out=$("$exe" run "$work/bad.ini" -o "$work/bad2" 2>&1)
  expect_rc 2 $? "engine = mac in a case file"
  echo "$out"
  case "$out" in *bad.ini:4*numerics.engine*) ;; *) fail "message without the file's line 4: $out" ;; esac
  out=$("$exe" run discrete-2d-quick -o "$work/bad3" --set numerics.engine=staggered 2>&1)
  expect_rc 2 $? "engine = staggered with model.type = discrete"
  echo "$out"
  [ ! -e "$work/bad1" ] && [ ! -e "$work/bad2" ] && [ ! -e "$work/bad3" ] ||
    fail "a refused case made a run directory"
elif [ "$mode" = mpi ]; then
  # 8 cells (1.4 s on 2 ranks): 1 rank, 2 ranks, the 2-rank checkpoint resumed on 2 and on 1
  mpirun="$*"
  small="--set numerics.cells=8"
  "$exe" run continuum-2d-quick-staggered -o "$work/r1" $quiet $small
  expect_rc 0 $? "1 rank"
  $mpirun "$exe" run continuum-2d-quick-staggered -o "$work/r2" $quiet $small
  expect_rc 0 $? "2 ranks"
  q1=$(num "$work/r1/summary.json" Q_hb)
  q2=$(num "$work/r2/summary.json" Q_hb)
  echo "8 cells: Q_hb 1 rank $q1, 2 ranks $q2"
  rel_within "$q2" "$q1" 5e-6 || fail "Q_hb on 2 ranks $q2, on 1 $q1: not 5 significant digits"
  [ "$(num "$work/r2/summary.json" ranks)" = 2 ] || fail "summary.json ranks is not 2"
  below "$(num "$work/r2/summary.json" balance_drift)" 1e-12 ||
    fail "2-rank balance_drift $(num "$work/r2/summary.json" balance_drift)"
  [ -s "$work/r2/fields/fields_000000_p0001.vti" ] || fail "no piece of rank 1"
  # interrupted on 2 ranks after step 40 of 99, resumed on 2 and (a copy) on 1
  SILOFLOW_STOP_AFTER_STEPS=40 $mpirun "$exe" run continuum-2d-quick-staggered -o "$work/c2" \
    $quiet $small
  expect_rc 130 $? "interrupted 2-rank run"
  cp -r "$work/c2" "$work/c1"
  $mpirun "$exe" run --resume -o "$work/c2" --quiet
  expect_rc 0 $? "2-rank checkpoint resumed on 2 ranks"
  h2=$(num "$work/r2/summary.json" state_hash)
  h22=$(num "$work/c2/summary.json" state_hash)
  echo "2 ranks: state_hash uninterrupted $h2, resumed on 2 $h22"
  [ -n "$h2" ] && [ "$h2" = "$h22" ] || fail "2-rank resumed state_hash $h22, uninterrupted $h2"
  "$exe" run --resume -o "$work/c1" --quiet
  expect_rc 0 $? "2-rank checkpoint resumed on 1 rank"
  q21=$(num "$work/c1/summary.json" Q_hb)
  echo "Q_hb 2-rank checkpoint resumed on 1 rank $q21"
  rel_within "$q21" "$q1" 5e-6 || fail "Q_hb resumed on 1 rank $q21, 1 rank $q1"
else
  # mpi-quick: the built-in case (16 cells) on 1 and 2 ranks
  mpirun="$*"
  "$exe" run continuum-2d-quick-staggered -o "$work/q1" $quiet
  expect_rc 0 $? "1 rank"
  $mpirun "$exe" run continuum-2d-quick-staggered -o "$work/q2" $quiet
  expect_rc 0 $? "2 ranks"
  q1=$(num "$work/q1/summary.json" Q_hb)
  q2=$(num "$work/q2/summary.json" Q_hb)
  echo "continuum-2d-quick-staggered: Q_hb 1 rank $q1, 2 ranks $q2"
  rel_within "$q2" "$q1" 5e-6 || fail "Q_hb on 2 ranks $q2, on 1 $q1: not 5 significant digits"
fi
[ "$fails" -eq 0 ] || exit 1
echo "all checks passed"
