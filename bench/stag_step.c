/* stag_step.c — cost of one Navier–Stokes time step on the staggered grid (stag_step.h):
 * cells x steps per second on the 2D grid of continuum-2d (64 x 256 cells on 1 m x 4 m), water
 * draining under gravity through the orifice of the right wall (0.1 m < y < 0.6 m) and an open
 * top (both at p = 0), rho = 1000, eta = 1 Pa s, CFL 0.5, solver tolerances 1e-8.
 *
 *   stag_step [--steps K] [--vary]
 *
 * The first step (assembly and preconditioner set-ups) is timed apart; 0.3 s of draining at
 * the CFL dt follow (not timed) to reach velocities of metres per second. Then K steps at a
 * fixed dt (the CFL dt of that state), or with --vary a dt that changes by 1e-3 every step,
 * which re-assembles the viscous operator and re-does its multigrid set-up each step (a
 * CFL-limited run does that unless dt is held). Times are the slowest rank's, min and median
 * over the steps. */
#define _POSIX_C_SOURCE 200809L
#include "siloflow/stag_step.h"

#include <math.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_csv.h"
#include "bench_time.h"

enum { MAX_STEPS = 200 };

/* the wall clock after a barrier: the slowest rank's time */
static double now(void) {
  MPI_Barrier(MPI_COMM_WORLD);
  return bench_now();
}
static bool outlets(void *ctx, int dir, int side, const double x[3]) {
  return (dir == 0 && side == 1 && x[1] > 0.1 && x[1] < 0.6) || (dir == 1 && side == 1);
}

int main(int argc, char **argv) {
  int steps = 20;
  bool vary = false;
  const char *csv_path = NULL;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--steps") && i + 1 < argc)
      steps = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--vary"))
      vary = true;
    else if (!strcmp(argv[i], "--csv") && i + 1 < argc)
      csv_path = argv[++i];
    else {
      fprintf(stderr, "usage: stag_step [--steps K (1..%d)] [--vary] [--csv PATH]\n", MAX_STEPS);
      return 2;
    }
  }
  if (steps < 1 || steps > MAX_STEPS) {
    fprintf(stderr, "stag_step: --steps %d, accepted: 1..%d\n", steps, MAX_STEPS);
    return 2;
  }
  sf_error err = {0};
  if (sf_parallel_init(NULL, &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    return 3;
  }
  const sf_stag_def def = {
      .dim = 2, .n = {64, 256, 1}, .lo = {0, 0, 0}, .hi = {1, 4, 1}, .is_open = outlets};
  const sf_stag_solver_def tol = {.rtol = 1e-8, .atol = 1e-50, .max_iterations = 500};
  const sf_stag_step_def sd = {
      .rho = 1000, .eta = 1, .g = {0, -9.81, 0}, .cfl = 0.5, .poisson = tol, .viscous = tol};
  sf_stag *g = NULL;
  sf_stag_step *S = NULL;
  sf_stag_field *u = NULL, *p = NULL;
  int rc = 3;
  if (sf_stag_create(&def, &g, &err) != SF_OK || sf_stag_step_create(g, &sd, &S, &err) != SF_OK ||
      sf_stag_field_create(g, SF_STAG_FACE, &u, &err) != SF_OK ||
      sf_stag_field_create(g, SF_STAG_CELL, &p, &err) != SF_OK)
    goto done;
  double t0 = now();
  if (sf_stag_step_advance(S, u, p, 1e-3, NULL, &err) != SF_OK) goto done;
  const double first = now() - t0;
  for (double t = 0.0; t < 0.3;) { /* 0.3 s of draining at the CFL dt: velocities of m/s */
    const double dt_w = sf_stag_step_dt(S, u, 1e-2);
    if (sf_stag_step_advance(S, u, p, dt_w, NULL, &err) != SF_OK) goto done;
    t += dt_w;
  }
  const double dt = sf_stag_step_dt(S, u, 1e-2);
  if (sf_stag_step_advance(S, u, p, dt, NULL, &err) != SF_OK) goto done; /* assembles for dt */
  double wall[MAX_STEPS];
  int its_v = 0, its_p = 0;
  for (int s = 0; s < steps; s++) {
    sf_stag_step_info info = {0};
    t0 = now();
    if (sf_stag_step_advance(S, u, p, vary ? dt * (1.0 + 1e-3 * (s % 2)) : dt, &info, &err) !=
        SF_OK)
      goto done;
    wall[s] = now() - t0;
    its_v += info.viscous.iterations;
    its_p += info.projection.iterations;
  }
  qsort(wall, (size_t)steps, sizeof wall[0], bench_compare_doubles);
  const double cells = (double)sf_stag_count(g, SF_STAG_CELL);
  if (sf_parallel_rank() == 0) {
    printf("stag_step 2D 64 x 256 (%.0f cells), %d rank(s), dt %.3e s %s\n", cells,
           sf_parallel_size(), dt, vary ? "(varied every step)" : "(fixed)");
    printf("  first step (set-ups) %.3f s\n", first);
    printf(
        "  step min %.4f s, median %.4f s over %d steps; iterations viscous %.1f, pressure "
        "%.1f a step\n",
        wall[0], wall[steps / 2], steps, (double)its_v / steps, (double)its_p / steps);
    printf("  cells x steps / s: %.3g (min), %.3g (median)\n", cells / wall[0],
           cells / wall[steps / 2]);
    bench_csv csv = bench_csv_open(csv_path, "stag_step");
    const long size = (long)cells;
    bench_csv_row(&csv, "step", "wall_min", 1, size, wall[0], "s");
    bench_csv_row(&csv, "step", "wall_median", 1, size, wall[steps / 2], "s");
    bench_csv_row(&csv, "step", "cells_steps_per_s_median", 1, size, cells / wall[steps / 2],
                  "1/s");
    bench_csv_row(&csv, "step", "viscous_iterations", 1, size, (double)its_v / steps, "1");
    bench_csv_row(&csv, "step", "pressure_iterations", 1, size, (double)its_p / steps, "1");
    bench_csv_close(&csv);
  }
  rc = 0;
done:
  if (rc) fprintf(stderr, "stag_step: %s\n", err.message);
  sf_stag_field_destroy(&u);
  sf_stag_field_destroy(&p);
  sf_stag_step_destroy(&S);
  sf_stag_destroy(&g);
  sf_parallel_finalize();
  return rc;
}
