/* vof_advection.c — benchmark of the VOF advection in 3D and 2D (not a test).
 *
 *   vof_advection [--n N] [--steps S] [--repeat R] [--csv PATH]
 *
 * A sphere of radius 0.25 in the unit box (N^3 cells, default N = 100: 1e6 cells) advected by
 * LeVeque's 3D deformation field (face velocities from node differences of its stream functions,
 * discretely solenoidal) for S steps (default 20) at CFL 0.4, with 1 and 2 OpenMP threads, R runs
 * each (default 3): wall time per step (min and median of the runs), process CPU time per step
 * (min), cells x steps per second from the minimum wall time, and the volume drift. The same for a
 * 2D field of about as many cells (a disk in LeVeque's single vortex on a 1000^2 grid for N = 100).
 * Prints a table; --csv PATH writes the same figures as CSV (bench_csv.h). */
#define _POSIX_C_SOURCE 200809L /* clock_gettime, CLOCK_MONOTONIC under -std=c17 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_csv.h"
#include "siloflow/init.h"
#include "siloflow/vof.h"

#define PI 3.14159265358979323846

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static double psi(double x, double y, double z) {
  double a = sin(PI * x), b = sin(PI * y);
  return a * a * b * b * sin(2 * PI * z) / PI;
}

/* Face velocities of the deformation (3D) or of the single vortex (2D: z unused). */
static void set_field(const sf_vof_def *d, sf_real *vel[3]) {
  const int nx = d->nx, ny = d->ny, nz = d->nz;
  const double h = d->h;
  const bool three = nz > 1;
  for (int k = 0; k < nz; k++) {
    double zc = three ? (k + 0.5) * h : 0.25; /* sin(2 pi z) = 1 in 2D */
    for (int j = 0; j < ny; j++)
      for (int i = 0; i <= nx; i++) {
        double u = (psi(i * h, (j + 1) * h, zc) - psi(i * h, j * h, zc)) / h;
        if (three)
          u += (psi(i * h, (k + 1) * h, (j + 0.5) * h) - psi(i * h, k * h, (j + 0.5) * h)) / h;
        vel[0][((size_t)k * ny + j) * (nx + 1) + i] = u;
      }
    for (int j = 0; j <= ny; j++)
      for (int i = 0; i < nx; i++)
        vel[1][((size_t)k * (ny + 1) + j) * nx + i] =
            -(psi((i + 1) * h, j * h, zc) - psi(i * h, j * h, zc)) / h;
  }
  if (!three) return;
  for (int k = 0; k <= nz; k++)
    for (int j = 0; j < ny; j++)
      for (int i = 0; i < nx; i++)
        vel[2][((size_t)k * ny + j) * nx + i] =
            -(psi((i + 1) * h, k * h, (j + 0.5) * h) - psi(i * h, k * h, (j + 0.5) * h)) / h;
}

/* The sphere (disk) r = 0.25 at (0.35, 0.35, 0.35), 4 samples per direction in the cut cells. */
static void set_ball(const sf_vof *v, sf_real *f) {
  const sf_vof_def *d = sf_vof_get_def(v);
  const bool three = d->nz > 1;
  const double h = d->h, r = 0.25, c = 0.35;
  for (int k = 0; k < d->nz; k++)
    for (int j = 0; j < d->ny; j++)
      for (int i = 0; i < d->nx; i++) {
        int in = 0, ns = three ? 4 : 1, total = 0;
        for (int a = 0; a < 4; a++)
          for (int b = 0; b < 4; b++)
            for (int e = 0; e < ns; e++) {
              double x = (i + (a + 0.5) / 4) * h - c, y = (j + (b + 0.5) / 4) * h - c;
              double z = three ? (k + (e + 0.5) / 4) * h - c : 0.0;
              in += x * x + y * y + z * z < r * r;
              total++;
            }
        size_t idx = three ? sf_vof_index_3d(d->nx, d->ny, i, j, k) : sf_vof_index(d->nx, i, j);
        f[idx] = (double)in / total;
      }
  sf_vof_fill_ghosts(v, f);
}

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

typedef struct result {
  double min_ms, median_ms, cpu_ms, drift; /* cpu_ms: process CPU per step, min over runs */
  long cells;
} result;

static int run(int nx, int ny, int nz, int threads, int steps, int repeat, result *res) {
  sf_vof_def def =
      nz > 1 ? sf_vof_default_def_3d(nx, ny, nz, 1.0 / nx) : sf_vof_default_def(nx, ny, 1.0 / nx);
  def.threads = threads;
  sf_vof *v = NULL;
  sf_error err;
  if (sf_vof_create(&def, NULL, &v, &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    return 1;
  }
  const int dim = sf_vof_dim(v);
  sf_real *f = malloc(sf_vof_field_size(v) * sizeof *f), *vel[3] = {NULL, NULL, NULL};
  for (int d = 0; d < dim; d++) vel[d] = malloc(sf_vof_face_count(v, d) * sizeof(sf_real));
  if (f == NULL || vel[0] == NULL || vel[1] == NULL || (dim == 3 && vel[2] == NULL)) {
    fprintf(stderr, "vof_advection: out of memory\n");
    return 1;
  }
  set_field(&def, vel);
  const sf_real *const cv[3] = {vel[0], vel[1], vel[2]};
  const double dt = 0.8 * sf_vof_max_dt_nd(v, cv); /* CFL 0.4 */
  double ms[16];
  res->cpu_ms = INFINITY;
  res->cells = (long)nx * ny * nz;
  for (int r = 0; r < repeat; r++) {
    set_ball(v, f);
    double v0 = sf_vof_volume(v, f), t0 = now(), c0 = (double)clock() / CLOCKS_PER_SEC;
    for (int s = 0; s < steps; s++)
      if (sf_vof_advect_nd(v, f, cv, dt, s, NULL, &err) != SF_OK) {
        fprintf(stderr, "%s\n", err.message);
        return 1;
      }
    ms[r] = 1e3 * (now() - t0) / steps;
    res->cpu_ms = fmin(res->cpu_ms, 1e3 * ((double)clock() / CLOCKS_PER_SEC - c0) / steps);
    res->drift = fabs(sf_vof_volume(v, f) - v0) / v0;
  }
  qsort(ms, (size_t)repeat, sizeof ms[0], cmp_double);
  res->min_ms = ms[0];
  res->median_ms = ms[repeat / 2];
  for (int d = 0; d < dim; d++) free(vel[d]);
  free(f);
  sf_vof_destroy(&v);
  return 0;
}

int main(int argc, char **argv) {
  sf_init();
  int n = 100, steps = 20, repeat = 3;
  const char *csv_path = NULL;
  for (int a = 1; a < argc; a++) {
    if (strcmp(argv[a], "--n") == 0 && a + 1 < argc)
      n = atoi(argv[++a]);
    else if (strcmp(argv[a], "--steps") == 0 && a + 1 < argc)
      steps = atoi(argv[++a]);
    else if (strcmp(argv[a], "--repeat") == 0 && a + 1 < argc)
      repeat = atoi(argv[++a]);
    else if (strcmp(argv[a], "--csv") == 0 && a + 1 < argc)
      csv_path = argv[++a];
    else {
      fprintf(stderr, "usage: vof_advection [--n N] [--steps S] [--repeat R] [--csv PATH]\n");
      return 2;
    }
  }
  if (n < 8 || n > 1000 || steps < 1 || repeat < 1 || repeat > 16) {
    fprintf(stderr, "vof_advection: need 8 <= N <= 1000, S >= 1, 1 <= R <= 16\n");
    return 2;
  }
  bench_csv csv = bench_csv_open(csv_path, "vof_advection");
  const int n2 = (int)lround(pow((double)n, 1.5)); /* 2D grid of about n^3 cells */
  printf("VOF advection: %d steps at CFL 0.4, %d runs each (ms per step: min / median)\n", steps,
         repeat);
  printf("%-4s %-10s %8s %10s %10s %10s %14s %10s\n", "dim", "grid", "threads", "min ms",
         "median ms", "CPU ms", "cells*steps/s", "drift");
  for (int dim = 3; dim >= 2; dim--)
    for (int threads = 1; threads <= 2; threads++) {
      result r;
      int st = dim == 3 ? run(n, n, n, threads, steps, repeat, &r)
                        : run(n2, n2, 1, threads, steps, repeat, &r);
      if (st != 0) return 3;
      char grid[32];
      if (dim == 3)
        snprintf(grid, sizeof grid, "%d^3", n);
      else
        snprintf(grid, sizeof grid, "%d^2", n2);
      double rate = r.cells / (1e-3 * r.min_ms);
      printf("%-4d %-10s %8d %10.1f %10.1f %10.1f %14.3e %10.1e\n", dim, grid, threads, r.min_ms,
             r.median_ms, r.cpu_ms, rate, r.drift);
      const char *section = dim == 3 ? "3d" : "2d";
      bench_csv_row(&csv, section, "step_ms_min", threads, r.cells, r.min_ms, "ms");
      bench_csv_row(&csv, section, "step_ms_median", threads, r.cells, r.median_ms, "ms");
      bench_csv_row(&csv, section, "step_cpu_ms_min", threads, r.cells, r.cpu_ms, "ms");
      bench_csv_row(&csv, section, "cells_steps_per_s", threads, r.cells, rate, "1/s");
      bench_csv_row(&csv, section, "volume_drift", threads, r.cells, r.drift, "1");
    }
  bench_csv_close(&csv);
  return 0;
}
