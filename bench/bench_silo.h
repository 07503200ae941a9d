/* bench_silo.h — the silo set-up the discrete benchmarks share (not part of the library).
 *
 * Every function prints the error and exits with status 1 on failure: a benchmark has no
 * caller to hand an error to. */
#ifndef SILOFLOW_BENCH_SILO_H
#define SILOFLOW_BENCH_SILO_H

#include "siloflow/silo_discrete.h"

/* The built-in case discrete-2d as `siloflow run discrete-2d` reads it (same packing cache
 * key), with `particles` disks and one thread. */
sf_silo_params bench_reference_params(int particles);

/* Creates the silo of `p`, deposits it (from the packing cache when `cache_dir` is set and
 * holds it) and opens the outlet. */
sf_silo *bench_open_silo(const sf_silo_params *p, const char *cache_dir);

/* The reference silo (discrete-2d, 10000 disks, one thread; time step dt, or the case's when
 * dt is 0; packing from the default cache when it holds it), opened and advanced `steps`
 * steps; its parameters in *params. */
sf_silo *bench_reference_after(int steps, double dt, sf_silo_params *params);

/* One step; the step's statistics in *info. */
void bench_step(sf_silo *s, sf_silo_step_info *info);

#endif
