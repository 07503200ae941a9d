/* stag_internal.h — what the staggered grid's files share: the grid and field structures over
 * PETSc's DMStag, the flat index of a point in a local (ghosted) vector, the boundary kind of a
 * face, and PETSc error handling. Dimension-generic: indices are int[3] (k = 0 in 2D). */
#ifndef SF_GRID_STAG_INTERNAL_H
#define SF_GRID_STAG_INTERNAL_H

#include <petscdmstag.h>
#include <petscksp.h>

#include "siloflow/stag.h"

struct sf_stag {
  int dim;
  int n[3]; /* cells per direction (1 in unused directions) */
  double lo[3], h[3];
  bool periodic[3];
  bool slip[3][2];
  sf_stag_open_fn is_open;
  void *open_ctx;
  DM cell_dm;    /* one dof per element */
  DM face_dm;    /* one dof per face */
  int start[3];  /* first owned element */
  int count[3];  /* owned elements */
  int extra[3];  /* 1 on the rank owning the high boundary faces of a non-periodic direction */
  int gstart[3]; /* ghosted region of the local vectors (same for both DMs) */
  int gcount[3];
  int face_slot[3];        /* slot of the low face normal to d in an element of face_dm */
  int face_epe;            /* entries per element of face_dm */
  unsigned char *bc[3][2]; /* per boundary face: SF_FACE_WALL or SF_FACE_OPEN, [d][side][t] */
  int bc_stride[3][2];     /* t = a + stride * b over the two other directions a < b */
  int ranks;               /* of the communicator */
  /* Two ghost layers of cell fields (the VOF's sweeps read them): a cell DM of stencil width 2
   * with the decomposition of cell_dm (so the two have the same global vectors), made when the
   * grid has more than one rank; NULL otherwise. */
  DM wide_dm;
  Vec wide_global, wide_local;
  int wgstart[3], wgcount[3]; /* its ghosted region */
  int *boxes;                 /* per rank r: start[3] at 6 r, count[3] at 6 r + 3 (owned cells) */
};

struct sf_stag_field {
  sf_stag *g;
  sf_stag_location loc;
  Vec global;
  Vec local; /* scratch for ghosted reads */
};

enum { SF_FACE_INTERIOR = 0, SF_FACE_WALL = 1, SF_FACE_OPEN = 2 };

/* Local (ghosted) index of the point at element e = (i, j, k) and slot. */
static inline PetscInt sf_stag_lidx(const sf_stag *g, const int e[3], int epe, int slot) {
  return ((PetscInt)(e[2] - g->gstart[2]) * g->gcount[1] + (e[1] - g->gstart[1])) * g->gcount[0] *
             epe +
         (PetscInt)(e[0] - g->gstart[0]) * epe + slot;
}
static inline PetscInt sf_stag_cell_lidx(const sf_stag *g, const int e[3]) {
  return sf_stag_lidx(g, e, 1, 0);
}
static inline PetscInt sf_stag_face_lidx(const sf_stag *g, int d, const int e[3]) {
  return sf_stag_lidx(g, e, g->face_epe, g->face_slot[d]);
}

/* Kind of the face normal to d at the low side of element e: interior, wall or open. */
int sf_stag_face_kind(const sf_stag *g, int d, const int e[3]);
/* Whether element e is a cell (inside the box) and, for faces normal to d, whether the low
 * face of e exists (e[d] may equal n[d] for the high boundary face). */
static inline bool sf_stag_is_face(const sf_stag *g, int d, const int e[3]) {
  for (int a = 0; a < g->dim; a++) {
    const int top = (a == d && !g->periodic[a]) ? g->n[a] : g->n[a] - 1;
    if (e[a] < 0 || e[a] > top) return false;
  }
  return true;
}
/* Loops: for every owned element (with the extra high faces when faces is true). */
#define SF_STAG_FOR_OWNED(g, e, with_extra)                                       \
  for (int e[3] = {(g)->start[0], (g)->start[1], (g)->start[2]};                  \
       e[2] < (g)->start[2] + (g)->count[2] + ((with_extra) ? (g)->extra[2] : 0); \
       sf_stag_next(g, e, with_extra))
/* Advances e to the next owned element (i fastest); e[2] passes the end when done. */
static inline void sf_stag_next(const sf_stag *g, int e[3], bool with_extra) {
  for (int a = 0; a < 3; a++) {
    e[a]++;
    if (a == 2 || e[a] < g->start[a] + g->count[a] + (with_extra ? g->extra[a] : 0)) return;
    e[a] = g->start[a];
  }
}
/* Centre of the cell e (dir < 0) or of its low face normal to dir. */
void sf_stag_point(const sf_stag *g, int dir, const int e[3], double x[3]);

/* Ghosted copy of f (DMGlobalToLocal into its scratch vector), read-only until read_end. */
const PetscScalar *sf_stag_field_read(const sf_stag_field *f);
void sf_stag_field_read_end(const sf_stag_field *f, const PetscScalar **a);
/* Writable ghosted array of f; write_end copies its owned points to the global vector. */
PetscScalar *sf_stag_field_write(sf_stag_field *f);
void sf_stag_field_write_end(sf_stag_field *f, PetscScalar **a);

/* The cell field f with two ghost layers: out is this rank's box of cells with two layers on
 * every side of the directions a < dim ((count[a] + 4) per direction, i fastest: the layout of
 * vof.h's ghosted fields), filled by PETSc's halo exchange (DMGlobalToLocal on wide_dm) from
 * the owned cells, the neighbours' and, in a periodic direction, the wrapped ones; positions
 * beyond a non-periodic boundary are left as they are. With one rank only the owned cells and
 * a periodic direction's wrap are copied. Collective. */
sf_status sf_stag_cells_wide(const sf_stag_field *f, double *out, sf_error *err);

/* Turns a PETSc error code into SF_ERR_NUMERIC with the call's name. */
sf_status sf_stag_petsc_fail(sf_error *err, PetscErrorCode ierr, const char *what);
#define SF_PETSC(err, call)                                          \
  do {                                                               \
    PetscErrorCode sf_ierr_ = (call);                                \
    if (sf_ierr_) return sf_stag_petsc_fail((err), sf_ierr_, #call); \
  } while (0)

/* An AIJ matrix on dm's points with room for per_row entries a row and only the entries set
 * (DMCreateMatrix would store the whole box stencil, explicit zeros included, which more than
 * doubles the work of a 3D viscous solve and misleads BoomerAMG). */
sf_status sf_stag_matrix_create(DM dm, int per_row, Mat *out, sf_error *err);
/* Levels of geometric multigrid the decomposition allows: 1 + the halvings of every rank's
 * owned cells in every direction that leave at least 2, at most 6 (the same on every rank). */
int sf_stag_mg_levels(const sf_stag *g);
/* A KSP with the given prefix, operator A, tolerances of def and options from the database;
 * dm is attached (inactive) for PCMG's hierarchy. Preconditioner: with geometric and at least 3
 * levels, PCMG on dm's coarsenings with Galerkin coarse operators (DMStag interpolates face
 * fields only, not cell fields, in PETSc 3.18); else hypre's BoomerAMG. */
sf_status sf_stag_ksp_create(sf_stag *g, DM dm, Mat A, const char *prefix, KSPType type,
                             bool geometric, const sf_stag_solver_def *def, KSP *out,
                             sf_error *err);
/* Runs ksp on b -> x and fills info; SF_ERR_NOT_CONVERGED names what. */
sf_status sf_stag_ksp_solve(KSP ksp, Vec b, Vec x, const char *what, sf_stag_solve_info *info,
                            sf_error *err);
/* Mean of a cell field at element e's centre, over the cells of the box that touch the point at
 * integer index in directions a and b and half index in the third (vertex in 2D, edge in 3D):
 * the 2 or 4 cells around it. arr is the field's local array. */
double sf_stag_edge_mean(const sf_stag *g, const PetscScalar *arr, int a, int b, const int e[3]);

#endif
