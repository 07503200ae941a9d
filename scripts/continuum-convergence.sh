#!/bin/sh
# continuum-convergence.sh — grid-convergence study of the reference case's Q_hb
# (continuum-2d at several resolutions; docs/continuum.md §11).
#
#   scripts/continuum-convergence.sh SILOFLOW OUT_DIR [CELLS ...]     (default cells: 32 64 128)
#
# Runs `SILOFLOW run continuum-2d --set numerics.cells=N -o OUT_DIR/cells-N` for each N (a run
# whose summary.json exists is reused), then prints per resolution the steps, the wall time,
# Q_hb over the run's own steady window (summary.json) and Q_hb over the fixed window
# [T_FIXED, t_end] (least-squares slope of the cumulative outflow in flow.csv; the same
# window at every resolution, so the comparison does not mix the window detection into the
# discretisation error; T_FIXED defaults to 1 s = 3.1 sqrt(L/g), after the start-up).
# For the three finest resolutions N, 2N, 4N it prints the observed order
#   p = log2((Q_N - Q_2N) / (Q_2N - Q_4N))
# and the Richardson-extrapolated value Q_4N + (Q_4N - Q_2N) / (2^p - 1), and the same
# with the formal order p = 2 when the observed order is not meaningful (non-monotone).
# Environment: THREADS (default 1), T_FIXED (default 1.0 s).
set -eu
if [ $# -lt 2 ]; then
  echo "usage: $0 SILOFLOW OUT_DIR [CELLS ...]" >&2
  exit 2
fi
exe=$1
out=$2
shift 2
[ $# -gt 0 ] || set -- 32 64 128
threads=${THREADS:-1}
t_fixed=${T_FIXED:-1.0}
mkdir -p "$out"

# value of a numeric key in a pretty-printed summary.json
key() { sed -n "s/^[[:space:]]*\"$2\":[[:space:]]*\([^,]*\),*$/\1/p" "$1" | head -n 1; }

table="$out/convergence.csv"
echo "cells,steps,wall_seconds,Q_hb,window_start,window_end,Q_hb_fixed" > "$table"
for n in "$@"; do
  dir="$out/cells-$n"
  if [ ! -f "$dir/summary.json" ]; then
    "$exe" run continuum-2d --set "numerics.cells=$n" -o "$dir" --force --quiet --threads "$threads"
  fi
  s="$dir/summary.json"
  rho=$(key "$s" rho_p)
  g=$(key "$s" g)
  D=$(key "$s" D)
  window=$(tr -d '\n\t ' < "$s" | sed -n 's/.*"steady_window":\[\([^]]*\)\].*/\1/p')
  fixed=$(awk -F, -v t0="$t_fixed" -v rho="$rho" -v g="$g" -v D="$D" '
    NR > 1 && $1 >= t0 { n++; st += $1; sm += $3; stt += $1 * $1; stm += $1 * $3 }
    END { if (n < 2) { print "nan"; exit }
          slope = (stm - st * sm / n) / (stt - st * st / n)
          printf "%.10g\n", slope / (rho * sqrt(g) * D ^ 1.5) }' "$dir/flow.csv")
  echo "$n,$(key "$s" steps),$(key "$s" wall_seconds),$(key "$s" Q_hb),$window,$fixed" >> "$table"
done

awk -F, '
  NR == 1 { next }
  { n++; cells[n] = $1; q[n] = $4; qf[n] = $7
    printf "cells %5d  steps %6d  wall %8.1f s  Q_hb %.6f (window %.3f-%.3f s)  Q_hb[fixed] %.6f\n",
           $1, $2, $3, $4, $5, $6, $7 }
  function study(name, a, b, c,   p, ext, ext2) {
    if ((b - c) != 0 && (a - b) / (b - c) > 0) {
      p = log((a - b) / (b - c)) / log(2)
      ext = c + (c - b) / (2 ^ p - 1)
      printf "%s: observed order %.2f, Richardson %.6f", name, p, ext
    } else printf "%s: non-monotone, no observed order", name
    ext2 = c + (c - b) / 3
    printf "; with p = 2: %.6f\n", ext2
  }
  END { if (n >= 3) { study("Q_hb (own window)", q[n-2], q[n-1], q[n]);
                      study("Q_hb (fixed window)", qf[n-2], qf[n-1], qf[n]) } }' "$table"
echo "table: $table"
