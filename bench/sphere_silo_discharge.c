/* sphere_silo_discharge.c — a discharge of the thin rectangular silo of spheres (make bench;
 * not a test): N beads (d = 1.129 mm, dispersion 0.2, glass, mu = 0.4, mu_w = 0.5, dt = 0.2 ms,
 * theta = 1) deposited into a silo L x W x H (default 30 x 3.5 x 60 mm) closed at x = L, the
 * window [y0, y0 + D] (default 5 mm, 6 mm) opened, and `--time` seconds of discharge with the
 * spheres re-inserted on top. Prints the deposit (steps, column height, bulk packing fraction
 * phi_b in the central part of the column), Q_i over each window of `--window` seconds, the
 * mean Q_i after `--skip` seconds with the standard error of the window means, and the wall
 * time and sphere x steps per second of the discharge.
 * Options: --n N (default 1500), --L, --W, --H, --y0, --D (m), --seed S (default 1),
 * --time T (default 1 s), --window T (default 0.1 s), --skip T (default 0.2 s), --csv PATH
 * (the figures as rows of bench_csv.h). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_csv.h"
#include "bench_sphere_silo.h"
#include "siloflow/init.h"
#include "siloflow/sphere_silo.h"

static double wall_time(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* Sphere volume with centres in x in [2 d_M, L - 2 d_M], y in [h/4, 3h/4] over the box's. */
static double phi_b(sf_sphere_silo *s, double h) {
  const sf_sphere_silo_params *p = sf_sphere_silo_get_params(s);
  const double dM = 2.0 * sf_sphere_silo_rho(s), x0 = 2.0 * dM, x1 = p->geometry.L - 2.0 * dM;
  sf_spheres_bodies b = sf_spheres_get_bodies(sf_sphere_silo_world(s));
  double v = 0.0;
  for (int k = 0; k < b.n; k++) {
    const double *x = b.x + 3 * k;
    if (x[0] >= x0 && x[0] <= x1 && x[1] >= 0.25 * h && x[1] <= 0.75 * h)
      v += 4.0 / 3.0 * 3.14159265358979323846 * b.r[k] * b.r[k] * b.r[k];
  }
  return v / ((x1 - x0) * 0.5 * h * p->geometry.W);
}

int main(int argc, char **argv) {
  sf_sphere_silo_params p = sf_sphere_silo_default_params();
  p.geometry.L = 0.030;
  p.particles = 1500;
  double T = 1.0, window = 0.1, skip = 0.2;
  const char *csv_path = NULL;
  for (int a = 1; a + 1 < argc; a += 2) {
    const char *k = argv[a], *v = argv[a + 1];
    if (!strcmp(k, "--n"))
      p.particles = atoi(v);
    else if (!strcmp(k, "--L"))
      p.geometry.L = atof(v);
    else if (!strcmp(k, "--W"))
      p.geometry.W = atof(v);
    else if (!strcmp(k, "--H"))
      p.geometry.H = atof(v);
    else if (!strcmp(k, "--y0"))
      p.geometry.orifice.y0 = atof(v);
    else if (!strcmp(k, "--D"))
      p.geometry.orifice.D = atof(v);
    else if (!strcmp(k, "--seed"))
      p.seed = (uint64_t)atoll(v);
    else if (!strcmp(k, "--time"))
      T = atof(v);
    else if (!strcmp(k, "--window"))
      window = atof(v);
    else if (!strcmp(k, "--skip"))
      skip = atof(v);
    else if (!strcmp(k, "--csv"))
      csv_path = v;
    else {
      fprintf(stderr, "unknown option %s\n", k);
      return 2;
    }
  }
  sf_init();
  sf_error err;
  sf_sphere_deposit_info di;
  double t0 = wall_time();
  sf_sphere_silo *s = bench_sphere_silo_deposited(&p, &di);
  const double phi = phi_b(s, di.column_height);
  printf("silo L = %g mm, W = %g mm, H = %g mm, window y0 = %g mm, D = %g mm; N = %d, seed %llu\n",
         1e3 * p.geometry.L, 1e3 * p.geometry.W, 1e3 * p.geometry.H, 1e3 * p.geometry.orifice.y0,
         1e3 * p.geometry.orifice.D, p.particles, (unsigned long long)p.seed);
  printf("deposit: %d steps (%s), column %.2f mm, phi_b %.3f, %.1f s wall\n", di.steps,
         di.settled ? "settled" : "cap", 1e3 * di.column_height, phi, wall_time() - t0);
  sf_sphere_silo_open(s);
  const sf_sphere_silo_counters *c = sf_sphere_silo_get_counters(s);
  const int per_window = (int)lround(window / p.dt), windows = (int)lround(T / window);
  double sum = 0.0, sum2 = 0.0;
  int used = 0;
  t0 = wall_time();
  for (int w = 0; w < windows; w++) {
    const double m1 = c->mass_out, t1 = sf_spheres_time(sf_sphere_silo_world(s));
    sf_sphere_silo_step_info si;
    for (int k = 0; k < per_window; k++)
      if (sf_sphere_silo_step(s, &si, &err) != SF_OK) {
        fprintf(stderr, "%s\n", err.message);
        return 3;
      }
    const double t2 = sf_spheres_time(sf_sphere_silo_world(s));
    const double q = sf_sphere_silo_flow_rate(m1, t1, c->mass_out, t2);
    printf("t = %.2f - %.2f s: Q_i = %.4f g/s\n", t1 - c->t_open, t2 - c->t_open, 1e3 * q);
    if (t1 - c->t_open >= skip - 1e-9) {
      sum += q;
      sum2 += q * q;
      used++;
    }
  }
  const double wall = wall_time() - t0;
  const double mean = used > 0 ? sum / used : NAN;
  const double se = used > 1 ? sqrt((sum2 / used - mean * mean) / (used - 1)) : NAN;
  printf(
      "Q_i = %.4f +- %.4f g/s (mean of %d windows after %.2f s, standard error); %lld spheres "
      "out\n",
      1e3 * mean, 1e3 * se, used, skip, (long long)c->spheres_out);
  printf("discharge: %d steps, %.1f s wall, %.0f sphere-steps/s\n", per_window * windows, wall,
         (double)p.particles * per_window * windows / wall);
  bench_csv csv = bench_csv_open(csv_path, "sphere_silo_discharge");
  bench_csv_row(&csv, "deposit", "steps", 1, p.particles, di.steps, "1");
  bench_csv_row(&csv, "deposit", "phi_b", 1, p.particles, phi, "1");
  bench_csv_row(&csv, "discharge", "Q", 1, p.particles, mean, "kg/s");
  bench_csv_row(&csv, "discharge", "Q_stderr", 1, p.particles, se, "kg/s");
  bench_csv_row(&csv, "discharge", "wall", 1, p.particles, wall, "s");
  bench_csv_row(&csv, "discharge", "sphere_steps_per_s", 1, p.particles,
                (double)p.particles * per_window * windows / wall, "1/s");
  bench_csv_close(&csv);
  sf_sphere_silo_destroy(&s);
  return 0;
}
