/* multigrid.h — one generic geometric multigrid driver for cell-centred elliptic problems on a
 * uniform grid, used by the pressure Poisson and the implicit viscous solves.
 *
 * Grid: nx x ny square cells of side h on [0, nx h] x [0, ny h]; every level array is a set
 * of ncomp planes, each with SF_MG_GHOSTS = 2 ghost layers, cell (i, j) of component c at
 * x[c plane + sf_mg_index(stride, i, j)], stride = nx + 4 (the layout of vof.h and
 * continuum.h). Coarse levels halve nx and ny while both are even and the level has more than
 * max_coarse_unknowns unknowns; the coarsest level is solved exactly (dense LU with partial
 * pivoting; a null pivot, as in a pure-Neumann Poisson problem, pins that unknown).
 *
 * The problem is given by two callbacks per level (sf_mg_operator): the residual r = b - A x
 * and one smoothing sweep. Coefficients on coarse levels are the caller's business (helpers
 * below restrict cell and face fields by averaging, as Basilisk does). Boundary conditions are
 * homogeneous (the caller moves inhomogeneous values into b) and described per boundary face
 * and component on the finest level; coarse faces are Dirichlet when one of their two fine
 * faces is. The x direction may be periodic.
 *
 * The cycle is a V-cycle in correction form (pre-smoothing, residual, restriction by
 * averaging of the 4 children, coarse correction from zero, bilinear prolongation,
 * post-smoothing in the reverse order). With krylov (default) the V-cycle is the right
 * preconditioner of BiCGStab (van der Vorst 1992): robust for coefficient contrasts of
 * 1e6–1e7, where plain V-cycles with averaged coefficients slow down (docs/continuum.md).
 * Norms are maximum norms over interior cells; inner products are summed row by row in a fixed
 * order, so results do not depend on the number of OpenMP threads. Nothing allocates after
 * sf_mg_create. */
#ifndef SILOFLOW_MULTIGRID_H
#define SILOFLOW_MULTIGRID_H

#include <stdbool.h>
#include <stddef.h>

#include "siloflow/arena.h"
#include "siloflow/status.h"
#include "siloflow/types.h"

#define SF_MG_GHOSTS 2
#define SF_MG_MAX_COMPONENTS 2
#define SF_MG_MAX_LEVELS 16

/* Homogeneous boundary condition of one component on one boundary face. */
typedef enum {
  SF_BC_DIRICHLET = 0, /* value 0 on the face (ghost = -interior) */
  SF_BC_NEUMANN = 1    /* zero normal gradient (ghost = interior) */
} sf_bc_kind;

typedef enum { SF_SIDE_LEFT, SF_SIDE_RIGHT, SF_SIDE_BOTTOM, SF_SIDE_TOP, SF_SIDE_COUNT } sf_side;

/* Index of cell (i, j) in a plane of row length stride = nx + 4. */
static inline size_t sf_mg_index(int stride, int i, int j) {
  return (size_t)(j + SF_MG_GHOSTS) * (size_t)stride + (size_t)(i + SF_MG_GHOSTS);
}

/* One level of the hierarchy (level 0 is the finest). */
typedef struct sf_mg_level {
  int nx, ny;      /* cells */
  int stride;      /* nx + 4 */
  size_t plane;    /* values per component plane: stride (ny + 4) */
  sf_real h;       /* cell side, length unit */
  bool periodic_x; /* cells i = -1 and i = nx wrap around */
  int threads;     /* OpenMP threads of the kernels on this level (>= 1; sf_mg_def) */
  /* bc[c][side][k]: k = j (0..ny-1) on left/right, k = i (0..nx-1) on bottom/top */
  unsigned char *bc[SF_MG_MAX_COMPONENTS][SF_SIDE_COUNT];
  sf_real *x, *b, *r; /* scratch of the driver (ncomp planes each) */
} sf_mg_level;

/* The problem A x = b, as callbacks. ctx is the caller's (coefficients per level). */
typedef struct sf_mg_operator {
  void *ctx;
  /* r = b - A x on the interior cells of level l (all components); may overwrite the ghosts
   * of x (e.g. with sf_mg_fill_ghosts), nothing else. */
  void (*residual)(void *ctx, const sf_mg_level *lev, int l, sf_real *x, const sf_real *b,
                   sf_real *r);
  /* One smoothing sweep (e.g. red-black Gauss–Seidel) of A x = b, in place. reverse asks for
   * the adjoint order (post-smoothing), so that the cycle is symmetric when A is. */
  void (*relax)(void *ctx, const sf_mg_level *lev, int l, sf_real *x, const sf_real *b,
                bool reverse);
} sf_mg_operator;

typedef struct sf_mg_def {
  int nx, ny; /* finest cells, >= 1 */
  sf_real h;  /* cell side, > 0 */
  int ncomp;  /* components per cell, 1..SF_MG_MAX_COMPONENTS */
  bool periodic_x;
  int max_coarse_unknowns; /* stop coarsening at or below this many unknowns (default 128) */
  int threads;             /* OpenMP threads of every kernel (num_threads clauses; the
                            * process-wide setting is never changed); 0 = the OpenMP default
                            * at creation (default 0) */
} sf_mg_def;

typedef struct sf_mg_options {
  sf_real tolerance;           /* stop when max|r| <= tolerance max|b| ... */
  sf_real abs_tolerance;       /* ... or max|r| <= abs_tolerance */
  int max_cycles;              /* cap on V-cycles (preconditioner applications) */
  int pre_sweeps, post_sweeps; /* smoothing sweeps per level (default 2, 2) */
  bool krylov;                 /* BiCGStab preconditioned by one V-cycle (default true) */
  const sf_real *weight;       /* optional: norms are max |weight r| (ncomp planes of level 0's
                                * layout), e.g. 1/diagonal to measure residuals as increments of the
                                * unknown; NULL = plain max norm (default) */
} sf_mg_options;

/* Statistics of one solve. */
typedef struct sf_mg_stats {
  int cycles;               /* V-cycles applied (BiCGStab: 2 per iteration) */
  sf_real residual_initial; /* max|b - A x0| */
  sf_real residual_final;   /* max|b - A x| on return */
  bool converged;           /* the tolerance was met */
} sf_mg_stats;

typedef struct sf_mg sf_mg;

/* {nx, ny, h, 1, false, 128} */
sf_mg_def sf_mg_default_def(int nx, int ny, sf_real h);
/* {1e-6, 0, 50, 2, 2, true, NULL} */
sf_mg_options sf_mg_default_options(void);

/* Builds the hierarchy (all memory from arena; boundary conditions all Dirichlet until set).
 * Errors: SF_ERR_INPUT (sizes), SF_ERR_NOMEM. */
sf_status sf_mg_create(const sf_mg_def *def, sf_arena *arena, sf_mg **out, sf_error *err);

int sf_mg_level_count(const sf_mg *mg);
const sf_mg_level *sf_mg_get_level(const sf_mg *mg, int l);
int sf_mg_ncomp(const sf_mg *mg);

/* Sets the condition of component c on boundary face k of side (finest level); call
 * sf_mg_update_bc after the last change to propagate to the coarse levels. */
void sf_mg_set_bc(sf_mg *mg, int c, sf_side side, int k, sf_bc_kind kind);
void sf_mg_update_bc(sf_mg *mg);

/* Solves A x = b on the finest level, x holding the initial guess (ncomp planes of level 0's
 * layout; ghosts may be overwritten). Returns SF_OK also when not converged (see stats);
 * SF_ERR_NUMERIC on NaN or breakdown. */
sf_status sf_mg_solve(sf_mg *mg, const sf_mg_operator *op, sf_real *x, const sf_real *b,
                      const sf_mg_options *opt, sf_mg_stats *stats, sf_error *err);

/* ---- Helpers for operators ---- */

/* Fills the two ghost layers of component plane x of component c from the homogeneous
 * conditions of lev (Dirichlet: -mirror, Neumann: mirror, periodic: wrap), corners included. */
void sf_mg_fill_ghosts(const sf_mg_level *lev, int c, sf_real *x);
/* Coarse cell = mean of its 4 children (cell fields in the ghosted layout). */
void sf_mg_restrict_cells(const sf_mg_level *fine, const sf_real *xf, const sf_mg_level *coarse,
                          sf_real *xc);
/* Face fields without ghosts: x-faces ((nx + 1) ny, index j (nx + 1) + i) and y-faces
 * (nx (ny + 1), index j nx + i); coarse face = mean of the two fine faces it covers. */
void sf_mg_restrict_xfaces(const sf_mg_level *fine, const sf_real *af, const sf_mg_level *coarse,
                           sf_real *ac);
void sf_mg_restrict_yfaces(const sf_mg_level *fine, const sf_real *af, const sf_mg_level *coarse,
                           sf_real *ac);
/* Sum over interior cells of x y for ncomp planes, row by row in fixed order. */
sf_real sf_mg_dot(sf_mg *mg, int l, const sf_real *x, const sf_real *y);
/* max |x| over interior cells of the ncomp planes. */
sf_real sf_mg_norm_max(const sf_mg *mg, int l, const sf_real *x);

/* ---- A ready-made scalar operator: A x = c0 x - div(a grad x) ----
 * a on faces (x- and y-face arrays as above, >= 0), c0 >= 0 on cells. A Dirichlet boundary
 * face contributes 2 a x_c / h^2 (value 0 on the face, half a cell away); a Neumann face
 * nothing. Smoother: red-black Gauss–Seidel. Used for the pressure Poisson and the tests. */
typedef struct sf_diffusion sf_diffusion;

sf_status sf_diffusion_create(sf_mg *mg, sf_arena *arena, sf_diffusion **out, sf_error *err);
/* Finest-level coefficient arrays for the caller to fill (interior faces and cells); c0 starts
 * at zero, so a Poisson operator leaves it alone. */
sf_real *sf_diffusion_ax(sf_diffusion *d);
sf_real *sf_diffusion_ay(sf_diffusion *d);
sf_real *sf_diffusion_c0(sf_diffusion *d);
/* Optional drift term: A x = c0 x - div(a (grad x + c x_f)), c on faces (signed, x- and y-face
 * arrays), x_f = wl x_low + wh x_high with the weights of sf_diffusion_drift_weights; boundary
 * faces carry none. Enable once (allocates per level), fill the finest-level arrays, switch
 * on, then sf_diffusion_update. Without it, or switched off, the operator is exactly the plain
 * one. */
/* Face-value weights of the drift: the mean (second order) where |c| h <= 2 on the finest
 * level and |c| h <= 1 on coarse ones, else the upwind cell (high side for c > 0), which keeps
 * the M-matrix signs of the stencil (off-diagonals <= 0). */
void sf_diffusion_drift_weights(sf_real c, sf_real h, bool finest, sf_real *wl, sf_real *wh);
sf_status sf_diffusion_enable_drift(sf_diffusion *d, sf_arena *arena, sf_error *err);
sf_real *sf_diffusion_cx(sf_diffusion *d); /* NULL until enabled */
sf_real *sf_diffusion_cy(sf_diffusion *d);
void sf_diffusion_set_drift(sf_diffusion *d, bool on);
/* Restricts the coefficients to every level and prepares the diagonals; call after filling
 * them and after any change of boundary conditions. */
void sf_diffusion_update(sf_diffusion *d);
sf_mg_operator sf_diffusion_operator(sf_diffusion *d);
/* y = A x on the finest level (x's ghosts may be overwritten). */
void sf_diffusion_apply(sf_diffusion *d, sf_real *x, sf_real *y);

#endif
