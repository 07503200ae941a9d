/* stag.h — the staggered (MAC) grid on PETSc's DMStag, written once for dim = 2 and 3, and the
 * linear solves of an incompressible step on it (docs/continuum-staggered.md).
 *
 * Grid: n[0] x n[1] (x n[2]) cells of sides h[d] = (hi[d] - lo[d]) / n[d] on the box
 * [lo, hi]; directions d = 0, 1 (, 2) are x, y (, z). Unknowns live where the method needs
 * them (the marker-and-cell arrangement of Harlow & Welch 1965):
 *
 *   SF_STAG_CELL   a scalar at each cell centre: pressure, density, viscosity, VOF fraction;
 *   SF_STAG_FACE   the normal velocity u_d at the centre of each face normal to d, boundary
 *                  faces included (a periodic direction has n[d] faces, another n[d] + 1).
 *
 * The shear stresses of the viscous operator live on the points with integer index in two
 * directions (vertices in 2D, edges in 3D); they are computed in the operator's rows and not
 * stored. A field is distributed over the MPI ranks of the grid's communicator (PETSc's domain
 * decomposition); halo exchange is PETSc's (DMGlobalToLocal). Every call below that takes a
 * grid or field is collective over its ranks.
 *
 * Boundaries of a direction d that is not periodic: each boundary face is a wall or open,
 * as def.is_open says.
 *   wall  u_d = 0 through the face; pressure: no flux (Neumann); tangential velocity: no-slip
 *         (u_t = 0 on the wall, a one-sided quadratic closure, exact for parabolic profiles) or
 *         free-slip (no shear stress), per side (def.slip).
 *   open  the pressure is given on the face (Dirichlet, the projection's p_open); the normal
 *         velocity is an unknown of the projection, corrected by the same discrete gradient as
 *         every interior face, so the discrete divergence vanishes on the cells next to an
 *         open face too (the orifice of docs/continuum.md §8, §12); in the viscous solve the
 *         normal velocity has zero normal gradient and the face carries no shear stress.
 *
 * Solvers are PETSc KSP objects with options prefixes "sf_poisson_" and "sf_viscous_", so
 * every default below can be changed at run time (-sf_poisson_ksp_type, -sf_poisson_pc_type,
 * -sf_viscous_pc_hypre_boomeramg_strong_threshold, ...). Results on a given number of ranks
 * are reproducible bit for bit; across rank counts they agree to the solver tolerance.
 *
 * PETSc (and MPI) must be initialised once per process before any grid is made:
 * sf_parallel_init at start-up, sf_parallel_finalize at exit. */
#ifndef SILOFLOW_STAG_H
#define SILOFLOW_STAG_H

#include <stdbool.h>
#include <stddef.h>

#include "siloflow/status.h"
#include "siloflow/types.h"

/* ---- process-wide set-up ---------------------------------------------------------------- */

/* Initialises MPI (a singleton when the program was not started by mpirun) and PETSc, with
 * floating-point traps held during the set-up. options (may be NULL or "") is a string of
 * PETSc options ("-sf_poisson_ksp_type cg -sf_poisson_pc_type mg") added to the options
 * database. PETSc's own signal handlers are not installed (the program keeps its own). A
 * second call is a no-op that returns SF_OK. Fails with SF_ERR_INPUT on a malformed options
 * string and SF_ERR_NUMERIC when MPI or PETSc cannot start. */
sf_status sf_parallel_init(const char *options, sf_error *err);
/* Finalises PETSc and MPI if sf_parallel_init started them; then no grid may be used. */
void sf_parallel_finalize(void);
/* This process's rank and the number of ranks of MPI_COMM_WORLD (0 and 1 before init). */
int sf_parallel_rank(void);
int sf_parallel_size(void);
/* The status and error message of the first rank (in rank order) whose st is not SF_OK, on
 * every rank of MPI_COMM_WORLD (SF_OK when none failed): what one rank did alone (rank 0's
 * file, each rank's piece of a file) becomes the result of a collective call. Collective. */
sf_status sf_parallel_share_status(sf_status st, sf_error *err);
/* Rank 0's bytes[0 .. n) copied to every rank. Collective. */
void sf_parallel_broadcast(void *bytes, size_t n);
/* True when the argument is a PETSc option the command line passes through (-ksp_..., -pc_...,
 * -mg_..., -sf_poisson_..., -sf_viscous_..., -log_view, -options_left). */
bool sf_parallel_is_option(const char *arg);

/* ---- the grid ----------------------------------------------------------------------------- */

typedef struct sf_stag sf_stag;
typedef struct sf_stag_field sf_stag_field;

typedef enum { SF_STAG_CELL, SF_STAG_FACE } sf_stag_location;

/* Whether the boundary face of direction dir (0..dim-1) on side (0 low, 1 high) whose centre
 * is x (length unit; x[2] = 0 in 2D) is open. */
typedef bool (*sf_stag_open_fn)(void *ctx, int dir, int side, const double x[3]);

typedef struct sf_stag_def {
  int dim;                 /* 2 or 3 */
  int n[3];                /* cells per direction, >= 4 (n[2] unused in 2D) */
  double lo[3];            /* box corner, length unit */
  double hi[3];            /* opposite corner, hi[d] > lo[d] */
  bool periodic[3];        /* direction d wraps around (no boundary faces) */
  bool slip[3][2];         /* walls of direction d, side s: free-slip instead of no-slip */
  sf_stag_open_fn is_open; /* NULL: every boundary face is a wall */
  void *open_ctx;
} sf_stag_def;

/* Makes the grid on all ranks of MPI_COMM_WORLD (PETSc chooses the decomposition). Fails with
 * SF_ERR_INPUT on a bad definition (the message names the field and its accepted range). */
sf_status sf_stag_create(const sf_stag_def *def, sf_stag **out, sf_error *err);
void sf_stag_destroy(sf_stag **g);
int sf_stag_dim(const sf_stag *g);
/* Cells per direction (n[2] = 1 in 2D), and whether direction d wraps around. */
void sf_stag_cells(const sf_stag *g, int n[3]);
bool sf_stag_periodic(const sf_stag *g, int d);
/* Corner of the box (lo, length unit; 0 in unused directions). */
void sf_stag_origin(const sf_stag *g, double lo[3]);
/* Cell side in direction d (length unit). */
double sf_stag_h(const sf_stag *g, int d);
/* Cells (SF_STAG_CELL) or faces (SF_STAG_FACE) of the whole grid. */
long sf_stag_count(const sf_stag *g, sf_stag_location loc);

/* A field at loc, zero everywhere. Caller owns it: destroy with sf_stag_field_destroy, before
 * its grid. */
sf_status sf_stag_field_create(sf_stag *g, sf_stag_location loc, sf_stag_field **out,
                               sf_error *err);
void sf_stag_field_destroy(sf_stag_field **f);
/* The grid and location of f. */
sf_stag *sf_stag_field_grid(const sf_stag_field *f);
sf_stag_location sf_stag_field_location(const sf_stag_field *f);

/* A value as a function of position: dir is the face normal (-1 for a cell), x the centre of
 * the cell or face (length unit). */
typedef double (*sf_stag_fn)(void *ctx, int dir, const double x[3]);

/* f = fn at every point of f. */
void sf_stag_field_set(sf_stag_field *f, sf_stag_fn fn, void *ctx);
/* f = a f + b g (same grid and location). */
void sf_stag_field_axpby(sf_stag_field *f, double a, double b, const sf_stag_field *g);
/* max |f - fn| over the points of f (fn NULL: max |f|); with dir >= 0 only the faces normal
 * to dir. Collective; the same value on every rank. */
double sf_stag_field_max_error(const sf_stag_field *f, int dir, sf_stag_fn fn, void *ctx);
/* sqrt(mean over the points of (f - fn)^2) (fn NULL: of f^2). */
double sf_stag_field_rms_error(const sf_stag_field *f, sf_stag_fn fn, void *ctx);
/* Sum over the points of f of f times the cell or face volume (for cells: the integral). */
double sf_stag_field_integral(const sf_stag_field *f);
/* The field's value at the cell or face nearest to x, on every rank (a probe for tests). */
double sf_stag_field_probe(const sf_stag_field *f, int dir, const double x[3]);
/* FNV-1a hash of the field's values in PETSc's global order (fixed for a given number of
 * ranks): for bit-for-bit checks at a given rank count. */
unsigned long long sf_stag_field_hash(const sf_stag_field *f);

/* ---- rank-independent order ---------------------------------------------------------- */

/* The natural order of a field's points, the same on any number of ranks (for files):
 *   cells  (i, j, k) at i + n0 (j + n1 k), i fastest;
 *   faces  by direction, the faces normal to x first, then y, then z; inside the block of
 *          direction d, (i, j, k) with i fastest over m_a = n_a points per direction a != d
 *          and m_d = n_d + 1 (n_d when d is periodic).
 * sf_stag_natural_index gives a point's index: dir -1 for the cell e, else the face normal to
 * dir at the low side of element e (e[dir] up to m_dir - 1). */
long sf_stag_natural_index(const sf_stag *g, int dir, const int e[3]);
/* Copies f into all (sf_stag_count values in the natural order) on rank 0; all is not used on
 * the other ranks (may be NULL there). Collective; SF_ERR_NOMEM (on every rank) when rank 0
 * has no room for the plan (two arrays of the field's size). */
sf_status sf_stag_field_gather(const sf_stag_field *f, double *all, sf_error *err);
/* The reverse: f = all, read on rank 0 only (natural order). Collective. */
sf_status sf_stag_field_scatter(sf_stag_field *f, const double *all, sf_error *err);
/* The ranks of the grid, and the box of cells rank r owns: start[a] .. start[a] + count[a] - 1
 * in direction a (start 0, count 1 in unused directions). Not collective; any rank's box. */
int sf_stag_ranks(const sf_stag *g);
void sf_stag_rank_cells(const sf_stag *g, int rank, int start[3], int count[3]);
/* This rank's own cells of the cell field f into out, count[0] count[1] count[2] values of
 * its box in (i, j, k) order, i fastest (a piece of a parallel file). Collective (it reads
 * through the halo exchange); out NULL takes part in the exchange only. */
void sf_stag_field_owned_cells(const sf_stag_field *f, double *out);
/* c = (u_d(low face) + u_d(high face)) / 2 at every cell: the cell-centred component d of the
 * face velocity u (u on faces, c on cells). */
void sf_stag_face_to_cell(const sf_stag_field *u, int d, sf_stag_field *c);

/* div[c] = sum_d (u_d(high face) - u_d(low face)) / h_d for every cell: the discrete
 * divergence the projection makes zero. u on faces, div on cells. */
void sf_stag_divergence(const sf_stag_field *u, sf_stag_field *div);

/* ---- solves ------------------------------------------------------------------------------- */

typedef struct sf_stag_solve_info {
  int iterations;   /* Krylov iterations of the last solve */
  double residual;  /* its final preconditioned or unpreconditioned residual norm (PETSc's) */
  double reduction; /* mean convergence factor per iteration, (r_end / r_0)^(1/iterations) */
  bool direct;      /* the iterative solve failed and a direct factorisation (LU) gave u */
} sf_stag_solve_info;

typedef struct sf_stag_solver_def {
  double rtol; /* relative tolerance of the Krylov solve, e.g. 1e-10 */
  double atol; /* absolute tolerance (PETSc's norm of the residual), e.g. 1e-14 */
  int max_iterations;
} sf_stag_solver_def;

/* The pressure Poisson operator div((1/rho) grad p) on cells, and the exact projection. The
 * face coefficient is 1/rho_f, rho_f the mean of the two cells' densities (the cell's own on
 * an open face, whose pressure sits a half cell away). Default solver: CG preconditioned by
 * hypre's BoomerAMG (docs/continuum-staggered.md, "Solvers"). */
typedef struct sf_stag_poisson sf_stag_poisson;

sf_status sf_stag_poisson_create(sf_stag *g, const sf_stag_solver_def *def, sf_stag_poisson **out,
                                 sf_error *err);
void sf_stag_poisson_destroy(sf_stag_poisson **p);
/* Assembles the operator for the density rho (cells, > 0). */
sf_status sf_stag_poisson_set_density(sf_stag_poisson *P, const sf_stag_field *rho, sf_error *err);
/* Solves div((1/rho) grad p) = rhs (cells) with p = p_open on the open faces; p is the
 * initial guess on entry. Without open faces the operator is singular (constant null space):
 * rhs must integrate to zero and p is returned with zero mean. SF_ERR_NOT_CONVERGED when the
 * tolerance is not met. */
sf_status sf_stag_poisson_solve(sf_stag_poisson *P, const sf_stag_field *rhs, double p_open,
                                sf_stag_field *p, sf_stag_solve_info *info, sf_error *err);
/* The exact projection of a step dt: solves div((1/rho) grad p) = div(u) / dt, then
 * u_f -= dt (1/rho_f) (grad p)_f on every face that is not a wall, so that the discrete
 * divergence of u is zero to the solver tolerance on every cell. p (cells) receives the
 * pressure (initial guess on entry). */
sf_status sf_stag_project(sf_stag_poisson *P, sf_stag_field *u, double dt, double p_open,
                          sf_stag_field *p, sf_stag_solve_info *info, sf_error *err);

/* The implicit viscous operator on the face velocities,
 *   rho_f u / dt + k_f u - div(2 eta D(u)),   D(u) = (grad u + grad u^T) / 2,
 * with all cross terms, eta on cells (normal stresses) and its mean over the 4 cells around a
 * vertex (2D) or edge (3D) for the shear stresses, rho_f the mean of the two cells' densities
 * and k_f >= 0 an optional linear drag per face (the pseudo-3D side-wall friction enters as
 * such a term, docs/model.md). Default solver: GMRES preconditioned by geometric multigrid
 * (PCMG on the grid's coarsenings, Galerkin coarse operators; BoomerAMG when the decomposition
 * allows fewer than 3 levels); when it does not converge (viscosity contrasts of 1e7 with a weak
 * mass term), the solve is repeated with an LU factorisation by MUMPS (prefix "sf_viscous_direct_";
 * on several ranks every rank factorises the whole matrix with the sequential MUMPS, PCREDUNDANT,
 * because the parallel factorisation does not reproduce its bits) and info.direct says so. */
typedef struct sf_stag_viscous sf_stag_viscous;

sf_status sf_stag_viscous_create(sf_stag *g, const sf_stag_solver_def *def, sf_stag_viscous **out,
                                 sf_error *err);
void sf_stag_viscous_destroy(sf_stag_viscous **v);
/* Assembles the operator: eta and rho on cells (eta > 0, rho >= 0), drag on faces or NULL,
 * dt > 0 (dt = INFINITY or rho = 0 gives the steady Stokes operator). */
sf_status sf_stag_viscous_set(sf_stag_viscous *V, const sf_stag_field *eta,
                              const sf_stag_field *rho, const sf_stag_field *drag, double dt,
                              sf_error *err);
/* Solves operator(u) = rhs (faces: a force density, e.g. rho u_old / dt + rho g - grad p);
 * u is the initial guess on entry. Wall faces get u = 0 whatever rhs says. */
sf_status sf_stag_viscous_solve(sf_stag_viscous *V, const sf_stag_field *rhs, sf_stag_field *u,
                                sf_stag_solve_info *info, sf_error *err);
/* r = rhs - operator(u) on the faces that are unknowns (0 on wall faces): the residual of a
 * solution, for tests. */
void sf_stag_viscous_residual(sf_stag_viscous *V, const sf_stag_field *rhs, const sf_stag_field *u,
                              sf_stag_field *r);

#endif
