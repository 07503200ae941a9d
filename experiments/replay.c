/* replay.c — a recorded contact problem solved again from the same state (replay.h). */
#include "replay.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_silo.h"
#include "run/packing_cache.h"

static void *replay_alloc(size_t n) {
  void *p = calloc(n ? n : 1, sizeof(double));
  if (!p) {
    fprintf(stderr, "replay: out of memory\n");
    exit(1);
  }
  return p;
}

replay replay_open(const char *path) {
  replay r = {0};
  sf_error err;
  if (sf_contact_problem_read(path, &r.f, &err) != SF_OK) {
    fprintf(stderr, "replay: %s\n", err.message);
    exit(1);
  }
  r.p = sf_contact_problem_file_problem(r.f);
  r.nb = r.p->nbodies;
  r.nc = r.p->ncontacts;
  const size_t nb = (size_t)r.nb, nc = (size_t)r.nc;
  r.v0 = replay_alloc(3 * nb);
  r.rn0 = replay_alloc(nc);
  r.rt0 = replay_alloc(nc);
  memcpy(r.v0, r.p->vx, nb * sizeof(double));
  memcpy(r.v0 + nb, r.p->vy, nb * sizeof(double));
  memcpy(r.v0 + 2 * nb, r.p->w, nb * sizeof(double));
  memcpy(r.rn0, r.p->rn, nc * sizeof(double));
  memcpy(r.rt0, r.p->rt, nc * sizeof(double));
  return r;
}

static void free_velocities(replay *r) {
  const size_t nb = (size_t)r->nb;
  memcpy(r->p->vx, r->v0, nb * sizeof(double));
  memcpy(r->p->vy, r->v0 + nb, nb * sizeof(double));
  memcpy(r->p->w, r->v0 + 2 * nb, nb * sizeof(double));
}

void replay_set(replay *r, const double *rn, const double *rt) {
  const size_t nc = (size_t)r->nc;
  free_velocities(r);
  memcpy(r->p->rn, rn ? rn : r->rn0, nc * sizeof(double));
  memcpy(r->p->rt, rt ? rt : r->rt0, nc * sizeof(double));
}

sf_contact_residual replay_residual(replay *r) {
  free_velocities(r);
  for (int k = 0; k < r->nc; k++)
    if (r->p->rn[k] != 0.0 || r->p->rt[k] != 0.0)
      sf_contact_apply_impulse(r->p, k, r->p->rn[k], r->p->rt[k]);
  sf_contact_residual res;
  sf_contact_problem_residual(r->p, SF_LOCAL_COULOMB, 1, &res);
  return res;
}

void replay_close(replay *r) {
  free(r->v0);
  free(r->rn0);
  free(r->rt0);
  sf_contact_problem_file_destroy(&r->f);
}

sf_silo *replay_case_silo(const char *case_name, sf_case *c) {
  sf_error err;
  if (sf_case_load(c, case_name, &err) != SF_OK) {
    fprintf(stderr, "replay: %s\n", err.message);
    exit(1);
  }
  sf_silo_params p = sf_silo_params_from_case(c);
  p.threads = 1;
  char cache[4096];
  const char *cache_dir = sf_packing_cache_dir(cache, sizeof cache, &err) == SF_OK ? cache : NULL;
  return bench_open_silo(&p, cache_dir);
}
