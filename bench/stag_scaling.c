/* stag_scaling.c — strong scaling of the Navier–Stokes step on the staggered grid
 * (stag_step.h) in 3D: a lid-driven cube of n^3 cells (default 100^3 = 1e6) at constant
 * viscosity (rho = 1, eta = 0.01, lid speed 1: Re = 100), a fixed dt = 0.5 h (CFL 0.5 of the
 * lid's speed), solver tolerances 1e-8. Run it on 1 rank and under mpirun -np 2
 * (docs/continuum-scaling.md).
 *
 *   stag_scaling [--n N] [--steps K] [--petsc "OPTIONS"]
 *
 * The first step (assembly, multigrid and BoomerAMG set-ups) is timed apart; K steps follow.
 * Times are the slowest rank's (barrier before and after), min and median over the steps, and
 * the CPU time of the busiest rank per step (what survives a loaded machine). Memory: the
 * resident set (VmRSS) of each rank after the steps minus before the grid was made, summed
 * over the ranks, per cell. --petsc passes options to PETSc, e.g. "-log_view :log.txt" for
 * the halo-exchange and reduction events of docs/continuum-scaling.md. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_csv.h"
#include "bench_time.h"
#include "siloflow/stag_step.h"

enum { MAX_STEPS = 100 };

/* the wall clock after a barrier: the slowest rank's time */
static double now(void) {
  MPI_Barrier(MPI_COMM_WORLD);
  return bench_now();
}
static double reduce(double v, MPI_Op op) {
  double all = v;
  MPI_Allreduce(&v, &all, 1, MPI_DOUBLE, op, MPI_COMM_WORLD);
  return all;
}
/* resident set of this process, bytes (0 if /proc is not there) */
static double rss_bytes(void) {
  FILE *f = fopen("/proc/self/status", "r");
  char line[256];
  double kb = 0.0;
  while (f && fgets(line, sizeof line, f))
    if (strncmp(line, "VmRSS:", 6) == 0) kb = strtod(line + 6, NULL);
  if (f) fclose(f);
  return kb * 1024.0;
}

int main(int argc, char **argv) {
  int n = 96, steps = 4;
  const char *petsc = NULL, *csv_path = NULL;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--n") && i + 1 < argc)
      n = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--steps") && i + 1 < argc)
      steps = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--petsc") && i + 1 < argc)
      petsc = argv[++i];
    else if (!strcmp(argv[i], "--csv") && i + 1 < argc)
      csv_path = argv[++i];
    else {
      fprintf(
          stderr,
          "usage: stag_scaling [--n N (8..1000)] [--steps K (1..%d)] [--petsc OPTS] [--csv PATH]\n",
          MAX_STEPS);
      return 2;
    }
  }
  if (n < 8 || n > 1000 || steps < 1 || steps > MAX_STEPS) {
    fprintf(stderr, "stag_scaling: --n %d (accepted 8..1000), --steps %d (accepted 1..%d)\n", n,
            steps, MAX_STEPS);
    return 2;
  }
  sf_error err = {0};
  if (sf_parallel_init(petsc, &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    return 3;
  }
  const double rss0 = rss_bytes();
  const sf_stag_def def = {.dim = 3, .n = {n, n, n}, .lo = {0, 0, 0}, .hi = {1, 1, 1}};
  const sf_stag_solver_def tol = {.rtol = 1e-8, .atol = 1e-50, .max_iterations = 500};
  sf_stag_step_def sd = {.rho = 1, .eta = 0.01, .cfl = 0.5, .poisson = tol, .viscous = tol};
  sd.wall_velocity[1][1][0] = 1.0;
  const double dt = 0.5 / n;
  sf_stag *g = NULL;
  sf_stag_step *S = NULL;
  sf_stag_field *u = NULL, *p = NULL;
  int rc = 3;
  if (sf_stag_create(&def, &g, &err) != SF_OK || sf_stag_step_create(g, &sd, &S, &err) != SF_OK ||
      sf_stag_field_create(g, SF_STAG_FACE, &u, &err) != SF_OK ||
      sf_stag_field_create(g, SF_STAG_CELL, &p, &err) != SF_OK)
    goto done;
  double t0 = now();
  if (sf_stag_step_advance(S, u, p, dt, NULL, &err) != SF_OK) goto done;
  const double first = now() - t0;
  double wall[MAX_STEPS], cpu[MAX_STEPS];
  int its_v = 0, its_p = 0;
  for (int s = 0; s < steps; s++) {
    sf_stag_step_info info = {0};
    t0 = now();
    const double c0 = bench_cpu_now();
    if (sf_stag_step_advance(S, u, p, dt, &info, &err) != SF_OK) goto done;
    cpu[s] = reduce(bench_cpu_now() - c0, MPI_MAX);
    wall[s] = now() - t0;
    its_v += info.viscous.iterations;
    its_p += info.projection.iterations;
  }
  const double mem = reduce(rss_bytes() - rss0, MPI_SUM);
  qsort(wall, (size_t)steps, sizeof wall[0], bench_compare_doubles);
  qsort(cpu, (size_t)steps, sizeof cpu[0], bench_compare_doubles);
  const double cells = (double)sf_stag_count(g, SF_STAG_CELL);
  const int ranks = sf_parallel_size();
  if (sf_parallel_rank() == 0) {
    printf("stag_scaling 3D %d^3 (%.0f cells), %d rank(s), dt %.3e, %d steps\n", n, cells, ranks,
           dt, steps);
    printf("  first step (set-ups) %.3f s\n", first);
    printf(
        "  step wall min %.3f s, median %.3f s; CPU of the busiest rank min %.3f s, median "
        "%.3f s\n",
        wall[0], wall[steps / 2], cpu[0], cpu[steps / 2]);
    printf("  iterations per solve: viscous %.1f, pressure %.1f\n", (double)its_v / steps,
           (double)its_p / steps);
    printf("  cells x steps / s per rank: %.3g (wall min), %.3g (wall median), %.3g (CPU min)\n",
           cells / wall[0] / ranks, cells / wall[steps / 2] / ranks, cells / cpu[0] / ranks);
    printf("  memory: %.0f MB over the ranks, %.0f bytes per cell\n", mem / 1e6, mem / cells);
    bench_csv csv = bench_csv_open(csv_path, "stag_scaling");
    const long size = (long)cells;
    bench_csv_row(&csv, "step", "wall_min", ranks, size, wall[0], "s");
    bench_csv_row(&csv, "step", "wall_median", ranks, size, wall[steps / 2], "s");
    bench_csv_row(&csv, "step", "cpu_min", ranks, size, cpu[0], "s");
    bench_csv_row(&csv, "step", "cells_steps_per_s_per_rank_cpu", ranks, size,
                  cells / cpu[0] / ranks, "1/s");
    bench_csv_row(&csv, "step", "bytes_per_cell", ranks, size, mem / cells, "B");
    bench_csv_close(&csv);
  }
  rc = 0;
done:
  if (rc) fprintf(stderr, "stag_scaling: %s\n", err.message);
  sf_stag_field_destroy(&u);
  sf_stag_field_destroy(&p);
  sf_stag_step_destroy(&S);
  sf_stag_destroy(&g);
  sf_parallel_finalize();
  return rc;
}
