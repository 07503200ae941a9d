#!/bin/sh
# test_continuum_run_convergence.sh — slow tier: grid convergence of the reference case's
# Q_hb (continuum-2d at 64, 128 and 256 cells across L; about 10 CPU minutes).
#
#   test_continuum_run_convergence.sh SILOFLOW SOURCE_DIR WORK_DIR
#
# Runs scripts/continuum-convergence.sh and checks, on Q_hb over the fixed window (the same
# averaging window at every resolution, so only the discretisation changes):
#   * the differences between successive resolutions shrink (|Q_256 - Q_128| < |Q_128 - Q_64|):
#     the sequence converges;
#   * the observed order log2(|Q_64 - Q_128| / |Q_128 - Q_256|) is at least 1 (the manual
#     32/64/128 study of docs/continuum.md gave 1.92: the scheme is second order in the bulk,
#     but the free surface, the yield surfaces and the orifice edges, where the solution is not
#     smooth, reduce the observed order towards 1; below 1 something is wrong);
#   * the finest value lies within 1 % of the Richardson extrapolation.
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
    if (d1 < 0) d1 = -d1
    if (d2 < 0) d2 = -d2
    if (!(d2 < d1)) { printf "not converging: |dQ| %g then %g\n", d1, d2; exit 1 }
    p = log(d1 / d2) / log(2)
    ext = q[3] + (q[3] - q[2]) / (2 ^ p - 1)
    printf "Q_hb[fixed] %.6f %.6f %.6f: observed order %.2f, Richardson %.6f\n", q[1], q[2], q[3], p, ext
    if (p < 1) { print "observed order below 1"; exit 1 }
    rel = (q[3] - ext) / ext
    if (rel < 0) rel = -rel
    if (rel > 0.01) { printf "finest value %.3g%% from the extrapolation\n", 100 * rel; exit 1 }
  }' "$work/convergence.csv"
