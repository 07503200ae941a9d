/* stag_flow_vof.c — the VOF fraction of the staggered granular flow: the field lives in the
 * layout of vof.h (ghosted f, one face-velocity array per direction) and the sweeps are vof.h's;
 * this file only copies between that layout and the staggered grid's fields (one rank). Sides:
 * walls symmetric, the right wall (orifice) and an open top outflow boundaries through which
 * only light fluid enters (value 0), a periodic x periodic; in 3D the walls z = 0, nz h
 * symmetric. */
#include <stdlib.h>

#include "continuum/stag_flow_internal.h"

sf_status sf_stag_flow_vof_create(sf_stag_flow *F, sf_error *err) {
  const sf_stag *g = F->g;
  const sf_continuum_params *p = F->prm;
  sf_vof_def vd = g->dim == 3 ? sf_vof_default_def_3d(g->n[0], g->n[1], g->n[2], F->h)
                              : sf_vof_default_def(g->n[0], g->n[1], F->h);
  vd.threads = p->threads;
  if (g->periodic[0]) {
    vd.bc[SF_VOF_LEFT].kind = vd.bc[SF_VOF_RIGHT].kind = SF_VOF_BC_PERIODIC;
  } else if (p->setup == SF_SETUP_SILO) {
    vd.bc[SF_VOF_RIGHT] = (sf_vof_bc){SF_VOF_BC_OUTFLOW, 0.0};
  }
  if (p->setup == SF_SETUP_SILO || p->top_open)
    vd.bc[SF_VOF_TOP] = (sf_vof_bc){SF_VOF_BC_OUTFLOW, 0.0};
  sf_status st = sf_vof_create(&vd, NULL, &F->vof, err);
  if (st != SF_OK) return st;
  F->vof_f = calloc(sf_vof_field_size(F->vof), sizeof *F->vof_f);
  if (!F->vof_f) return sf_error_set(err, SF_ERR_NOMEM, "stag flow: VOF field");
  for (int d = 0; d < g->dim; d++) {
    F->vof_vel[d] = calloc(sf_vof_face_count(F->vof, d), sizeof *F->vof_vel[d]);
    if (!F->vof_vel[d]) return sf_error_set(err, SF_ERR_NOMEM, "stag flow: VOF velocities");
  }
  return SF_OK;
}

void sf_stag_flow_vof_destroy(sf_stag_flow *F) {
  sf_vof_destroy(&F->vof);
  free(F->vof_f);
  for (int d = 0; d < 3; d++) free(F->vof_vel[d]);
}

/* Index of cell e in the ghosted VOF field. */
static size_t vof_cell(const sf_stag *g, const int e[3]) {
  return g->dim == 3 ? sf_vof_index_3d(g->n[0], g->n[1], e[0], e[1], e[2])
                     : sf_vof_index(g->n[0], e[0], e[1]);
}

void sf_stag_flow_vof_velocity(sf_stag_flow *F) {
  const sf_stag *g = F->g;
  const PetscScalar *ua = sf_stag_field_read(F->u);
  for (int d = 0; d < g->dim; d++) {
    int m[3] = {1, 1, 1}; /* faces of the VOF layout per direction */
    for (int a = 0; a < g->dim; a++) m[a] = g->n[a] + (a == d);
    sf_real *out = F->vof_vel[d];
    size_t q = 0;
    for (int k = 0; k < m[2]; k++)
      for (int j = 0; j < m[1]; j++)
        for (int i = 0; i < m[0]; i++) {
          int e[3] = {i, j, k};
          if (g->periodic[d] && e[d] == g->n[d]) e[d] = 0;
          out[q++] = ua[sf_stag_face_lidx(g, d, e)];
        }
  }
  sf_stag_field_read_end(F->u, &ua);
}

void sf_stag_flow_vof_load(sf_stag_flow *F) {
  const sf_stag *g = F->g;
  const PetscScalar *fa = sf_stag_field_read(F->f);
  SF_STAG_FOR_OWNED(g, e, false) F->vof_f[vof_cell(g, e)] = fa[sf_stag_cell_lidx(g, e)];
  sf_stag_field_read_end(F->f, &fa);
  sf_vof_fill_ghosts(F->vof, F->vof_f);
}

void sf_stag_flow_vof_store(sf_stag_flow *F) {
  const sf_stag *g = F->g;
  PetscScalar *fa = sf_stag_field_write(F->f);
  SF_STAG_FOR_OWNED(g, e, false) fa[sf_stag_cell_lidx(g, e)] = F->vof_f[vof_cell(g, e)];
  sf_stag_field_write_end(F->f, &fa);
}

sf_status sf_stag_flow_vof_advect(sf_stag_flow *F, double dt, sf_stag_flow_info *info,
                                  sf_error *err) {
  sf_vof_fluxes fl;
  const sf_real *const vel[3] = {F->vof_vel[0], F->vof_vel[1], F->vof_vel[2]};
  const sf_status st = sf_vof_advect_nd(F->vof, F->vof_f, vel, dt, F->step, &fl, err);
  if (st != SF_OK) return st;
  double out = 0.0; /* the right wall's faces: the orifice (the wall faces carry u = 0) */
  if (F->prm->setup == SF_SETUP_SILO) {
    const size_t n = (size_t)F->g->n[1] * (size_t)(F->g->dim == 3 ? F->g->n[2] : 1);
    for (size_t q = 0; q < n; q++) out += fl.right[q];
  }
  info->outflow = out;
  info->boundary = fl.outflow;
  info->dilation = fl.dilation;
  sf_kahan_add(&F->out, out);
  sf_kahan_add(&F->boundary, fl.outflow);
  sf_kahan_add(&F->dilation, fl.dilation);
  sf_stag_flow_vof_store(F);
  return SF_OK;
}
