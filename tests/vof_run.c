/* vof_run.c — the VOF tests' stepping loop with the per-step budget and range checks. */
#include "vof_run.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

sf_vof *vof_make(sf_vof_def def, sf_vof_bc_kind kind) {
  for (int s = 0; s < SF_VOF_SIDES; s++) def.bc[s].kind = kind;
  sf_vof *v = NULL;
  sf_error err;
  if (sf_vof_create(&def, NULL, &v, &err) != SF_OK) {
    fprintf(stderr, "sf_vof_create: %s\n", err.message);
    abort();
  }
  return v;
}

sf_real *vof_new_field(const sf_vof *v) {
  sf_real *f = calloc(sf_vof_field_size(v), sizeof *f);
  if (f == NULL) abort();
  return f;
}

vof_run_stats vof_run_checked(sf_vof *v, sf_real *f, sf_real *const vel[], vof_field_fn field,
                              void *user, double dt, long nsteps) {
  vof_run_stats st = {0};
  st.volume0 = sf_vof_volume(v, f);
  sf_vof_range(v, f, &st.f_min, &st.f_max);
  const sf_real *const cv[SF_VOF_MAX_DIM] = {vel[0], vel[1], sf_vof_dim(v) == 3 ? vel[2] : NULL};
  double vol = st.volume0;
  for (long n = 0; n < nsteps; n++) {
    if (field) field(v, (n + 0.5) * dt, vel, user);
    sf_vof_fluxes fx;
    sf_error err;
    st.status = sf_vof_advect_nd(v, f, cv, dt, n, &fx, &err);
    if (st.status != SF_OK) {
      fprintf(stderr, "sf_vof_advect: %s\n", err.message);
      return st;
    }
    double after = sf_vof_volume(v, f);
    st.max_budget_error = fmax(st.max_budget_error, fabs(after - (vol - fx.outflow + fx.dilation)));
    st.total_outflow += fx.outflow;
    st.total_dilation += fx.dilation;
    vol = after;
    double lo, hi;
    sf_vof_range(v, f, &lo, &hi);
    st.f_min = fmin(st.f_min, lo);
    st.f_max = fmax(st.f_max, hi);
  }
  st.volume1 = vol;
  return st;
}

double vof_order(double e_coarse, double e_fine, double ratio) {
  return log(e_coarse / e_fine) / log(ratio);
}
