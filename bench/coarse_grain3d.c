/* coarse_grain3d.c — the cost of one slab-field sample of a sphere packing (coarse_grain3d.h)
 * at the size of the 3D benchmark: 20000 spheres (d = 1.129 mm, diameters 0.9 to 1.1 d) on a
 * jittered cubic lattice of pitch 1.1 d in the thin silo (L = 60 mm, W = 3.5 mm: 48 x 2
 * spheres per layer, as the thin silo's deposition), each sphere in contact with its
 * neighbours in +x, +y and +z (about 2.9 contacts per sphere), cells of d over (x, y). Three
 * slabs: the mid-plane [W/2 - d/2, W/2 + d/2], the front wall [0, d/2] and the whole
 * thickness [0, W].
 *
 *   coarse_grain3d [--repeat R] [--n N] [--csv PATH]
 *
 * Prints the wall time per sample (min and median of R) and the throughput in spheres per
 * second, per slab, and the mid-plane sample without its contacts (the volumes' share). */
#define _POSIX_C_SOURCE 200809L
#include "siloflow/coarse_grain3d.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_csv.h"
#include "bench_time.h"
#include "siloflow/rng.h"

enum { NX = 48, NZ = 2 };

int main(int argc, char **argv) {
  int repeat = 21, n = 20000;
  const char *csv_path = NULL;
  for (int k = 1; k < argc; k++) {
    if (strcmp(argv[k], "--repeat") == 0 && k + 1 < argc)
      repeat = atoi(argv[++k]);
    else if (strcmp(argv[k], "--n") == 0 && k + 1 < argc)
      n = atoi(argv[++k]);
    else if (strcmp(argv[k], "--csv") == 0 && k + 1 < argc)
      csv_path = argv[++k];
    else {
      fprintf(stderr, "usage: coarse_grain3d [--repeat R] [--n N] [--csv PATH]\n");
      return 2;
    }
  }
  if (repeat < 1) repeat = 1;
  if (n < NX * NZ) n = NX * NZ;
  const double d = 1.129e-3, a = 1.1 * d, L = 60e-3, W = 3.5e-3;
  const int layers = (n + NX * NZ - 1) / (NX * NZ);
  double *x = malloc(3 * (size_t)n * sizeof *x), *v = malloc(3 * (size_t)n * sizeof *v),
         *r = malloc((size_t)n * sizeof *r);
  double *end = malloc(9 * (size_t)n * sizeof *end), *branch = malloc(9 * (size_t)n * sizeof *end),
         *force = malloc(9 * (size_t)n * sizeof *end);
  if (!x || !v || !r || !end || !branch || !force) return 1;
  sf_rng *rng = sf_rng_create(7);
  for (int k = 0; k < n; k++) {
    const int i = k % NX, l = (k / NX) % NZ, j = k / (NX * NZ);
    r[k] = 0.5 * d * sf_rng_uniform_range(rng, 0.9, 1.1);
    x[3 * k] = (i + 0.5) * a + sf_rng_uniform_range(rng, -0.05, 0.05) * d;
    x[3 * k + 1] = (j + 0.5) * a;
    x[3 * k + 2] = (l + 0.5) * (W / NZ) + sf_rng_uniform_range(rng, -0.05, 0.05) * d;
    for (int c = 0; c < 3; c++) v[3 * k + c] = sf_rng_uniform_range(rng, -0.1, 0.1);
  }
  int nc = 0;
  for (int k = 0; k < n; k++) {
    const int i = k % NX, l = (k / NX) % NZ;
    const int nb[3] = {i + 1 < NX ? k + 1 : -1, k + NX * NZ < n ? k + NX * NZ : -1,
                       l + 1 < NZ ? k + NX : -1};
    for (int q = 0; q < 3; q++) {
      if (nb[q] < 0 || nb[q] >= n) continue;
      for (int c = 0; c < 3; c++) {
        end[3 * nc + c] = x[3 * k + c];
        branch[3 * nc + c] = x[3 * k + c] - x[3 * nb[q] + c];
        force[3 * nc + c] = sf_rng_uniform_range(rng, -1e-3, 1e-3);
      }
      nc++;
    }
  }
  sf_rng_destroy(&rng);
  const sf_cg3_spheres s = {n, x, v, r};
  const sf_cg3_contacts c = {nc, end, branch, force};
  const int n1 = (int)ceil(L / d), n2 = (int)ceil(layers * a / d);
  const size_t cells = (size_t)n1 * n2;
  double *sums = malloc(cells * SF_CG3_WIDTH * sizeof *sums);
  double *times = malloc((size_t)repeat * sizeof *times);
  if (!sums || !times) return 1;
  const struct {
    const char *name;
    double lo, hi;
  } slabs[3] = {{"mid_plane", 0.5 * (W - d), 0.5 * (W + d)},
                {"front_wall", 0.0, 0.5 * d},
                {"thickness", 0.0, W}};
  printf("slab-field sample: %d spheres, %d contacts, %d x %d cells of d, %d repeats\n", n, nc, n1,
         n2, repeat);
  bench_csv csv = bench_csv_open(csv_path, "coarse_grain3d");
  double check = 0.0;
  for (int sl = 0; sl < 3; sl++) {
    const sf_cg3_grid g = {2, n1, n2, 0.0, 0.0, d, d, slabs[sl].lo, slabs[sl].hi};
    for (int k = 0; k < repeat; k++) {
      const double t0 = bench_now();
      sf_cg3_sample(&g, &s, &c, sums);
      times[k] = bench_now() - t0;
      check += sums[SF_CG3_WIDTH * (cells / 2)];
    }
    double tmed;
    const double tmin = bench_min_median(times, repeat, &tmed);
    printf("  %-10s [%.3f, %.3f] mm: %.3f ms min, %.3f ms median (%.3g spheres/s)\n",
           slabs[sl].name, 1e3 * slabs[sl].lo, 1e3 * slabs[sl].hi, 1e3 * tmin, 1e3 * tmed,
           n / tmin);
    bench_csv_row(&csv, slabs[sl].name, "wall_min", 1, n, tmin, "s");
    bench_csv_row(&csv, slabs[sl].name, "wall_median", 1, n, tmed, "s");
    bench_csv_row(&csv, slabs[sl].name, "throughput", 1, n, n / tmin, "spheres/s");
  }
  /* the split of the mid-plane sample: the spheres' volumes and momenta alone */
  {
    const sf_cg3_grid g = {2, n1, n2, 0.0, 0.0, d, d, slabs[0].lo, slabs[0].hi};
    for (int k = 0; k < repeat; k++) {
      const double t0 = bench_now();
      sf_cg3_sample(&g, &s, NULL, sums);
      times[k] = bench_now() - t0;
      check += sums[SF_CG3_WIDTH * (cells / 2)];
    }
    double tmed;
    const double tmin = bench_min_median(times, repeat, &tmed);
    printf("  mid_plane without contacts: %.3f ms min, %.3f ms median\n", 1e3 * tmin, 1e3 * tmed);
    bench_csv_row(&csv, "mid_plane_no_contacts", "wall_median", 1, n, tmed, "s");
  }
  printf("  (checksum %.6g)\n", check);
  bench_csv_close(&csv);
  free(sums);
  free(times);
  free(x);
  free(v);
  free(r);
  free(end);
  free(branch);
  free(force);
  return 0;
}
