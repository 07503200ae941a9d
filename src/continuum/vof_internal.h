/* vof_internal.h — the VOF context shared by vof.c (context, ghosts, sweeps), vof_plic.c (cell
 * geometry and normals) and vof_field.c (volume, heights, initialisation). Not public. */
#ifndef SILOFLOW_VOF_INTERNAL_H
#define SILOFLOW_VOF_INTERNAL_H

#include "siloflow/vof.h"

/* Cells within this of 0 or 1 are treated as uniform (no line); their fluxes are a f, which
 * keeps the scheme exactly conservative whatever the threshold. */
#define SF_VOF_UNIFORM_EPS 1e-12

struct sf_vof {
  sf_vof_def def;
  int dim;                      /* 2 (nz = 1) or 3 */
  int n[SF_VOF_MAX_DIM];        /* cells per direction (n[2] = 1 in 2D) */
  ptrdiff_t fs[SF_VOF_MAX_DIM]; /* strides of the ghosted f per direction (fs[2] unused in 2D) */
  size_t f0;                    /* index of cell (0, 0, 0) in the ghosted f */
  size_t cells;                 /* nx ny nz */
  sf_real cell_volume;          /* h^dim */
  bool owns_memory;             /* true: one malloc block starting at `block` */
  void *block;
  unsigned char *c;              /* [cells] indicator frozen over the step */
  sf_real *flux[SF_VOF_MAX_DIM]; /* G on the faces normal to d, indexed like the velocity */
  sf_real *out[SF_VOF_SIDES];    /* boundary outflow of the last step per side and face */
  sf_real *line_dilation;        /* [largest number of lines] per-line sums of c (a_out - a_in) */
  int threads;                   /* resolved def.threads, >= 1 */
  /* The step in progress (sf_vof_step_begin .. sf_vof_step_end). */
  const sf_real *vel[SF_VOF_MAX_DIM];
  sf_real dt, dilation;
  long step_index;
  int sweeps_done; /* -1: no step begun */
};

/* Index of interior cell (i, j, k) in the ghosted f (k = 0 in 2D). */
static inline size_t sf_vof_cell(const sf_vof *v, int i, int j, int k) {
  return (size_t)((ptrdiff_t)v->f0 + i + j * v->fs[1] + k * v->fs[2]);
}

/* MYC normals of the cell at ghosted index k, |m|_1 = 1, pointing from high f to low f: 2D from
 * the 3x3 block (row length w), 3D from the 3x3x3 block (strides s). */
void sf_vof_mycs_2d(const sf_real *f, size_t k, size_t w, sf_real *nx_out, sf_real *ny_out);
void sf_vof_mycs_3d(const sf_real *f, size_t k, const ptrdiff_t s[3], sf_real m[3]);

/* Whether a cell of fraction f is treated as uniform (no interface). */
static inline bool sf_vof_uniform(sf_real f) {
  return f <= SF_VOF_UNIFORM_EPS || f >= 1.0 - SF_VOF_UNIFORM_EPS;
}

#endif
