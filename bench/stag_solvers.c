/* stag_solvers.c — the staggered grid's linear solves (stag.h): cells x solves per second per
 * rank and iterations per solve, for the exact projection (pressure Poisson, density ratio
 * 1e3 with an orifice) and the implicit viscous solve (viscosity ratio e^8 ~ 3e3, rho/dt of a
 * CFL-limited step), in 2D on the continuum-2d grid (64 x 256) and on a 3D box of n^3 cells.
 * Run it on 1 and on 2 ranks (mpirun -np 2) for the strong scaling (bench/RESULTS.md).
 *
 *   stag_solvers [--n3 N] [--solves K] [--only 2d|3d] [--csv PATH]
 *
 * Each solve starts from the same state (u, p reset), so every repeat does the same work;
 * times are the slowest rank's (barrier before and after), min and median over the repeats,
 * and the CPU time a solve of the busiest rank (the measure that survives a loaded machine;
 * it includes the resets of u and p between the solves). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <mpi.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_csv.h"
#include "bench_time.h"
#include "siloflow/stag.h"

enum { MAX_SOLVES = 64 };

/* the wall clock after a barrier: the slowest rank's time */
static double now(void) {
  MPI_Barrier(MPI_COMM_WORLD);
  return bench_now();
}

static double max_over_ranks(double v) {
  double all = v;
  MPI_Allreduce(&v, &all, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  return all;
}

static bool orifice(void *ctx, int dir, int side, const double x[3]) {
  return dir == 0 && side == 1 && x[1] > 0.1 && x[1] < 0.3;
}
static double swirl(void *ctx, int dir, const double x[3]) {
  return cos(dir + x[0] + 2.0 * x[1] + 3.0 * x[2]);
}
static double layers(void *ctx, int dir, const double x[3]) {
  return x[1] < 0.7 ? 1.0 : 1e-3;
}
static double wavy_eta(void *ctx, int dir, const double x[3]) {
  return exp(4.0 * sin(6.0 * x[0]) * cos(5.0 * x[1] + x[2]));
}
static double one(void *ctx, int dir, const double x[3]) {
  return 1.0;
}
static double zero(void *ctx, int dir, const double x[3]) {
  return 0.0;
}

typedef struct {
  const char *name;
  int dim, n[3];
  long cells;
} problem;

static void report(bench_csv *csv, const problem *pb, const char *what, double *t, int k,
                   double setup, double its, double cpu) {
  qsort(t, (size_t)k, sizeof *t, bench_compare_doubles);
  const int ranks = sf_parallel_size();
  const double med = t[k / 2];
  const double rate = (double)pb->cells / t[0] / ranks;
  if (sf_parallel_rank() == 0) {
    printf(
        "%-4s %-9s %9ld cells  %d rank(s): set-up %.3f s, solve min %.4f s median %.4f s "
        "(CPU %.4f s a solve on the busiest rank), %.1f iterations, %.3g cells x solves / s / "
        "rank\n",
        pb->name, what, pb->cells, ranks, setup, t[0], med, cpu, its, rate);
    char section[64];
    snprintf(section, sizeof section, "%s-%s", pb->name, what);
    bench_csv_row(csv, section, "setup_seconds", ranks, pb->cells, setup, "s");
    bench_csv_row(csv, section, "solve_seconds_min", ranks, pb->cells, t[0], "s");
    bench_csv_row(csv, section, "solve_seconds_median", ranks, pb->cells, med, "s");
    bench_csv_row(csv, section, "iterations_per_solve", ranks, pb->cells, its, "1");
    bench_csv_row(csv, section, "cpu_seconds_per_solve", ranks, pb->cells, cpu, "s");
    bench_csv_row(csv, section, "cells_solves_per_second_per_rank", ranks, pb->cells, rate, "1/s");
  }
}

static int run(bench_csv *csv, const problem *pb, int solves) {
  sf_stag_def def = {.dim = pb->dim, .is_open = orifice};
  for (int d = 0; d < 3; d++) {
    def.n[d] = pb->n[d];
    def.hi[d] = (double)pb->n[d] / pb->n[0];
  }
  sf_error err = {0};
  sf_stag *g = NULL;
  sf_stag_field *rho = NULL, *eta = NULL, *p = NULL, *u = NULL, *rhs = NULL;
  const sf_stag_solver_def sd = {.rtol = 1e-8, .atol = 1e-50, .max_iterations = 500};
  sf_stag_poisson *P = NULL;
  sf_stag_viscous *V = NULL;
  if (sf_stag_create(&def, &g, &err) != SF_OK ||
      sf_stag_field_create(g, SF_STAG_CELL, &rho, &err) != SF_OK ||
      sf_stag_field_create(g, SF_STAG_CELL, &eta, &err) != SF_OK ||
      sf_stag_field_create(g, SF_STAG_CELL, &p, &err) != SF_OK ||
      sf_stag_field_create(g, SF_STAG_FACE, &u, &err) != SF_OK ||
      sf_stag_field_create(g, SF_STAG_FACE, &rhs, &err) != SF_OK ||
      sf_stag_poisson_create(g, &sd, &P, &err) != SF_OK ||
      sf_stag_viscous_create(g, &sd, &V, &err) != SF_OK) {
    fprintf(stderr, "stag_solvers: %s\n", err.message);
    return 3;
  }
  sf_stag_field_set(rho, layers, NULL);
  sf_stag_field_set(eta, wavy_eta, NULL);
  double t[MAX_SOLVES], its = 0.0;
  sf_stag_solve_info info = {0};
  /* projection: the first solve includes BoomerAMG's set-up */
  double t0 = now();
  sf_status s = sf_stag_poisson_set_density(P, rho, &err);
  sf_stag_field_set(u, swirl, NULL);
  sf_stag_field_set(p, zero, NULL);
  if (s == SF_OK) s = sf_stag_project(P, u, 1e-3, 0.0, p, &info, &err);
  const double setup_p = now() - t0;
  double c0 = bench_cpu_now();
  for (int k = 0; k < solves && s == SF_OK; k++) {
    sf_stag_field_set(u, swirl, NULL);
    sf_stag_field_set(p, zero, NULL);
    t0 = now();
    s = sf_stag_project(P, u, 1e-3, 0.0, p, &info, &err);
    t[k] = now() - t0;
    its += info.iterations;
  }
  if (s != SF_OK) {
    fprintf(stderr, "stag_solvers: %s\n", err.message);
    return 3;
  }
  const double cpu_p = max_over_ranks(bench_cpu_now() - c0) / solves;
  report(csv, pb, "projection", t, solves, setup_p, its / solves, cpu_p);
  /* viscous: dt = 0.1 h (a CFL step at speed ~10), rho = 1 */
  const double dt = 0.1 * sf_stag_h(g, 0);
  sf_stag_field_set(rho, one, NULL);
  its = 0.0;
  t0 = now();
  s = sf_stag_viscous_set(V, eta, rho, NULL, dt, &err);
  sf_stag_field_set(rhs, swirl, NULL);
  sf_stag_field_set(u, zero, NULL);
  if (s == SF_OK) s = sf_stag_viscous_solve(V, rhs, u, &info, &err);
  const double setup_v = now() - t0;
  c0 = bench_cpu_now();
  for (int k = 0; k < solves && s == SF_OK; k++) {
    sf_stag_field_set(u, zero, NULL);
    t0 = now();
    s = sf_stag_viscous_solve(V, rhs, u, &info, &err);
    t[k] = now() - t0;
    its += info.iterations;
    if (info.direct && sf_parallel_rank() == 0) printf("  (LU fallback used)\n");
  }
  if (s != SF_OK) {
    fprintf(stderr, "stag_solvers: %s\n", err.message);
    return 3;
  }
  const double cpu_v = max_over_ranks(bench_cpu_now() - c0) / solves;
  report(csv, pb, "viscous", t, solves, setup_v, its / solves, cpu_v);
  sf_stag_poisson_destroy(&P);
  sf_stag_viscous_destroy(&V);
  sf_stag_field_destroy(&rho);
  sf_stag_field_destroy(&eta);
  sf_stag_field_destroy(&p);
  sf_stag_field_destroy(&u);
  sf_stag_field_destroy(&rhs);
  sf_stag_destroy(&g);
  return 0;
}

int main(int argc, char **argv) {
  const char *csv_path = NULL, *only = NULL;
  int n3 = 100, solves = 5;
  for (int i = 1; i < argc; i++) {
    if (strcmp(argv[i], "--csv") == 0 && i + 1 < argc)
      csv_path = argv[++i];
    else if (strcmp(argv[i], "--n3") == 0 && i + 1 < argc)
      n3 = atoi(argv[++i]);
    else if (strcmp(argv[i], "--solves") == 0 && i + 1 < argc)
      solves = atoi(argv[++i]);
    else if (strcmp(argv[i], "--only") == 0 && i + 1 < argc)
      only = argv[++i];
    else {
      fprintf(stderr, "usage: stag_solvers [--n3 N] [--solves K] [--only 2d|3d] [--csv PATH]\n");
      return 2;
    }
  }
  if (solves < 1 || solves > MAX_SOLVES || n3 < 4) {
    fprintf(stderr, "stag_solvers: --solves 1..%d, --n3 >= 4\n", MAX_SOLVES);
    return 2;
  }
  sf_error err = {0};
  if (sf_parallel_init(NULL, &err) != SF_OK) {
    fprintf(stderr, "stag_solvers: %s\n", err.message);
    return 3;
  }
  bench_csv csv = bench_csv_open(sf_parallel_rank() == 0 ? csv_path : NULL, "stag_solvers");
  const problem p2 = {"2d", 2, {64, 256, 1}, 64L * 256L};
  const problem p3 = {"3d", 3, {n3, n3, n3}, (long)n3 * n3 * n3};
  int code = 0;
  if (!only || strcmp(only, "2d") == 0) code = run(&csv, &p2, solves);
  if (code == 0 && (!only || strcmp(only, "3d") == 0)) code = run(&csv, &p3, solves);
  bench_csv_close(&csv);
  sf_parallel_finalize();
  return code;
}
