/* stag_poisson.c — the variable-coefficient pressure Poisson operator on cells and the exact
 * discrete projection (stag.h; docs/continuum-staggered.md, "Projection").
 *
 * The operator is assembled as A = -L (symmetric positive (semi-)definite), L p = div(beta
 * grad p) with the face coefficients beta kept in a face field, so that the projection's
 * correction uses the very gradient whose divergence the matrix is: the discrete divergence of
 * the corrected velocity is the residual of the linear solve. */
#include <math.h>
#include <stdlib.h>

#include "grid/stag_internal.h"
#include "siloflow/assert.h"

struct sf_stag_poisson {
  sf_stag *g;
  sf_stag_solver_def def;
  Mat A;
  KSP ksp;
  bool pinned; /* no face open: p = 0 at cell 0 (its row and column dropped), then zero mean */
  sf_stag_field *beta; /* 1/rho_f on every face (cell's own on open faces), 0 on walls */
  sf_stag_field *rhs, *div;
  bool assembled;
};

static bool any_open(const sf_stag *g) {
  for (int d = 0; d < g->dim; d++) {
    if (g->periodic[d]) continue;
    const size_t count = (size_t)g->n[0] * g->n[1] * g->n[2] / (size_t)g->n[d];
    for (int s = 0; s < 2; s++)
      for (size_t t = 0; t < count; t++)
        if (g->bc[d][s][t] == SF_FACE_OPEN) return true;
  }
  return false;
}

sf_status sf_stag_poisson_create(sf_stag *g, const sf_stag_solver_def *def, sf_stag_poisson **out,
                                 sf_error *err) {
  *out = NULL;
  sf_stag_poisson *P = calloc(1, sizeof *P);
  if (!P) return sf_error_set(err, SF_ERR_NOMEM, "stag Poisson");
  P->g = g;
  P->def = *def;
  *out = P;
  sf_status st = sf_stag_field_create(g, SF_STAG_FACE, &P->beta, err);
  if (st == SF_OK) st = sf_stag_field_create(g, SF_STAG_CELL, &P->rhs, err);
  if (st == SF_OK) st = sf_stag_field_create(g, SF_STAG_CELL, &P->div, err);
  if (st != SF_OK) return st;
  st = sf_stag_matrix_create(g->cell_dm, 7, &P->A, err);
  if (st != SF_OK) return st;
  P->pinned = !any_open(g);
  return sf_stag_ksp_create(g, g->cell_dm, P->A, "sf_poisson_", KSPCG, false, def, &P->ksp, err);
}

void sf_stag_poisson_destroy(sf_stag_poisson **pp) {
  sf_stag_poisson *P = *pp;
  if (!P) return;
  KSPDestroy(&P->ksp);
  MatDestroy(&P->A);
  sf_stag_field_destroy(&P->beta);
  sf_stag_field_destroy(&P->rhs);
  sf_stag_field_destroy(&P->div);
  free(P);
  *pp = NULL;
}

/* Neighbour of e across its face of direction d on side s (0 low, 1 high), and that face. */
static bool is_pin(const sf_stag_poisson *P, const int c[3]) {
  if (!P->pinned) return false;
  for (int a = 0; a < P->g->dim; a++) /* a periodic ghost may stand for cell 0 */
    if ((c[a] + P->g->n[a]) % P->g->n[a] != 0) return false;
  return true;
}

static void across(const int e[3], int d, int s, int nb[3], int face[3]) {
  for (int a = 0; a < 3; a++) nb[a] = face[a] = e[a];
  nb[d] += s ? 1 : -1;
  face[d] += s ? 1 : 0;
}

sf_status sf_stag_poisson_set_density(sf_stag_poisson *P, const sf_stag_field *rho, sf_error *err) {
  const sf_stag *g = P->g;
  const PetscScalar *r = sf_stag_field_read(rho);
  /* face coefficients */
  PetscScalar *b = sf_stag_field_write(P->beta);
  bool bad = false;
  SF_STAG_FOR_OWNED(g, e, true) {
    for (int d = 0; d < g->dim; d++) {
      if (!sf_stag_is_face(g, d, e)) continue;
      const int kind = sf_stag_face_kind(g, d, e);
      int lo[3] = {e[0], e[1], e[2]};
      lo[d]--;
      double v = 0.0;
      if (kind == SF_FACE_INTERIOR)
        v = 2.0 / (r[sf_stag_cell_lidx(g, lo)] + r[sf_stag_cell_lidx(g, e)]);
      else if (kind == SF_FACE_OPEN)
        v = 1.0 / r[sf_stag_cell_lidx(g, e[d] == 0 ? e : lo)];
      bad = bad || !(v >= 0.0 && isfinite(v));
      b[sf_stag_face_lidx(g, d, e)] = v;
    }
  }
  sf_stag_field_write_end(P->beta, &b);
  sf_stag_field_read_end(rho, &r);
  int badi = bad, anybad = 0;
  MPI_Allreduce(&badi, &anybad, 1, MPI_INT, MPI_LOR, PETSC_COMM_WORLD);
  if (anybad)
    return sf_error_set(err, SF_ERR_INPUT, "stag Poisson: density must be finite and > 0");
  /* rows: -sum over faces of beta_f (p_nb - p_c) / (h dist) */
  const PetscScalar *bt = sf_stag_field_read(P->beta);
  SF_STAG_FOR_OWNED(g, e, false) {
    PetscInt cols[7];
    PetscScalar vals[7];
    int n = 1;
    cols[0] = sf_stag_cell_lidx(g, e);
    vals[0] = 0.0;
    for (int d = 0; d < g->dim; d++)
      for (int s = 0; s < 2; s++) {
        int nb[3], f[3];
        across(e, d, s, nb, f);
        const int kind = sf_stag_face_kind(g, d, f);
        const double beta = bt[sf_stag_face_lidx(g, d, f)];
        if (kind == SF_FACE_INTERIOR) {
          const double w = beta / (g->h[d] * g->h[d]);
          vals[0] += w;
          cols[n] = sf_stag_cell_lidx(g, nb);
          vals[n++] = is_pin(P, nb) || is_pin(P, e) ? 0.0 : -w;
        } else if (kind == SF_FACE_OPEN) {
          vals[0] += 2.0 * beta / (g->h[d] * g->h[d]);
        }
      }
    SF_PETSC(err, MatSetValuesLocal(P->A, 1, cols, n, cols, vals, INSERT_VALUES));
  }
  sf_stag_field_read_end(P->beta, &bt);
  SF_PETSC(err, MatAssemblyBegin(P->A, MAT_FINAL_ASSEMBLY));
  SF_PETSC(err, MatAssemblyEnd(P->A, MAT_FINAL_ASSEMBLY));
  SF_PETSC(err, KSPSetOperators(P->ksp, P->A, P->A));
  P->assembled = true;
  return SF_OK;
}

sf_status sf_stag_poisson_solve(sf_stag_poisson *P, const sf_stag_field *rhs, double p_open,
                                sf_stag_field *p, sf_stag_solve_info *info, sf_error *err) {
  SF_ASSERT(P->assembled);
  const sf_stag *g = P->g;
  /* b = -rhs + (open faces) 2 beta p_open / h^2 */
  const PetscScalar *ra = sf_stag_field_read(rhs);
  const PetscScalar *bt = sf_stag_field_read(P->beta);
  PetscScalar *ba = sf_stag_field_write(P->rhs);
  SF_STAG_FOR_OWNED(g, e, false) {
    double v = -ra[sf_stag_cell_lidx(g, e)];
    for (int d = 0; d < g->dim; d++)
      for (int s = 0; s < 2; s++) {
        int nb[3], f[3];
        across(e, d, s, nb, f);
        if (sf_stag_face_kind(g, d, f) == SF_FACE_OPEN)
          v += 2.0 * bt[sf_stag_face_lidx(g, d, f)] * p_open / (g->h[d] * g->h[d]);
      }
    ba[sf_stag_cell_lidx(g, e)] = is_pin(P, e) ? 0.0 : v;
  }
  sf_stag_field_write_end(P->rhs, &ba);
  sf_stag_field_read_end(P->beta, &bt);
  sf_stag_field_read_end(rhs, &ra);
  sf_status st =
      sf_stag_ksp_solve(P->ksp, P->rhs->global, p->global, "pressure Poisson", info, err);
  if (st == SF_OK && P->pinned) {
    /* the dropped row holds too (the rows of a closed box sum to zero) */
    PetscScalar sum = 0.0;
    SF_PETSC(err, VecSum(p->global, &sum));
    SF_PETSC(err, VecShift(p->global, -sum / (double)sf_stag_count(g, SF_STAG_CELL)));
  }
  return st;
}

sf_status sf_stag_project(sf_stag_poisson *P, sf_stag_field *u, double dt, double p_open,
                          sf_stag_field *p, sf_stag_solve_info *info, sf_error *err) {
  const sf_stag *g = P->g;
  /* no flow through the walls, before the divergence is taken */
  PetscScalar *ua = sf_stag_field_write(u);
  SF_STAG_FOR_OWNED(g, e, true) {
    for (int d = 0; d < g->dim; d++)
      if (sf_stag_is_face(g, d, e) && sf_stag_face_kind(g, d, e) == SF_FACE_WALL)
        ua[sf_stag_face_lidx(g, d, e)] = 0.0;
  }
  sf_stag_field_write_end(u, &ua);
  sf_stag_divergence(u, P->div);
  SF_PETSC(err, VecScale(P->div->global, 1.0 / dt));
  sf_status st = sf_stag_poisson_solve(P, P->div, p_open, p, info, err);
  if (st != SF_OK) return st;
  /* u_f -= dt beta_f (grad p)_f, the gradient whose divergence the operator is */
  const PetscScalar *pa = sf_stag_field_read(p);
  const PetscScalar *bt = sf_stag_field_read(P->beta);
  ua = sf_stag_field_write(u);
  SF_STAG_FOR_OWNED(g, e, true) {
    for (int d = 0; d < g->dim; d++) {
      if (!sf_stag_is_face(g, d, e)) continue;
      const int kind = sf_stag_face_kind(g, d, e);
      const PetscInt fi = sf_stag_face_lidx(g, d, e);
      int lo[3] = {e[0], e[1], e[2]};
      lo[d]--;
      double grad = 0.0;
      if (kind == SF_FACE_WALL) {
        continue;
      } else if (kind == SF_FACE_INTERIOR) {
        grad = (pa[sf_stag_cell_lidx(g, e)] - pa[sf_stag_cell_lidx(g, lo)]) / g->h[d];
      } else if (e[d] == 0) {
        grad = (pa[sf_stag_cell_lidx(g, e)] - p_open) / (0.5 * g->h[d]);
      } else {
        grad = (p_open - pa[sf_stag_cell_lidx(g, lo)]) / (0.5 * g->h[d]);
      }
      ua[fi] -= dt * bt[fi] * grad;
    }
  }
  sf_stag_field_write_end(u, &ua);
  sf_stag_field_read_end(P->beta, &bt);
  sf_stag_field_read_end(p, &pa);
  return SF_OK;
}
