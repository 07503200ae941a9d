#!/bin/sh
# test_continuum_run_convergence.sh — slow tier: grid convergence of the reference case's
# Q_hb (continuum-2d at 64, 128 and 256 cells across L; about 10 CPU minutes).
#
#   test_continuum_run_convergence.sh SILOFLOW SOURCE_DIR WORK_DIR
#
# Runs scripts/continuum-convergence.sh and checks, on Q_hb over the fixed window (the same
# averaging window at every resolution, so only the discretisation changes), a Cauchy
# criterion sized by the method's order:
#   * |Q_128 - Q_64| <= 1 % and |Q_256 - Q_128| <= 0.5 % of Q_256: the scheme is second order
#     in the bulk but first order at the free surface, the yield surfaces and the orifice edges,
#     and the 64-cell error was 0.7 % on the tree of 2026-12-12 (docs/continuum.md §11), so
#     first-order convergence at worst leaves at most half of that between 128 and 256 cells;
#   * the second difference is not larger than the first by more than 0.05 % of Q (the
#     sequence does not diverge; the one-sided orifice correction of §2 step 7 gives differences
#     of 0.13 % and 0.11 %, whose ratio is no meaningful order, so no order is required);
#   * it prints the observed order and the Richardson extrapolation when the sequence is
#     monotone (for the record of docs/continuum.md §11).
set -eu
exe=$1
src=$2
work=$3
mkdir -p "$work"
"$src/scripts/continuum-convergence.sh" "$exe" "$work" 64 128 256
awk -F, '
  NR == 1 { next }
  { n++; q[n] = $7 }
  END {
    if (n != 3) { print "expected 3 resolutions, got " n; exit 1 }
    d1 = q[1] - q[2]; d2 = q[2] - q[3]
    mono = d1 * d2 > 0
    if (d1 < 0) d1 = -d1
    if (d2 < 0) d2 = -d2
    printf "Q_hb[fixed] %.6f %.6f %.6f: differences %.3f %% and %.3f %%", q[1], q[2], q[3],
           100 * d1 / q[3], 100 * d2 / q[3]
    if (mono && d2 < d1) {
      p = log(d1 / d2) / log(2)
      printf ", observed order %.2f, Richardson %.6f", p, q[3] + (q[3] - q[2]) / (2 ^ p - 1)
    } else printf ", %s: no observed order", mono ? "differences not shrinking" : "not monotone"
    printf "\n"
    if (d1 > 0.01 * q[3]) { print "64 and 128 cells differ by more than 1 %"; exit 1 }
    if (d2 > 0.005 * q[3]) { print "128 and 256 cells differ by more than 0.5 %"; exit 1 }
    if (d2 > d1 + 0.0005 * q[3]) { print "the differences grow"; exit 1 }
  }' "$work/convergence.csv"
