/* coarse_grain.c — the cost of one coarse-graining sample (coarse_grain.h) on a packing of the
 * reference size: 10000 disks (diameters 0.9 to 1.1 d) on a jittered hexagonal lattice of
 * pitch 1.12 d, every neighbour pair in contact (about 3 contacts per disk), cells of size d.
 * The discrete driver takes one sample every 10 steps and one per snapshot; the figure to
 * compare with is the cost of a step (bench/RESULTS.md). Also timed: binning the disks by
 * their centre (the earlier method, phi above 1), for the ratio.
 *
 *   coarse_grain [--repeat R] [--csv PATH]
 *
 * Prints the wall time per sample (min and median of R) and the throughput in disks per
 * second. */
#define _POSIX_C_SOURCE 200809L
#include "siloflow/coarse_grain.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_csv.h"
#include "siloflow/rng.h"

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int compare(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

enum { COLS = 100, ROWS = 100, N = COLS * ROWS };

int main(int argc, char **argv) {
  int repeat = 21;
  const char *csv_path = NULL;
  for (int k = 1; k < argc; k++) {
    if (strcmp(argv[k], "--repeat") == 0 && k + 1 < argc)
      repeat = atoi(argv[++k]);
    else if (strcmp(argv[k], "--csv") == 0 && k + 1 < argc)
      csv_path = argv[++k];
    else {
      fprintf(stderr, "usage: coarse_grain [--repeat R] [--csv PATH]\n");
      return 2;
    }
  }
  if (repeat < 1) repeat = 1;
  const double d = 2e-3, a = 1.12 * d, pi = 3.14159265358979323846;
  static double x[N], y[N], r[N], m[N], vx[N], vy[N], w[N];
  sf_rng *rng = sf_rng_create(7);
  for (int j = 0; j < ROWS; j++)
    for (int i = 0; i < COLS; i++) {
      int k = j * COLS + i;
      r[k] = 0.5 * d * sf_rng_uniform_range(rng, 0.9, 1.1);
      x[k] = (i + 0.5 + 0.5 * (j % 2)) * a + sf_rng_uniform_range(rng, -0.005, 0.005) * d;
      y[k] = (j + 0.5) * a * sqrt(3.0) / 2.0 + sf_rng_uniform_range(rng, -0.005, 0.005) * d;
      m[k] = 2500 * pi * r[k] * r[k];
      vx[k] = sf_rng_uniform_range(rng, -0.1, 0.1);
      vy[k] = sf_rng_uniform_range(rng, -0.1, 0.1);
      w[k] = 0.0;
    }
  /* contacts: each disk with its right neighbour and the two above */
  static int ci[3 * N], cj[3 * N];
  static double cnx[3 * N], cny[3 * N], gap[3 * N], rn[3 * N], rt[3 * N];
  int nc = 0;
  for (int j = 0; j < ROWS; j++)
    for (int i = 0; i < COLS; i++) {
      int k = j * COLS + i, up = j % 2 ? 1 : 0;
      int nb[3] = {i + 1 < COLS ? k + 1 : -1,
                   j + 1 < ROWS && i - 1 + up >= 0 ? k + COLS - 1 + up : -1,
                   j + 1 < ROWS && i + up < COLS ? k + COLS + up : -1};
      for (int q = 0; q < 3; q++) {
        if (nb[q] < 0) continue;
        int o = nb[q];
        double ex = x[k] - x[o], ey = y[k] - y[o], len = hypot(ex, ey);
        ci[nc] = k;
        cj[nc] = o;
        cnx[nc] = ex / len;
        cny[nc] = ey / len;
        gap[nc] = len - r[k] - r[o];
        rn[nc] = sf_rng_uniform_range(rng, 0.0, 1e-6);
        rt[nc] = sf_rng_uniform_range(rng, -0.4e-6, 0.4e-6);
        nc++;
      }
    }
  sf_rng_destroy(&rng);
  const sf_dem_bodies b = {N, x, y, vx, vy, w, r, m};
  const sf_dem_contacts c = {nc, ci, cj, cnx, cny, gap, rn, rt};
  const sf_cg_grid g = {(int)ceil((COLS + 1) * a / d), (int)ceil(ROWS * a / d), 0.0, 0.0, d, d};
  const size_t cells = (size_t)g.nx * g.ny;
  double *sums = malloc(cells * SF_CG_WIDTH * sizeof *sums);
  double *bins = malloc(cells * sizeof *bins);
  double *t_cg = malloc((size_t)repeat * sizeof *t_cg),
         *t_bin = malloc((size_t)repeat * sizeof *t_bin);
  if (!sums || !bins || !t_cg || !t_bin) return 1;
  double check = 0.0;
  for (int k = 0; k < repeat; k++) {
    double t0 = now();
    sf_cg_sample(&g, &b, &c, 5e-4, sums);
    t_cg[k] = now() - t0;
    check += sums[SF_CG_WIDTH * (cells / 2)];
    t0 = now();
    memset(bins, 0, cells * sizeof *bins);
    for (int q = 0; q < N; q++) {
      int i = (int)floor(x[q] / d), j = (int)floor(y[q] / d);
      if (i >= 0 && j >= 0 && i < g.nx && j < g.ny) bins[(size_t)j * g.nx + i] += pi * r[q] * r[q];
    }
    t_bin[k] = now() - t0;
    check += bins[cells / 2];
  }
  qsort(t_cg, (size_t)repeat, sizeof *t_cg, compare);
  qsort(t_bin, (size_t)repeat, sizeof *t_bin, compare);
  const double cg_min = t_cg[0], cg_med = t_cg[repeat / 2], bin_min = t_bin[0],
               bin_med = t_bin[repeat / 2];
  printf("coarse-graining sample: %d disks, %d contacts, %d x %d cells of d, %d repeats\n", N, nc,
         g.nx, g.ny, repeat);
  printf("  exact areas + stress: %.3f ms min, %.3f ms median (%.3g disks/s)\n", 1e3 * cg_min,
         1e3 * cg_med, N / cg_min);
  printf("  binning by centre (area only): %.3f ms min, %.3f ms median; ratio %.1f (medians)\n",
         1e3 * bin_min, 1e3 * bin_med, cg_med / bin_med);
  printf("  (checksum %.6g)\n", check);
  bench_csv csv = bench_csv_open(csv_path, "coarse_grain");
  bench_csv_row(&csv, "sample", "wall_min", 1, N, cg_min, "s");
  bench_csv_row(&csv, "sample", "wall_median", 1, N, cg_med, "s");
  bench_csv_row(&csv, "sample", "throughput", 1, N, N / cg_min, "disks/s");
  bench_csv_row(&csv, "centre_binning", "wall_median", 1, N, bin_med, "s");
  bench_csv_close(&csv);
  free(sums);
  free(bins);
  free(t_cg);
  free(t_bin);
  return 0;
}
