/* bench_silo.c — the silo set-up the discrete benchmarks share (bench_silo.h). */
#include "bench_silo.h"

#include <stdio.h>
#include <stdlib.h>

#include "run/packing_cache.h"

static void die(const sf_error *err) {
  fprintf(stderr, "%s\n", err->message);
  exit(1);
}

sf_silo_params bench_reference_params(int particles) {
  sf_case c;
  sf_error err;
  if (sf_case_load(&c, "discrete-2d", &err) != SF_OK) die(&err);
  sf_silo_params p = sf_silo_params_from_case(&c);
  p.threads = 1;
  p.particles = particles;
  return p;
}

sf_silo *bench_open_silo(const sf_silo_params *p, const char *cache_dir) {
  sf_logger log;
  sf_logger_init(&log, false);
  sf_error err;
  sf_silo *s = NULL;
  sf_deposit_info di;
  if (sf_silo_create(p, &s, &err) != SF_OK ||
      sf_silo_deposit(s, cache_dir, &log, &di, &err) != SF_OK)
    die(&err);
  sf_silo_open(s);
  return s;
}

void bench_step(sf_silo *s, sf_silo_step_info *info) {
  sf_error err;
  if (sf_silo_step(s, info, &err) != SF_OK) die(&err);
}

sf_silo *bench_reference_after(int steps, double dt, sf_silo_params *params) {
  sf_error err;
  *params = bench_reference_params(10000);
  if (dt > 0) params->dt = dt;
  char cache[4096];
  const char *cache_dir = sf_packing_cache_dir(cache, sizeof cache, &err) == SF_OK ? cache : NULL;
  sf_silo *s = bench_open_silo(params, cache_dir);
  sf_silo_step_info info;
  for (int k = 0; k < steps; k++) bench_step(s, &info);
  return s;
}
