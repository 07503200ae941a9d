/* continuum_reference.c — benchmark of the continuum solver (not a test).
 *
 *   continuum_reference [--quick] [--convergence [NMAX]] [--csv PATH]
 *
 * 1. The reference case continuum-2d (D = 0.5 L, d = L/90, 64 cells across L, h_p = 3.9 L,
 *    y0 = 0.1 L, H = 4 L, to t = 8 sqrt(L/g)) on ONE OpenMP thread: wall and CPU time, steps,
 *    cells x steps per second, multigrid V-cycles per solve, and the discharge rate as the slope
 *    of the outflow over t in [4, 8] (Q_hb = Q / D^1.5; a quick number, the run driver's
 *    steady-window rule is the reference).
 * 2. Cost per step at 32, 64, 128, 256 cells across L: mean over the steps in t in [0.25, 0.5]
 *    of a run from rest (flow established at the orifice), one thread.
 * 3. Speed-up with 2 threads on the reference case to t = 2.
 * --quick skips 1 and runs 2 only to 128 cells.
 * --convergence [NMAX] instead runs the reference case to t = 8 at 32, 64, ... NMAX (default 128)
 * cells with dt_max = 0.01 sqrt(L/g) and prints Q over [4, 8] (the grid-convergence study of
 * bench/RESULTS.md; 256 cells take about 10 minutes of CPU). Prints tables; --csv PATH writes the
 * same figures as CSV (bench_csv.h). */
#define _POSIX_C_SOURCE 200809L /* clock_gettime, CLOCK_MONOTONIC under -std=c17 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_csv.h"
#include "siloflow/arena.h"
#include "siloflow/continuum.h"
#include "siloflow/init.h"

typedef struct run_result {
  double wall, cpu; /* s */
  long steps;
  double cycles_visc, cycles_pres; /* per solve */
  double q;                        /* outflow slope over [t_q0, t_end] */
  double step_ms;                  /* wall ms per step over the measured window */
  double step_cpu_ms;              /* process CPU ms per step over the measured window */
  long cells;
} run_result;

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int run_dt(int nx, int threads, double t_end, double t_q0, double t_meas, double dt_max,
                  run_result *r) {
  sf_continuum_params p = sf_continuum_default_params();
  p.nx = nx;
  p.threads = threads;
  p.dt_max = dt_max;
  sf_arena *arena = sf_arena_create(1 << 24);
  sf_continuum *s = NULL;
  sf_error err;
  if (sf_continuum_create(&p, arena, NULL, &s, &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    return 1;
  }
  memset(r, 0, sizeof *r);
  r->cells = (long)sf_continuum_nx(s) * sf_continuum_ny(s);
  sf_continuum_set_stop_time(s, t_end);
  double out = 0, out_q0 = -1, tq0 = 0, w0 = now(), c0 = (double)clock() / CLOCKS_PER_SEC;
  double wm = 0, cm = 0;
  long nm = 0, cv = 0, cp = 0;
  while (sf_continuum_time(s) < t_end - 1e-12) {
    sf_continuum_stats st;
    double ws = now(), cs = (double)clock() / CLOCKS_PER_SEC;
    if (sf_continuum_step(s, &st, &err) != SF_OK) {
      fprintf(stderr, "%s\n", err.message);
      return 1;
    }
    double we = now(), ce = (double)clock() / CLOCKS_PER_SEC;
    if (st.t > t_meas) {
      wm += we - ws;
      cm += ce - cs;
      nm++;
    }
    out += st.outflow;
    cv += st.viscous.cycles;
    cp += st.pressure.cycles;
    if (out_q0 < 0 && st.t >= t_q0) {
      out_q0 = out;
      tq0 = st.t;
    }
  }
  r->wall = now() - w0;
  r->cpu = (double)clock() / CLOCKS_PER_SEC - c0;
  r->steps = sf_continuum_steps(s);
  r->cycles_visc = (double)cv / r->steps;
  r->cycles_pres = (double)cp / r->steps;
  r->q =
      out_q0 >= 0 && sf_continuum_time(s) > tq0 ? (out - out_q0) / (sf_continuum_time(s) - tq0) : 0;
  r->step_ms = nm ? 1e3 * wm / nm : 0;
  r->step_cpu_ms = nm ? 1e3 * cm / nm : 0;
  sf_arena_destroy(&arena);
  return 0;
}

/* dt_max: the case default 0.01 s with L = 1 m, g = 9.81 is 0.0313 sqrt(L/g) */
static int run(int nx, int threads, double t_end, double t_q0, double t_meas, run_result *r) {
  return run_dt(nx, threads, t_end, t_q0, t_meas, 0.01 / 0.3193, r);
}

int main(int argc, char **argv) {
  sf_init();
  int quick = 0, nmax = 0;
  const char *csv_path = NULL;
  for (int i = 1; i < argc; i++) {
    if (strcmp(argv[i], "--quick") == 0)
      quick = 1;
    else if (strcmp(argv[i], "--convergence") == 0)
      nmax = i + 1 < argc && argv[i + 1][0] != '-' ? atoi(argv[++i]) : 128;
    else if (strcmp(argv[i], "--csv") == 0 && i + 1 < argc)
      csv_path = argv[++i];
    else {
      fprintf(stderr, "usage: continuum_reference [--quick] [--convergence [NMAX]] [--csv PATH]\n");
      return 2;
    }
  }
  bench_csv csv = bench_csv_open(csv_path, "continuum_reference");
  if (nmax > 0) {
    printf("grid convergence, reference case to t = 8, dt_max = 0.01, 1 thread:\n");
    printf("  %5s %9s %8s %8s %7s %9s\n", "nx", "Q[4,8]", "Q_hb", "cpu s", "steps", "V visc");
    for (int nx = 32; nx <= nmax; nx *= 2) {
      run_result r;
      if (run_dt(nx, 1, 8.0, 4.0, 0.0, 0.01, &r)) return 1;
      printf("  %5d %9.4f %8.4f %8.1f %7ld %9.2f\n", nx, r.q, r.q / (0.5 * 0.70710678118654752),
             r.cpu, r.steps, r.cycles_visc);
      bench_csv_row(&csv, "convergence", "Q_hb", 1, nx, r.q / (0.5 * 0.70710678118654752), "1");
      bench_csv_row(&csv, "convergence", "cpu", 1, nx, r.cpu, "s");
      bench_csv_row(&csv, "convergence", "steps", 1, nx, (double)r.steps, "1");
      fflush(stdout);
    }
    bench_csv_close(&csv);
    return 0;
  }
  run_result r;
  if (!quick) {
    if (run(64, 1, 8.0, 4.0, 0.0, &r)) return 1;
    printf("reference continuum-2d, 64 x 256 cells, t = 8, 1 thread:\n");
    printf("  wall %.2f s, cpu %.2f s, %ld steps, %.3g cells x steps / s (wall), %.2f ms / step\n",
           r.wall, r.cpu, r.steps, r.cells * (double)r.steps / r.wall, 1e3 * r.wall / r.steps);
    printf("  V-cycles per solve: viscous %.2f, pressure %.2f\n", r.cycles_visc, r.cycles_pres);
    printf("  outflow slope over t in [4, 8]: Q = %.4f (L^2 sqrt(gL)), Q_hb = Q / D^1.5 = %.4f\n",
           r.q, r.q / (0.5 * 0.70710678118654752));
    bench_csv_row(&csv, "reference", "wall", 1, 64, r.wall, "s");
    bench_csv_row(&csv, "reference", "cpu", 1, 64, r.cpu, "s");
    bench_csv_row(&csv, "reference", "steps", 1, 64, (double)r.steps, "1");
    bench_csv_row(&csv, "reference", "cells_steps_per_s", 1, 64, r.cells * (double)r.steps / r.wall,
                  "1/s");
    bench_csv_row(&csv, "reference", "vcycles_viscous", 1, 64, r.cycles_visc, "1");
    bench_csv_row(&csv, "reference", "vcycles_pressure", 1, 64, r.cycles_pres, "1");
    bench_csv_row(&csv, "reference", "Q_hb_slope", 1, 64, r.q / (0.5 * 0.70710678118654752), "1");
    fflush(stdout);
  }
  printf("cost per step (mean over t in [0.25, 0.5] from rest), 1 thread; visc, pres: V-cycles\n");
  printf("  %6s %9s %7s %12s %11s %16s %6s %6s\n", "nx", "cells", "steps", "wall ms/step",
         "cpu ms/step", "cpu us/cell/step", "visc", "pres");
  for (int nx = 32; nx <= (quick ? 128 : 256); nx *= 2) {
    if (run(nx, 1, 0.5, 0.5, 0.25, &r)) return 1;
    printf("  %6d %9ld %7ld %12.3f %11.3f %16.3f %6.2f %6.2f\n", nx, r.cells, r.steps, r.step_ms,
           r.step_cpu_ms, 1e3 * r.step_cpu_ms / r.cells, r.cycles_visc, r.cycles_pres);
    bench_csv_row(&csv, "cost_per_step", "wall_per_step", 1, nx, 1e-3 * r.step_ms, "s");
    bench_csv_row(&csv, "cost_per_step", "cpu_per_step", 1, nx, 1e-3 * r.step_cpu_ms, "s");
    bench_csv_row(&csv, "cost_per_step", "cpu_per_cell_step", 1, nx, 1e-3 * r.step_cpu_ms / r.cells,
                  "s");
    bench_csv_row(&csv, "cost_per_step", "vcycles_viscous", 1, nx, r.cycles_visc, "1");
    bench_csv_row(&csv, "cost_per_step", "vcycles_pressure", 1, nx, r.cycles_pres, "1");
    fflush(stdout);
  }
  run_result r1, r2;
  if (run(64, 1, 2.0, 2.0, 0.0, &r1) || run(64, 2, 2.0, 2.0, 0.0, &r2)) return 1;
  printf(
      "OpenMP, reference case to t = 2: 1 thread %.2f s, 2 threads %.2f s (wall), speed-up %.2f\n"
      "  (meaningful only on an otherwise idle machine: with more runnable processes than cores\n"
      "  the threads' barriers serialise; set OMP_WAIT_POLICY=passive there)\n",
      r1.wall, r2.wall, r1.wall / r2.wall);
  bench_csv_row(&csv, "openmp", "wall", 1, 64, r1.wall, "s");
  bench_csv_row(&csv, "openmp", "wall", 2, 64, r2.wall, "s");
  bench_csv_row(&csv, "openmp", "speed_up", 2, 64, r1.wall / r2.wall, "1");
  bench_csv_close(&csv);
  return 0;
}
