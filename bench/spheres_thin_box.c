/* spheres_thin_box.c — benchmark of the 3D contact dynamics of spheres (make bench; not a
 * test): a random deposit in the thin silo box of the experiments, L = 60 mm, W = 3.5 mm,
 * d = 1.129 mm (dispersion 0.2, glass, friction 0.4 between grains and 0.5 on the walls),
 * the orifice closed.
 *
 * The spheres start on a loose lattice (pitch 1.02 d_M, two across the thickness, x jitter
 * 0.05 d) on the floor, are settled for `--settle` steps (default 300; untimed, progress on
 * stderr), then `--steps` steps (default 20) are timed at 1 thread and the same number at 2
 * threads, alternately, `--repeat` times (default 1; on a shared machine read the min and the
 * median). Prints, per thread count: wall and CPU time, sphere x steps per second (per core,
 * also of the best repeat, and per CPU second: on a loaded machine the CPU time is the
 * steadier measure), sweeps
 * per step, the residual reached (true residual of contact3d.h, mean over the steps), capped
 * steps, contacts per step and the cost of one contact update (ns); with --csv PATH the same
 * figures as rows of bench_csv.h.
 * Options: --n N (default 20000), --dt S (default 2e-4 s, dt / sqrt(d/g) = 0.019), --cap C
 * (sweeps, default 200), --tol E (default 1e-4). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_csv.h"
#include "siloflow/init.h"
#include "siloflow/rng.h"
#include "siloflow/shapes3d.h"
#include "siloflow/spheres.h"

static double wall_time(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* Process CPU time, s (all threads): the better measure on a shared machine. */
static double cpu_time(void) {
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

typedef struct tally {
  double wall, cpu, sweeps, residual, contacts, updates;
  int steps, capped;
} tally;

static int run_steps(sf_spheres *w, int steps, tally *t) {
  sf_spheres_step_stats st;
  sf_error err;
  const double t0 = wall_time(), c0 = cpu_time();
  for (int s = 0; s < steps; s++) {
    if (sf_spheres_step(w, &st, &err) != SF_OK) {
      fprintf(stderr, "step failed: %s\n", err.message);
      return 3;
    }
    t->sweeps += st.solve.iterations;
    t->residual += st.solve.residual;
    t->contacts += st.contacts;
    t->updates += (double)st.contacts * st.solve.iterations;
    t->capped += !st.solve.converged;
  }
  t->wall += wall_time() - t0;
  t->cpu += cpu_time() - c0;
  t->steps += steps;
  return 0;
}

int main(int argc, char **argv) {
  int n = 20000, settle = 300, steps = 20, repeat = 1, cap = 200;
  double dt = 2e-4, tol = 1e-4;
  const char *csv_path = NULL;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--n") && i + 1 < argc)
      n = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--settle") && i + 1 < argc)
      settle = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--steps") && i + 1 < argc)
      steps = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--repeat") && i + 1 < argc)
      repeat = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--cap") && i + 1 < argc)
      cap = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--dt") && i + 1 < argc)
      dt = atof(argv[++i]);
    else if (!strcmp(argv[i], "--tol") && i + 1 < argc)
      tol = atof(argv[++i]);
    else if (!strcmp(argv[i], "--csv") && i + 1 < argc)
      csv_path = argv[++i];
    else {
      fprintf(stderr,
              "usage: spheres_thin_box [--n N] [--settle S] [--steps K] [--repeat R] [--cap C] "
              "[--dt S] [--tol E] [--csv PATH]\n");
      return 2;
    }
  }
  if (n < 100 || settle < 0 || steps < 1 || repeat < 1 || cap < 1 || !(dt > 0) || !(tol > 0)) {
    fprintf(stderr,
            "spheres_thin_box: --n >= 100, --settle >= 0, --steps, --repeat, --cap >= 1, "
            "--dt, --tol > 0\n");
    return 2;
  }
  sf_init();
  bench_csv csv = bench_csv_open(csv_path, "spheres_thin_box");
  const double d = 1.129e-3, dispersion = 0.2, dM = d * (1.0 + 0.5 * dispersion);
  const double L = 60e-3, W = 3.5e-3, pitch = 1.02 * dM;
  const int nx = (int)floor(L / pitch), per_layer = 2 * nx;
  const double H = (n / per_layer + 2) * pitch + 0.02;
  sf_spheres_params p = sf_spheres_default_params();
  p.dt = dt;
  p.capacity = n;
  p.max_radius = 0.5 * dM;
  p.lo[0] = p.lo[1] = p.lo[2] = -2.0 * dM;
  p.hi[0] = L + 2.0 * dM;
  p.hi[1] = H + 0.01;
  p.hi[2] = W + 2.0 * dM;
  p.friction = 0.4;
  p.tolerance = tol;
  p.max_iterations = cap;
  p.threads = 2;
  sf_spheres *w = NULL;
  sf_error err;
  if (sf_spheres_create(&p, &w, &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    return 2;
  }
  sf_geometry g = {.shape = SF_SILO_RECT,
                   .dimension = SF_DIM_3D,
                   .L = L,
                   .W = W,
                   .H = H,
                   .g = 9.81,
                   .orifice = {SF_WALL_RIGHT, 3.5 * dM, 0.0}};
  sf_shape3 walls[5];
  if (sf_shape3_thin_silo(&g, 0.5 * dM, walls, 5, &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    return 2;
  }
  for (int k = 0; k < 5; k++) sf_spheres_add_wall(w, &walls[k], 0.5);
  sf_rng *rng = sf_rng_create(1);
  for (int k = 0; k < n; k++) {
    const int layer = k / per_layer, c = k % per_layer, side = c / nx, col = c % nx;
    const double x[3] = {
        (col + 0.5 + 0.25 * (layer & 1)) * pitch + sf_rng_uniform_range(rng, -0.05, 0.05) * d,
        (layer + 0.5) * pitch, side ? 0.75 * W : 0.25 * W};
    if (sf_spheres_add(w, x, sf_spheres_draw_radius(rng, d, dispersion), NULL, &err) != SF_OK) {
      fprintf(stderr, "%s\n", err.message);
      return 2;
    }
  }
  sf_rng_destroy(&rng);
  printf(
      "spheres_thin_box: %d spheres, L = %g mm, W = %g mm, d = %g mm, dt = %g s, cap %d, "
      "tolerance %g, column about %.0f mm\n",
      n, 1e3 * L, 1e3 * W, 1e3 * d, dt, cap, tol, 1e3 * (n / per_layer + 1) * pitch);
  sf_spheres_set_threads(w, 2);
  tally s0;
  memset(&s0, 0, sizeof s0);
  for (int done = 0; done < settle; done += 50) {
    const int k = settle - done < 50 ? settle - done : 50;
    if (run_steps(w, k, &s0)) return 3;
    fprintf(stderr, "settle: %d / %d steps, %.1f s, %.0f sweeps/step, KE %.3g J\n", done + k,
            settle, s0.wall, s0.sweeps / s0.steps, sf_spheres_kinetic_energy(w));
  }
  double wmin[2] = {INFINITY, INFINITY};
  tally t[2];
  memset(t, 0, sizeof t);
  for (int r = 0; r < repeat; r++)
    for (int q = 0; q < 2; q++) {
      sf_spheres_set_threads(w, q + 1);
      tally one;
      memset(&one, 0, sizeof one);
      if (run_steps(w, steps, &one)) return 3;
      printf("  repeat %d, %d thread(s): %.2f s wall, %.2f s CPU, %.0f sphere-steps/s\n", r, q + 1,
             one.wall, one.cpu, (double)n * steps / one.wall);
      wmin[q] = fmin(wmin[q], one.wall);
      t[q].wall += one.wall;
      t[q].cpu += one.cpu;
      t[q].sweeps += one.sweeps;
      t[q].residual += one.residual;
      t[q].contacts += one.contacts;
      t[q].updates += one.updates;
      t[q].steps += one.steps;
      t[q].capped += one.capped;
    }
  for (int q = 0; q < 2; q++) {
    const double rate = (double)n * t[q].steps / t[q].wall;
    const double rate_min = (double)n * steps / wmin[q],
                 rate_cpu = (double)n * t[q].steps / t[q].cpu;
    printf(
        "%d thread(s): %d steps in %.2f s wall (%.2f s CPU): %.0f sphere-steps/s (%.0f per core; "
        "best repeat %.0f per core), %.0f per CPU second; %.1f sweeps per step, residual %.3g, "
        "capped %d of %d, %.0f contacts per step, %.1f ns (wall) per contact update\n",
        q + 1, t[q].steps, t[q].wall, t[q].cpu, rate, rate / (q + 1), rate_min / (q + 1), rate_cpu,
        t[q].sweeps / t[q].steps, t[q].residual / t[q].steps, t[q].capped, t[q].steps,
        t[q].contacts / t[q].steps, 1e9 * t[q].wall / t[q].updates);
    const int th = q + 1;
    bench_csv_row(&csv, "thin_box", "wall", th, n, t[q].wall, "s");
    bench_csv_row(&csv, "thin_box", "cpu", th, n, t[q].cpu, "s");
    bench_csv_row(&csv, "thin_box", "sphere_steps_per_cpu_s", th, n, rate_cpu, "1/s");
    bench_csv_row(&csv, "thin_box", "steps", th, n, t[q].steps, "1");
    bench_csv_row(&csv, "thin_box", "sphere_steps_per_s_per_core", th, n, rate / th, "1/s");
    bench_csv_row(&csv, "thin_box", "sweeps_per_step", th, n, t[q].sweeps / t[q].steps, "1");
    bench_csv_row(&csv, "thin_box", "residual", th, n, t[q].residual / t[q].steps, "1");
    bench_csv_row(&csv, "thin_box", "capped_steps", th, n, t[q].capped, "1");
    bench_csv_row(&csv, "thin_box", "contacts_per_step", th, n, t[q].contacts / t[q].steps, "1");
    bench_csv_row(&csv, "thin_box", "ns_per_contact_update", th, n, 1e9 * t[q].wall / t[q].updates,
                  "ns");
  }
  sf_spheres_destroy(&w);
  bench_csv_close(&csv);
  return 0;
}
