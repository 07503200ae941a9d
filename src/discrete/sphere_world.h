/* sphere_world.h — the sphere world's state, shared by spheres.c (bodies, the time step) and
 * cell_list3d.c (contact detection). Internal to the discrete layer. */
#ifndef SF_DISCRETE_SPHERE_WORLD_H
#define SF_DISCRETE_SPHERE_WORLD_H

#include "siloflow/arena.h"
#include "siloflow/spheres.h"

typedef struct sphere_wall {
  sf_shape3 shape;
  double lo[3], hi[3]; /* bounds of its solid */
  double mu;
  bool active;
} sphere_wall;

/* Raw contacts of the detection (detection order). */
typedef struct sphere_raw {
  int *i, *j;
  sf_real *n;   /* 3 per contact, from j to i */
  sf_real *gap; /* m */
} sphere_raw;

struct sf_spheres {
  sf_spheres_params p;
  sf_arena *arena;
  double alert_min, alert_cap, g_norm, g_dt2; /* g_dt2 = 2 |g| dt */
  int threads;
  /* bodies */
  int n, cap;
  sf_real *x, *v, *w, *r, *m, *inv_m, *inv_I, *v0;
  /* walls */
  int nwalls;
  sphere_wall *walls;
  /* cell list (sized for the smallest cell) */
  long cells_cap;
  int *cell_start, *cell_of, *sorted;
  /* detection: raw contacts, and one buffer per thread */
  int ccap;
  sphere_raw raw;
  sphere_raw *tbuf;
  int *tcount;
  /* contacts of the step, sweep order */
  int nc, nphases, ngroups;
  int phase_start[3];
  int group_start[17];
  int *bin, *bin_count, *dest;
  double *key;
  int *ci, *cj;
  sf_real *frame, *gap, *bias, *cmu, *imp;
  sf_real *work, *body_work; /* the contact solver's scratch (contact3d.h) */
  double partial[16];
  /* warm-start list: last step's contacts indexed by first body */
  int nprev;
  int *pi, *pj, *prev_start, *prev_order;
  sf_real *prn, *prt; /* normal impulse; tangential impulse as a 3-vector */
  double t;
  int64_t step, capped;
};

/* Detection into w->raw: every pair (method) and, with `walls`, every sphere–wall pair whose
 * gap is below `alert`; with `predicted` only those that may close within the step. Returns the
 * number of contacts, or -1 above the capacity. Threaded over cells and spheres; the order of
 * the result does not depend on the thread count. */
int sf_spheres_detect(sf_spheres *w, sf_detect_method method, double alert, bool walls,
                      bool predicted);

#endif
