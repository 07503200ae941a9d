/* stag_flow_vof.c — the VOF fraction of the staggered granular flow: the field lives in the
 * layout of vof.h (ghosted f, one face-velocity array per direction) on this rank's box of
 * cells, and the sweeps are vof.h's; this file only copies between that layout and the
 * staggered grid's fields. Sides: walls symmetric, the right wall (orifice) and an open top
 * outflow boundaries through which only light fluid enters (value 0), a periodic x periodic
 * (when one rank spans it); in 3D the walls z = 0, nz h symmetric. A side of the box that
 * another rank's box continues (or a periodic direction split over ranks) is SF_VOF_BC_HALO:
 * its two ghost layers come from PETSc's halo exchange of width 2 (sf_stag_cells_wide) before
 * every sweep (docs/vof.md, "Sweeps and halo exchanges"), so the boxes together reproduce the
 * undivided field's sweeps; the volumes through the boxes' common faces cancel in the sums
 * over the ranks. */
#include <math.h>
#include <stdlib.h>

#include "continuum/stag_flow_internal.h"

sf_status sf_stag_flow_vof_create(sf_stag_flow *F, sf_error *err) {
  const sf_stag *g = F->g;
  const sf_continuum_params *p = F->prm;
  sf_vof_def vd = g->dim == 3 ? sf_vof_default_def_3d(g->count[0], g->count[1], g->count[2], F->h)
                              : sf_vof_default_def(g->count[0], g->count[1], F->h);
  vd.threads = p->threads;
  if (g->periodic[0]) {
    vd.bc[SF_VOF_LEFT].kind = vd.bc[SF_VOF_RIGHT].kind = SF_VOF_BC_PERIODIC;
  } else if (p->setup == SF_SETUP_SILO) {
    vd.bc[SF_VOF_RIGHT] = (sf_vof_bc){SF_VOF_BC_OUTFLOW, 0.0};
  }
  if (p->setup == SF_SETUP_SILO || p->top_open)
    vd.bc[SF_VOF_TOP] = (sf_vof_bc){SF_VOF_BC_OUTFLOW, 0.0};
  F->vof_halo = false;
  for (int d = 0; d < g->dim; d++) {
    const bool split = g->count[d] < g->n[d];
    if (split && (g->periodic[d] || g->start[d] > 0)) vd.bc[2 * d].kind = SF_VOF_BC_HALO;
    if (split && (g->periodic[d] || g->start[d] + g->count[d] < g->n[d]))
      vd.bc[2 * d + 1].kind = SF_VOF_BC_HALO;
    F->vof_halo = F->vof_halo || split;
  }
  /* the domain's right wall (the orifice) is this box's when it ends there */
  F->vof_right = g->start[0] + g->count[0] == g->n[0];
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

/* Index of the owned cell e (global indices) in this box's ghosted VOF field. */
static size_t vof_cell(const sf_stag *g, const int e[3]) {
  const int i = e[0] - g->start[0], j = e[1] - g->start[1], k = e[2] - g->start[2];
  return g->dim == 3 ? sf_vof_index_3d(g->count[0], g->count[1], i, j, k)
                     : sf_vof_index(g->count[0], i, j);
}

void sf_stag_flow_vof_velocity(sf_stag_flow *F) {
  const sf_stag *g = F->g;
  const PetscScalar *ua = sf_stag_field_read(F->u);
  for (int d = 0; d < g->dim; d++) {
    int m[3] = {1, 1, 1}; /* faces of the box's VOF layout per direction */
    for (int a = 0; a < g->dim; a++) m[a] = g->count[a] + (a == d);
    sf_real *out = F->vof_vel[d];
    size_t q = 0;
    for (int k = 0; k < m[2]; k++)
      for (int j = 0; j < m[1]; j++)
        for (int i = 0; i < m[0]; i++) {
          int e[3] = {g->start[0] + i, g->start[1] + j, g->start[2] + k};
          /* the box's high face is owned or a ghost of the halo; a periodic direction that one
           * rank spans has its last face as a copy of its first */
          if (g->periodic[d] && e[d] == g->n[d] && g->count[d] == g->n[d]) e[d] = 0;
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
  if (F->vof_halo) sf_stag_cells_wide(F->f, F->vof_f, NULL);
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
  sf_status st = SF_OK;
  if (!F->vof_halo) {
    st = sf_vof_advect_nd(F->vof, F->vof_f, vel, dt, F->step, &fl, err);
  } else {
    /* the call sequence of vof.h with the halo exchange before every sweep and at the end */
    st = sf_vof_step_begin(F->vof, F->vof_f, vel, dt, F->step, err);
    st = sf_parallel_share_status(st, err); /* a CFL failure on any box stops every box */
    for (int s = 0; st == SF_OK && s <= F->g->dim; s++) {
      sf_stag_flow_vof_store(F);
      st = sf_stag_cells_wide(F->f, F->vof_f, err);
      sf_vof_fill_ghosts(F->vof, F->vof_f);
      if (s < F->g->dim) sf_vof_sweep(F->vof, F->vof_f, s);
    }
    if (st == SF_OK) sf_vof_step_end(F->vof, &fl);
  }
  if (st != SF_OK) return st;
  /* the right wall's faces: the orifice (the wall faces carry u = 0); sums over the boxes,
   * whose common faces cancel */
  double v[3] = {0.0, fl.outflow, fl.dilation};
  if (F->prm->setup == SF_SETUP_SILO && F->vof_right) {
    const size_t n = (size_t)F->g->count[1] * (size_t)(F->g->dim == 3 ? F->g->count[2] : 1);
    for (size_t q = 0; q < n; q++) v[0] += fl.right[q];
  }
  if (F->vof_halo) MPI_Allreduce(MPI_IN_PLACE, v, 3, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
  info->outflow = v[0];
  info->boundary = v[1];
  info->dilation = v[2];
  sf_kahan_add(&F->out, v[0]);
  sf_kahan_add(&F->boundary, v[1]);
  sf_kahan_add(&F->dilation, v[2]);
  sf_stag_flow_vof_store(F);
  return SF_OK;
}

double sf_stag_flow_vof_volume(const sf_stag_flow *F) {
  double v = sf_vof_volume(F->vof, F->vof_f);
  if (F->vof_halo) MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
  return v;
}

double sf_stag_flow_vof_max_dt(const sf_stag_flow *F) {
  const sf_real *const vel[3] = {F->vof_vel[0], F->vof_vel[1], F->vof_vel[2]};
  double dt = sf_vof_max_dt_nd(F->vof, vel);
  if (F->vof_halo) MPI_Allreduce(MPI_IN_PLACE, &dt, 1, MPI_DOUBLE, MPI_MIN, PETSC_COMM_WORLD);
  return dt;
}

void sf_stag_flow_vof_init(sf_stag_flow *F, double height) {
  /* the plane y = height in this box's own coordinates (its first row at y = start h) */
  const sf_real n[3] = {0.0, 1.0, 0.0};
  sf_vof_init_plane(F->vof, F->vof_f, n, height - F->g->start[1] * F->h);
}
