/* vof_run.h — the VOF tests' stepping loop: advances a field and checks, every step, the volume
 * budget V_after = V_before - outflow + dilation and the range of f. */
#ifndef SILOFLOW_TESTS_VOF_RUN_H
#define SILOFLOW_TESTS_VOF_RUN_H

#include "siloflow/vof.h"

/* A context for def with every side of the given kind; aborts on failure. */
sf_vof *vof_make(sf_vof_def def, sf_vof_bc_kind kind);
/* A zeroed ghosted field for v; aborts when out of memory. */
sf_real *vof_new_field(const sf_vof *v);

/* Sets the face velocities vel[d] (d < dim) at time t (the middle of a step). */
typedef void (*vof_field_fn)(const sf_vof *v, double t, sf_real *const vel[], void *user);

typedef struct vof_run_stats {
  double volume0, volume1;
  double max_budget_error; /* max over steps |V_after - (V_before - outflow + dilation)| */
  double total_outflow, total_dilation;
  double f_min, f_max; /* over all steps */
  sf_status status;
} vof_run_stats;

/* Advances f by nsteps steps of dt, from t = 0, with the velocity of `field` (sampled at the
 * middle of each step) or the fixed vel when field is NULL. Stops at the first failing step
 * (its status in .status, its message on stderr). */
vof_run_stats vof_run_checked(sf_vof *v, sf_real *f, sf_real *const vel[], vof_field_fn field,
                              void *user, double dt, long nsteps);

/* Observed order of convergence between two errors at resolutions differing by `ratio`. */
double vof_order(double e_coarse, double e_fine, double ratio);

#endif
