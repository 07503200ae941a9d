/* stag_viscous.c — the implicit viscous operator rho u / dt + k u - div(2 eta D(u)) on the
 * face velocities, with all cross terms, written once for dim = 2 and 3 (stag.h;
 * docs/continuum-staggered.md, "Viscous operator").
 *
 * Row of the face normal to d at element e: the normal stress 2 eta du_d/dx_d lives on the two
 * cells beside the face, the shear stress eta (du_d/dx_a + du_a/dx_d) of each other direction a
 * on the two points (vertices in 2D, edges in 3D) beside the face in a. A shear point on a wall
 * uses the one-sided quadratic closure du_d/dx_a = (9 u_1 - u_2 - 8 u_wall) / (3 h) (exact for
 * a parabola, so plane and duct Poiseuille profiles are reproduced to round-off by the
 * operator); on a free-slip wall or an open boundary it carries no stress. */
#include <math.h>
#include <stdlib.h>

#include "grid/stag_internal.h"
#include "siloflow/assert.h"

/* Entries of a row at most: 2 dim + 1 of u_d, 4 of each other component, 2 dim - 2 more of a
 * wall's closure: 19 in 3D. */
enum { ROW_MAX = 24 };

struct sf_stag_viscous {
  sf_stag *g;
  Mat A;
  KSP ksp;
  KSP direct; /* LU (MUMPS) for a solve the iterative one could not finish; made when needed */
  sf_stag_field *mask; /* 1 on the faces whose row is the momentum equation, 0 elsewhere */
  sf_stag_field *b, *tmp;
  bool assembled;
};

sf_status sf_stag_viscous_create(sf_stag *g, const sf_stag_solver_def *def, sf_stag_viscous **out,
                                 sf_error *err) {
  *out = NULL;
  sf_stag_viscous *V = calloc(1, sizeof *V);
  if (!V) return sf_error_set(err, SF_ERR_NOMEM, "stag viscous operator");
  V->g = g;
  *out = V;
  sf_status st = sf_stag_field_create(g, SF_STAG_FACE, &V->mask, err);
  if (st == SF_OK) st = sf_stag_field_create(g, SF_STAG_FACE, &V->b, err);
  if (st == SF_OK) st = sf_stag_field_create(g, SF_STAG_FACE, &V->tmp, err);
  if (st != SF_OK) return st;
  PetscScalar *m = sf_stag_field_write(V->mask);
  SF_STAG_FOR_OWNED(g, e, true) {
    for (int d = 0; d < g->dim; d++)
      if (sf_stag_is_face(g, d, e))
        m[sf_stag_face_lidx(g, d, e)] = sf_stag_face_kind(g, d, e) == SF_FACE_INTERIOR ? 1.0 : 0.0;
  }
  sf_stag_field_write_end(V->mask, &m);
  st = sf_stag_matrix_create(g->face_dm, ROW_MAX, &V->A, err);
  if (st != SF_OK) return st;
  return sf_stag_ksp_create(g, g->face_dm, V->A, "sf_viscous_", KSPGMRES, true, def, &V->ksp, err);
}

void sf_stag_viscous_destroy(sf_stag_viscous **pv) {
  sf_stag_viscous *V = *pv;
  if (!V) return;
  KSPDestroy(&V->ksp);
  KSPDestroy(&V->direct);
  MatDestroy(&V->A);
  sf_stag_field_destroy(&V->mask);
  sf_stag_field_destroy(&V->b);
  sf_stag_field_destroy(&V->tmp);
  free(V);
  *pv = NULL;
}

/* One matrix row being built: columns (local indices) and values, duplicates merged. */
typedef struct {
  PetscInt col[ROW_MAX];
  PetscScalar val[ROW_MAX];
  int n;
} row_t;

static void row_add(row_t *r, PetscInt col, double v) {
  SF_ASSERT(r->n < ROW_MAX);
  for (int i = 0; i < r->n; i++)
    if (r->col[i] == col) {
      r->val[i] += v;
      return;
    }
  r->col[r->n] = col;
  r->val[r->n++] = v;
}

/* e with direction a set to v */
static void with(const int e[3], int a, int v, int out[3]) {
  out[0] = e[0];
  out[1] = e[1];
  out[2] = e[2];
  out[a] = v;
}

/* Adds factor * tau_da at the shear point P (integer index P[d] = e[d] and P[a] = m). */
static void add_shear(const sf_stag *g, const PetscScalar *eta, int d, int a, const int e[3], int m,
                      double factor, row_t *r) {
  int P[3];
  with(e, a, m, P);
  const bool boundary = !g->periodic[a] && (m == 0 || m == g->n[a]);
  double k = factor * sf_stag_edge_mean(g, eta, d, a, P);
  if (boundary) {
    const int s = m == 0 ? 0 : 1;
    int f0[3], f1[3]; /* the two boundary faces beside P in d */
    with(P, d, e[d] - 1, f0);
    with(P, d, e[d], f1);
    const bool wall =
        sf_stag_face_kind(g, a, f0) == SF_FACE_WALL && sf_stag_face_kind(g, a, f1) == SF_FACE_WALL;
    if (!wall || g->slip[a][s]) return; /* no stress */
    int u1[3], u2[3];
    with(e, a, s ? m - 1 : 0, u1);
    with(e, a, s ? m - 2 : 1, u2);
    const double sign = s ? -1.0 : 1.0;
    row_add(r, sf_stag_face_lidx(g, d, u1), k * sign * 9.0 / (3.0 * g->h[a]));
    row_add(r, sf_stag_face_lidx(g, d, u2), -k * sign / (3.0 * g->h[a]));
  } else {
    int lo[3];
    with(e, a, m - 1, lo);
    row_add(r, sf_stag_face_lidx(g, d, P), k / g->h[a]);
    row_add(r, sf_stag_face_lidx(g, d, lo), -k / g->h[a]);
  }
  /* du_a/dx_d: the faces normal to a at index m, on the cells e[d] and e[d] - 1 */
  int fa1[3], fa0[3];
  with(P, d, e[d], fa1);
  with(P, d, e[d] - 1, fa0);
  row_add(r, sf_stag_face_lidx(g, a, fa1), k / g->h[d]);
  row_add(r, sf_stag_face_lidx(g, a, fa0), -k / g->h[d]);
}

sf_status sf_stag_viscous_set(sf_stag_viscous *V, const sf_stag_field *eta,
                              const sf_stag_field *rho, const sf_stag_field *drag, double dt,
                              sf_error *err) {
  const sf_stag *g = V->g;
  if (!(dt > 0.0))
    return sf_error_set(err, SF_ERR_INPUT, "stag viscous operator: dt = %g; accepted: > 0", dt);
  const double inv_dt = isfinite(dt) ? 1.0 / dt : 0.0;
  const PetscScalar *ea = sf_stag_field_read(eta);
  const PetscScalar *ra = sf_stag_field_read(rho);
  const PetscScalar *ka = drag ? sf_stag_field_read(drag) : NULL;
  PetscErrorCode ierr = 0;
  SF_STAG_FOR_OWNED(g, e, true) {
    for (int d = 0; d < g->dim && !ierr; d++) {
      if (!sf_stag_is_face(g, d, e)) continue;
      const int kind = sf_stag_face_kind(g, d, e);
      const PetscInt fi = sf_stag_face_lidx(g, d, e);
      int lo[3];
      with(e, d, e[d] - 1, lo);
      row_t r = {.n = 0};
      if (kind != SF_FACE_INTERIOR) {
        const int *c = e[d] == 0 ? e : lo; /* the cell beside the boundary face */
        const double scale = ra[sf_stag_cell_lidx(g, c)] * inv_dt +
                             4.0 * ea[sf_stag_cell_lidx(g, c)] / (g->h[d] * g->h[d]);
        row_add(&r, fi, scale);
        if (kind == SF_FACE_OPEN) { /* zero normal gradient: u_b = u of the next face in */
          int in[3];
          with(e, d, e[d] == 0 ? 1 : e[d] - 1, in);
          row_add(&r, sf_stag_face_lidx(g, d, in), -scale);
        }
      } else {
        int hi[3];
        with(e, d, e[d] + 1, hi);
        const double hd2 = g->h[d] * g->h[d];
        const double ep = 2.0 * ea[sf_stag_cell_lidx(g, e)] / hd2;
        const double em = 2.0 * ea[sf_stag_cell_lidx(g, lo)] / hd2;
        const double rho_f = 0.5 * (ra[sf_stag_cell_lidx(g, e)] + ra[sf_stag_cell_lidx(g, lo)]);
        row_add(&r, fi, rho_f * inv_dt + (ka ? ka[fi] : 0.0) + ep + em);
        row_add(&r, sf_stag_face_lidx(g, d, hi), -ep);
        row_add(&r, sf_stag_face_lidx(g, d, lo), -em);
        for (int a = 0; a < g->dim; a++) {
          if (a == d) continue;
          add_shear(g, ea, d, a, e, e[a] + 1, -1.0 / g->h[a], &r);
          add_shear(g, ea, d, a, e, e[a], 1.0 / g->h[a], &r);
        }
      }
      ierr = MatSetValuesLocal(V->A, 1, &fi, r.n, r.col, r.val, INSERT_VALUES);
    }
  }
  if (ka) sf_stag_field_read_end(drag, &ka);
  sf_stag_field_read_end(rho, &ra);
  sf_stag_field_read_end(eta, &ea);
  if (ierr) return sf_stag_petsc_fail(err, ierr, "MatSetValuesLocal");
  SF_PETSC(err, MatAssemblyBegin(V->A, MAT_FINAL_ASSEMBLY));
  SF_PETSC(err, MatAssemblyEnd(V->A, MAT_FINAL_ASSEMBLY));
  SF_PETSC(err, KSPSetOperators(V->ksp, V->A, V->A));
  if (V->direct) SF_PETSC(err, KSPSetOperators(V->direct, V->A, V->A));
  V->assembled = true;
  return SF_OK;
}

/* The direct solver of the fallback: LU by MUMPS (options prefix sf_viscous_direct_). On
 * several ranks MUMPS's parallel factorisation is not reproducible bit for bit (its dynamic
 * scheduling: on 2 ranks a 128^2 factorisation gave a different u nearly every time), so there
 * every rank factorises the whole matrix with the sequential MUMPS (PCREDUNDANT; inner prefix
 * sf_viscous_direct_redundant_): the same bits every time, for a fallback of 2D grids. */
static sf_status make_direct(sf_stag_viscous *V, sf_error *err) {
  PC pc;
  SF_PETSC(err, KSPCreate(PETSC_COMM_WORLD, &V->direct));
  SF_PETSC(err, KSPSetOptionsPrefix(V->direct, "sf_viscous_direct_"));
  SF_PETSC(err, KSPSetOperators(V->direct, V->A, V->A));
  SF_PETSC(err, KSPSetType(V->direct, KSPPREONLY));
  SF_PETSC(err, KSPGetPC(V->direct, &pc));
  if (sf_parallel_size() > 1) {
    KSP inner;
    SF_PETSC(err, PCSetType(pc, PCREDUNDANT));
    SF_PETSC(err, PCRedundantGetKSP(pc, &inner));
    SF_PETSC(err, KSPGetPC(inner, &pc));
  }
  SF_PETSC(err, PCSetType(pc, PCLU));
  SF_PETSC(err, PCFactorSetMatSolverType(pc, MATSOLVERMUMPS));
  SF_PETSC(err, KSPSetFromOptions(V->direct));
  return SF_OK;
}

sf_status sf_stag_viscous_solve(sf_stag_viscous *V, const sf_stag_field *rhs, sf_stag_field *u,
                                sf_stag_solve_info *info, sf_error *err) {
  SF_PETSC(err, VecPointwiseMult(V->b->global, V->mask->global, rhs->global));
  SF_PETSC(err, VecCopy(u->global, V->tmp->global)); /* the initial guess, for a second try */
  sf_stag_solve_info first = {0};
  sf_status st = sf_stag_ksp_solve(V->ksp, V->b->global, u->global, "viscous", &first, err);
  if (info) *info = first;
  if (st != SF_ERR_NOT_CONVERGED) return st;
  /* viscosity contrasts of 1e7 with a weak mass term defeat the multigrid preconditioners
   * (docs/continuum-staggered.md, "Solvers"): factorise instead */
  if (!V->direct) {
    st = make_direct(V, err);
    if (st != SF_OK) return st;
  }
  SF_PETSC(err, VecCopy(V->tmp->global, u->global));
  sf_stag_solve_info second = {0};
  st = sf_stag_ksp_solve(V->direct, V->b->global, u->global, "viscous (direct)", &second, err);
  if (info) {
    info->direct = true;
    info->residual = second.residual;
  }
  return st;
}

void sf_stag_viscous_residual(sf_stag_viscous *V, const sf_stag_field *rhs, const sf_stag_field *u,
                              sf_stag_field *r) {
  MatMult(V->A, u->global, V->tmp->global);
  VecAYPX(V->tmp->global, -1.0, rhs->global);
  VecPointwiseMult(r->global, V->mask->global, V->tmp->global);
}
