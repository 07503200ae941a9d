/* bench_sphere_silo.c — the start shared by the sphere silo benchmarks (bench_sphere_silo.h). */
#include "bench_sphere_silo.h"

#include <stdio.h>
#include <stdlib.h>

sf_sphere_silo *bench_sphere_silo_deposited(const sf_sphere_silo_params *p,
                                            sf_sphere_deposit_info *di) {
  sf_sphere_silo *s = NULL;
  sf_error err;
  if (sf_sphere_silo_create(p, &s, &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    exit(2);
  }
  if (sf_sphere_silo_deposit(s, di, &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    exit(3);
  }
  return s;
}
