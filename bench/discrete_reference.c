/* discrete_reference.c — benchmark of the discrete solver (make bench; not a test).
 *
 * 1. The reference case (discrete-2d: d = 2 mm, D = 10 d, L = 3 D, 10000 disks, NLGS
 *    tolerance 1e-4, cap 500 sweeps): the packing is deposited once (or read from the cache,
 *    $SILOFLOW_CACHE...), the outlet opens, and `--steps` steps (default 200 of the 20000)
 *    are timed at 1 and 2 threads from the same packing. Prints wall time, disk-steps per
 *    second, mean NLGS sweeps and contacts per step, capped steps, and the projected time of
 *    the full 20000 steps (wall / steps x 20000). `--steps 20000` times the real thing.
 *    `--relaxation W` sets the NLGS over-relaxation omega and `--cap N` the sweep cap of the
 *    discharge (both after the deposition: the cached packing is the same); `--residual TOL` the
 *    true-residual stopping rule of the discharge (contact.h, checked every 10 sweeps) and
 *    `--skip-zero` the skipping of contacts whose impulse stays 0. The mean true residual per
 *    step is printed with the sweeps.
 * 2. Scaling: N = 2500 ... 40000 disks on the deposition lattice of the same silo, 100 steps
 *    with exactly 30 sweeps each (tolerance 0), so that the cost per step isolates the cost
 *    of detection + sweeps, which must grow linearly with N (cost per disk-step constant).
 *
 * Output: human-readable lines and one CSV block (`csv,...`) per measurement. The machine
 * may be shared: repeat with --repeat R and read the min and the median. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_csv.h"
#include "bench_silo.h"
#include "core/progress.h"
#include "run/packing_cache.h"

/* Process CPU time, s (all threads): the better measure on a shared machine. */
static double cpu_time(void) {
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int cmp(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

int main(int argc, char **argv) {
  int steps = 200, repeat = 1, cap = 0;
  double residual = 0.0; /* --residual TOL: the true-residual stopping rule (contact.h) */
  bool skip_zero = false;
  const char *csv_path = NULL;
  double omega = 1.0;
  bool skip_reference = false, skip_scaling = false;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--steps") && i + 1 < argc)
      steps = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--repeat") && i + 1 < argc)
      repeat = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--relaxation") && i + 1 < argc)
      omega = atof(argv[++i]);
    else if (!strcmp(argv[i], "--cap") && i + 1 < argc)
      cap = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--residual") && i + 1 < argc)
      residual = atof(argv[++i]);
    else if (!strcmp(argv[i], "--skip-zero"))
      skip_zero = true;
    else if (!strcmp(argv[i], "--no-reference"))
      skip_reference = true;
    else if (!strcmp(argv[i], "--no-scaling"))
      skip_scaling = true;
    else if (!strcmp(argv[i], "--csv") && i + 1 < argc)
      csv_path = argv[++i];
    else {
      fprintf(stderr,
              "usage: discrete_reference [--steps N] [--repeat R] [--relaxation W] [--cap N] "
              "[--residual TOL] [--skip-zero] [--no-reference] [--no-scaling] [--csv PATH]\n");
      return 2;
    }
  }
  bench_csv csv = bench_csv_open(csv_path, "discrete_reference");
  sf_error err;
  char cache[4096];
  const char *cache_dir = sf_packing_cache_dir(cache, sizeof cache, &err) == SF_OK ? cache : NULL;

  if (!skip_reference) {
    printf(
        "reference case: 10000 disks, D = 10 d, tolerance 1e-4 (cap %d), relaxation %g, %d of "
        "20000 "
        "steps, %d repeat(s)\n",
        cap > 0 ? cap : 500, omega, steps, repeat);
    for (int threads = 1; threads <= 2; threads++) {
      double *walls = malloc((size_t)repeat * sizeof(double)),
             *cpus = malloc((size_t)repeat * sizeof(double));
      double it = 0, contacts = 0, truth = 0;
      long capped = 0;
      for (int rep = 0; rep < repeat; rep++) {
        sf_silo_params p = bench_reference_params(10000);
        p.threads = threads;
        sf_silo *s = bench_open_silo(&p, cache_dir);
        /* after the deposition, so that the cached (plain NLGS, cap 500) packing is used */
        sf_dem_set_relaxation(sf_silo_world(s), omega);
        if (cap > 0) sf_dem_set_numerics(sf_silo_world(s), p.theta, p.nlgs_tolerance, cap);
        if (residual > 0) sf_dem_set_residual_rule(sf_silo_world(s), residual, 10);
        sf_dem_set_skip_zero(sf_silo_world(s), skip_zero);
        it = contacts = truth = 0;
        capped = 0;
        double t0 = sf_wall_time(), c0 = cpu_time();
        for (int k = 0; k < steps; k++) {
          sf_silo_step_info si;
          bench_step(s, &si);
          it += si.dem.nlgs.iterations;
          truth += si.dem.nlgs.true_residual.quad;
          contacts += si.dem.contacts;
          capped += !si.dem.nlgs.converged;
        }
        walls[rep] = sf_wall_time() - t0;
        cpus[rep] = cpu_time() - c0;
        sf_silo_destroy(&s);
      }
      qsort(walls, (size_t)repeat, sizeof *walls, cmp);
      qsort(cpus, (size_t)repeat, sizeof *cpus, cmp);
      double wmin = walls[0], wmed = walls[repeat / 2];
      printf(
          "  %d thread(s): wall min %.2f s median %.2f s (CPU min %.2f s) for %d steps; %.3g "
          "disk-steps/s; "
          "%.1f sweeps and %.0f contacts per step; mean true residual %.2e; %ld capped steps; "
          "%.1f ms per step; projected 20000 steps: %.0f s wall\n",
          threads, wmin, wmed, cpus[0], steps, 10000.0 * steps / wmin, it / steps, contacts / steps,
          truth / steps, capped, 1e3 * wmin / steps, wmin / steps * 20000);
      bench_csv_row(&csv, "reference", "wall_min", threads, 10000, wmin, "s");
      bench_csv_row(&csv, "reference", "wall_median", threads, 10000, wmed, "s");
      bench_csv_row(&csv, "reference", "cpu_min", threads, 10000, cpus[0], "s");
      bench_csv_row(&csv, "reference", "steps", threads, 10000, steps, "1");
      bench_csv_row(&csv, "reference", "disk_steps_per_s", threads, 10000, 10000.0 * steps / wmin,
                    "1/s");
      bench_csv_row(&csv, "reference", "sweeps_per_step", threads, 10000, it / steps, "1");
      bench_csv_row(&csv, "reference", "contacts_per_step", threads, 10000, contacts / steps, "1");
      bench_csv_row(&csv, "reference", "capped_steps", threads, 10000, (double)capped, "1");
      bench_csv_row(&csv, "reference", "mean_true_residual", threads, 10000, truth / steps, "1");
      free(walls);
      free(cpus);
    }
  }
  if (!skip_scaling) {
    printf("scaling: lattice in the closed silo, 100 steps of exactly 30 sweeps, 1 thread\n");
    const int sizes[5] = {2500, 5000, 10000, 20000, 40000};
    for (int q = 0; q < 5; q++) {
      double *walls = malloc((size_t)repeat * sizeof(double)),
             *cpus = malloc((size_t)repeat * sizeof(double));
      double contacts = 0;
      for (int rep = 0; rep < repeat; rep++) {
        sf_silo_params p = bench_reference_params(sizes[q]);
        p.nlgs_tolerance = 1e-300;
        p.nlgs_max_iterations = 30;
        p.settle_max_steps = 0; /* the lattice only: the disks are placed, not settled */
        sf_silo *s = NULL;
        if (sf_silo_create(&p, &s, &err) != SF_OK) {
          fprintf(stderr, "%s\n", err.message);
          return 1;
        }
        sf_deposit_info di;
        if (sf_silo_deposit(s, NULL, NULL, &di, &err) != SF_OK) {
          fprintf(stderr, "%s\n", err.message);
          return 1;
        }
        sf_dem_set_numerics(sf_silo_world(s), 0.5, 1e-300, 30);
        contacts = 0;
        double t0 = sf_wall_time(), c0 = cpu_time();
        for (int k = 0; k < 100; k++) {
          sf_silo_step_info si;
          bench_step(s, &si);
          contacts += si.dem.contacts;
        }
        walls[rep] = sf_wall_time() - t0;
        cpus[rep] = cpu_time() - c0;
        sf_silo_destroy(&s);
      }
      qsort(walls, (size_t)repeat, sizeof *walls, cmp);
      qsort(cpus, (size_t)repeat, sizeof *cpus, cmp);
      double per_step = walls[0] / 100, cpu_step = cpus[0] / 100;
      printf(
          "  N = %5d: %.3f ms per step wall (min), %.3f ms CPU; %.1f ns CPU per disk-sweep, %.0f "
          "contacts per "
          "step\n",
          sizes[q], per_step * 1e3, cpu_step * 1e3, cpu_step / 30 / sizes[q] * 1e9, contacts / 100);
      bench_csv_row(&csv, "scaling", "wall_per_step_min", 1, sizes[q], per_step, "s");
      bench_csv_row(&csv, "scaling", "wall_per_step_median", 1, sizes[q], walls[repeat / 2] / 100,
                    "s");
      bench_csv_row(&csv, "scaling", "cpu_per_step", 1, sizes[q], cpu_step, "s");
      bench_csv_row(&csv, "scaling", "cpu_per_disk_sweep", 1, sizes[q], cpu_step / 30 / sizes[q],
                    "s");
      bench_csv_row(&csv, "scaling", "contacts_per_step", 1, sizes[q], contacts / 100, "1");
      free(walls);
      free(cpus);
    }
  }
  bench_csv_close(&csv);
  return 0;
}
