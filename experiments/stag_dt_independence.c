/* stag_dt_independence.c — the time-step independence of the discharge of the staggered
 * granular flow (stag_flow.h; docs/studies/2026-12-22-staggered-dt-independence.md).
 *
 * Runs the silo of the case continuum-2d (its geometry, material and t_end; the grid of `cells`
 * across L) with the staggered flow at each CFL number given, and prints the flow rate
 * Q_hb = Q / (rho phi sqrt(g) D^1.5) over the steady window of docs/analysis.md (steady.h) and
 * over the fixed window [t_a, t_end] common to all runs, with the steps and the wall time.
 *
 *   stag_dt_independence [cells [t_end [t_a [cfl ...]]]]     (defaults: 64, the case's, 4, 0.5 0.25
 * 0.1)
 *
 * Times are dimensionless (sqrt(L/g)). One process, one rank. */
#define _POSIX_C_SOURCE 200809L /* clock_gettime */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "siloflow/case.h"
#include "siloflow/geometry.h"
#include "siloflow/stag_flow.h"
#include "siloflow/steady.h"

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void die(const sf_error *err) {
  fprintf(stderr, "stag_dt_independence: %s\n", err->message);
  exit(1);
}

/* The cumulative outflow at t_a by linear interpolation of the samples. */
static double at(const double *t, const double *v, size_t n, double ta) {
  for (size_t q = 1; q < n; q++)
    if (t[q] >= ta) return v[q - 1] + (v[q] - v[q - 1]) * (ta - t[q - 1]) / (t[q] - t[q - 1]);
  return v[n - 1];
}

static void run(const sf_continuum_params *base, double cfl, double t_end, double t_a) {
  sf_stag_flow_def def = sf_stag_flow_default_def(base);
  def.prm.cfl = cfl;
  sf_error err = {0};
  sf_stag_flow *F = NULL;
  const double w0 = now();
  if (sf_stag_flow_create(&def, &F, &err) != SF_OK) die(&err);
  sf_stag_flow_set_stop_time(F, t_end);
  size_t cap = 1024, n = 0;
  double *t = malloc(cap * sizeof *t), *out = malloc(cap * sizeof *out);
  long steps = 0, direct = 0, vit = 0, pit = 0;
  t[n] = 0.0;
  out[n++] = 0.0;
  while (sf_stag_flow_time(F) < t_end) {
    sf_stag_flow_info info;
    if (sf_stag_flow_step(F, &info, &err) != SF_OK) die(&err);
    steps++;
    direct += info.viscous.direct;
    vit += info.viscous.iterations;
    pit += info.projection.iterations;
    if (n == cap) {
      cap *= 2;
      t = realloc(t, cap * sizeof *t);
      out = realloc(out, cap * sizeof *out);
    }
    t[n] = info.t;
    out[n++] = sf_stag_flow_volume_out(F);
  }
  const double wall = now() - w0;
  const double unit = sf_flow_unit_hb(1.0, 1.0, 1.0, base->silo.orifice.D);
  sf_steady_options so = sf_steady_default_options();
  sf_steady_result sr;
  if (sf_steady_window(t, out, n, &so, &sr, &err) != SF_OK) die(&err);
  const double fixed = (out[n - 1] - at(t, out, n, t_a)) / (t_end - t_a) / unit;
  const double cells = (double)sf_stag_count(sf_stag_flow_grid(F), SF_STAG_CELL);
  printf("cfl %.3f  steps %6ld  Q_hb(steady window) ", cfl, steps);
  if (sr.found)
    printf("%.5f +- %.5f [%.2f, %.2f]", sr.rate / unit, sr.rate_stderr / unit, sr.t_start,
           sr.t_end);
  else
    printf("none (%s)", sr.reason);
  printf(
      "  Q_hb[%.1f, %.1f] %.5f  wall %.1f s  %.3g cells x steps / s  viscous it/step %.1f "
      "(LU %ld)  pressure it/step %.1f  volume balance %.1e\n",
      t_a, t_end, fixed, wall, cells * steps / wall, (double)vit / steps, direct,
      (double)pit / steps,
      (sf_stag_flow_volume(F) + sf_stag_flow_volume_out(F)) / (base->fill_height * base->L) - 1.0);
  fflush(stdout);
  free(t);
  free(out);
  sf_stag_flow_destroy(&F);
}

int main(int argc, char **argv) {
  sf_error err = {0};
  if (sf_parallel_init(NULL, &err) != SF_OK) die(&err);
  sf_case c;
  if (sf_case_load(&c, "continuum-2d", &err) != SF_OK) die(&err);
  if (argc > 1) c.numerics.cells = atoi(argv[1]);
  sf_continuum_params p;
  if (sf_continuum_params_from_case(&c, &p, &err) != SF_OK) die(&err);
  const double t_end =
      argc > 2 ? atof(argv[2]) : c.numerics.t_end / sqrt(c.geometry.L / c.geometry.g);
  const double t_a = argc > 3 ? atof(argv[3]) : 4.0;
  printf("continuum-2d geometry, %d cells across L, t_end %.3f, staggered flow (stag_flow.h)\n",
         p.nx, t_end);
  if (argc > 4)
    for (int k = 4; k < argc; k++) run(&p, atof(argv[k]), t_end, t_a);
  else
    for (int k = 0; k < 3; k++) run(&p, (double[]){0.5, 0.25, 0.1}[k], t_end, t_a);
  sf_parallel_finalize();
  return 0;
}
