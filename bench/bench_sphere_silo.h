/* bench_sphere_silo.h — the start shared by the sphere silo benchmarks (not part of the
 * library): a silo created and deposited, or the program ended with the project's exit status. */
#ifndef SILOFLOW_BENCH_SPHERE_SILO_H
#define SILOFLOW_BENCH_SPHERE_SILO_H

#include "siloflow/sphere_silo.h"

/* The silo of p, deposited (sf_sphere_silo_deposit, its report in *di). On failure prints the
 * message and exits: 2 for parameters the silo refuses, 3 for a failed step. */
sf_sphere_silo *bench_sphere_silo_deposited(const sf_sphere_silo_params *p,
                                            sf_sphere_deposit_info *di);

#endif
