/* viscous.c — the implicit momentum operator with the full stress and wall friction.
 *
 *   A (u, v) = c0 u - div(2 eta D(u)),   c0 = rho/dt + beta
 *
 * Finite volumes on square cells (as Basilisk's viscosity.h, Popinet): for the u row at cell P
 *   (A u)_P = c0 u_P + [2 ex_w (u_P - u_W) + 2 ex_e (u_P - u_E) + ey_s (u_P - u_S)
 *                       + ey_n (u_P - u_N)] / h^2 - [ey_n X_n - ey_s X_s] / h^2,
 *   X_n = h dv/dx on the north face = (v_NE + v_E - v_NW - v_W) / 4,
 * and symmetrically for v (2 ey on y-faces, ex on x-faces, Y_e = h du/dy on the east face).
 * Face viscosities are the means of the two adjacent cells (the mixture rule is in
 * rheology.c). Boundary faces: a Dirichlet (no-slip) face adds 2 k u_P / h^2 to the diagonal
 * (value 0 half a cell away, k the face coefficient), a Neumann (outflow, free top) face
 * nothing; the cross term is dropped on non-periodic boundary faces (exact on a no-slip wall,
 * where the tangential derivative of the wall velocity vanishes; on open faces it sets the
 * tangential stress to eta du_t/dn, the zero-gradient condition).
 *
 * Smoother: red-black Gauss–Seidel on u with the current v in the cross terms, then on v with
 * the new u (reverse order for post-smoothing): the coupled relaxation of Basilisk. Coarse
 * levels: face viscosities and c0 restricted by averaging. */
#include <string.h>

#include "continuum/continuum_internal.h"
#include "siloflow/assert.h"

sf_status sf_viscous_init(sf_viscous *v, sf_mg *mg, sf_arena *arena, sf_error *err) {
  v->mg = mg;
  for (int l = 0; l < sf_mg_level_count(mg); l++) {
    const sf_mg_level *L = sf_mg_get_level(mg, l);
    size_t nfx = (size_t)(L->nx + 1) * (size_t)L->ny, nfy = (size_t)L->nx * (size_t)(L->ny + 1);
    sf_visc_level *V = &v->lev[l];
    V->ex = sf_arena_doubles(arena, nfx);
    V->mx = sf_arena_doubles(arena, nfx);
    V->ey = sf_arena_doubles(arena, nfy);
    V->my = sf_arena_doubles(arena, nfy);
    V->c0 = sf_arena_doubles(arena, L->plane);
    V->diag_u = sf_arena_doubles(arena, L->plane);
    V->diag_v = sf_arena_doubles(arena, L->plane);
    if (!V->ex || !V->mx || !V->ey || !V->my || !V->c0 || !V->diag_u || !V->diag_v)
      return sf_error_set(err, SF_ERR_NOMEM, "viscous solver: out of memory");
  }
  return SF_OK;
}

static void prepare(const sf_mg_level *L, sf_visc_level *V) {
  const int nx = L->nx, ny = L->ny, st = L->stride;
  const sf_real ih2 = 1.0 / (L->h * L->h);
  for (int j = 0; j < ny; j++)
    for (int i = 0; i <= nx; i++) {
      bool boundary = (i == 0 || i == nx) && !L->periodic_x;
      V->mx[j * (nx + 1) + i] = boundary ? 0.0 : V->ex[j * (nx + 1) + i] * ih2;
    }
  for (int j = 0; j <= ny; j++)
    for (int i = 0; i < nx; i++)
      V->my[j * nx + i] = (j == 0 || j == ny) ? 0.0 : V->ey[j * nx + i] * ih2;
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t fx = (size_t)j * (nx + 1) + i, fy = (size_t)j * nx + i, c = sf_mg_index(st, i, j);
      sf_real sx = V->mx[fx] + V->mx[fx + 1], sy = V->my[fy] + V->my[fy + nx];
      sf_real du = V->c0[c] + 2.0 * sx + sy, dv = V->c0[c] + sx + 2.0 * sy;
      for (int comp = 0; comp < 2; comp++) {
        sf_real xfac = comp == 0 ? 2.0 : 1.0, yfac = comp == 0 ? 1.0 : 2.0, add = 0;
        if (!L->periodic_x) {
          if (i == 0 && L->bc[comp][SF_SIDE_LEFT][j] == SF_BC_DIRICHLET)
            add += 2.0 * xfac * V->ex[fx] * ih2;
          if (i == nx - 1 && L->bc[comp][SF_SIDE_RIGHT][j] == SF_BC_DIRICHLET)
            add += 2.0 * xfac * V->ex[fx + 1] * ih2;
        }
        if (j == 0 && L->bc[comp][SF_SIDE_BOTTOM][i] == SF_BC_DIRICHLET)
          add += 2.0 * yfac * V->ey[fy] * ih2;
        if (j == ny - 1 && L->bc[comp][SF_SIDE_TOP][i] == SF_BC_DIRICHLET)
          add += 2.0 * yfac * V->ey[fy + nx] * ih2;
        if (comp == 0)
          du += add;
        else
          dv += add;
      }
      V->diag_u[c] = du;
      V->diag_v[c] = dv;
    }
}

void sf_viscous_update(sf_viscous *v, const sf_real *eta, const sf_real *c0) {
  const sf_mg_level *L = sf_mg_get_level(v->mg, 0);
  sf_visc_level *V = &v->lev[0];
  const int nx = L->nx, ny = L->ny, st = L->stride;
  for (int j = 0; j < ny; j++) {
    const sf_real *e = eta + sf_mg_index(st, 0, j);
    for (int i = 0; i <= nx; i++) {
      sf_real a = e[i > 0 ? i - 1 : (L->periodic_x ? nx - 1 : 0)];
      sf_real b = e[i < nx ? i : (L->periodic_x ? 0 : nx - 1)];
      V->ex[j * (nx + 1) + i] = 0.5 * (a + b);
    }
  }
  for (int j = 0; j <= ny; j++) {
    const sf_real *eb = eta + sf_mg_index(st, 0, j > 0 ? j - 1 : 0);
    const sf_real *et = eta + sf_mg_index(st, 0, j < ny ? j : ny - 1);
    for (int i = 0; i < nx; i++) V->ey[j * nx + i] = 0.5 * (eb[i] + et[i]);
  }
  memcpy(V->c0, c0, sizeof(sf_real) * L->plane);
  const int n = sf_mg_level_count(v->mg);
  for (int l = 1; l < n; l++) {
    const sf_mg_level *F = sf_mg_get_level(v->mg, l - 1), *C = sf_mg_get_level(v->mg, l);
    sf_mg_restrict_xfaces(F, v->lev[l - 1].ex, C, v->lev[l].ex);
    sf_mg_restrict_yfaces(F, v->lev[l - 1].ey, C, v->lev[l].ey);
    sf_mg_restrict_cells(F, v->lev[l - 1].c0, C, v->lev[l].c0);
  }
  for (int l = 0; l < n; l++) prepare(sf_mg_get_level(v->mg, l), &v->lev[l]);
}

/* Off-diagonal part of the u row at (i, j): sum of neighbour terms + cross terms. */
static inline sf_real off_u(const sf_visc_level *V, int nx, int st, const sf_real *u,
                            const sf_real *vv, int i, int j) {
  const size_t c = sf_mg_index(st, i, j);
  const sf_real *mx = V->mx + (size_t)j * (nx + 1), *my = V->my + (size_t)j * nx;
  sf_real xn = (vv[c + st + 1] + vv[c + 1] - vv[c + st - 1] - vv[c - 1]) * 0.25;
  sf_real xs = (vv[c + 1] + vv[c - st + 1] - vv[c - 1] - vv[c - st - 1]) * 0.25;
  return 2.0 * (mx[i] * u[c - 1] + mx[i + 1] * u[c + 1]) + my[i] * u[c - st] +
         my[i + nx] * u[c + st] + my[i + nx] * xn - my[i] * xs;
}

static inline sf_real off_v(const sf_visc_level *V, int nx, int st, const sf_real *u,
                            const sf_real *vv, int i, int j) {
  const size_t c = sf_mg_index(st, i, j);
  const sf_real *mx = V->mx + (size_t)j * (nx + 1), *my = V->my + (size_t)j * nx;
  sf_real ye = (u[c + st + 1] + u[c + st] - u[c - st + 1] - u[c - st]) * 0.25;
  sf_real yw = (u[c + st] + u[c + st - 1] - u[c - st] - u[c - st - 1]) * 0.25;
  return mx[i] * vv[c - 1] + mx[i + 1] * vv[c + 1] +
         2.0 * (my[i] * vv[c - st] + my[i + nx] * vv[c + st]) + mx[i + 1] * ye - mx[i] * yw;
}

static void visc_residual(void *ctx, const sf_mg_level *L, int l, sf_real *x, const sf_real *b,
                          sf_real *r) {
  const sf_visc_level *V = &((sf_viscous *)ctx)->lev[l];
  const int nx = L->nx, ny = L->ny, st = L->stride;
  sf_real *u = x, *v = x + L->plane;
  sf_mg_fill_ghosts(L, 0, u);
  sf_mg_fill_ghosts(L, 1, v);
#pragma omp parallel for schedule(static) if (nx * ny > 4096) num_threads(L->threads)
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t c = sf_mg_index(st, i, j);
      r[c] = b[c] - (V->diag_u[c] * u[c] - off_u(V, nx, st, u, v, i, j));
      r[c + L->plane] = b[c + L->plane] - (V->diag_v[c] * v[c] - off_v(V, nx, st, u, v, i, j));
    }
}

static void sweep(const sf_mg_level *L, const sf_visc_level *V, sf_real *u, sf_real *v,
                  const sf_real *b, int comp, int colour) {
  const int nx = L->nx, ny = L->ny, st = L->stride;
  /* ghosts of both: the component's own (periodic wrap) and the other's (cross terms) */
  sf_mg_fill_ghosts(L, 0, u);
  sf_mg_fill_ghosts(L, 1, v);
  if (comp == 0) {
#pragma omp parallel for schedule(static) if (nx * ny > 4096) num_threads(L->threads)
    for (int j = 0; j < ny; j++)
      for (int i = (j + colour) & 1; i < nx; i += 2) {
        size_t c = sf_mg_index(st, i, j);
        u[c] = (b[c] + off_u(V, nx, st, u, v, i, j)) / V->diag_u[c];
      }
  } else {
    const sf_real *bv = b + L->plane;
#pragma omp parallel for schedule(static) if (nx * ny > 4096) num_threads(L->threads)
    for (int j = 0; j < ny; j++)
      for (int i = (j + colour) & 1; i < nx; i += 2) {
        size_t c = sf_mg_index(st, i, j);
        v[c] = (bv[c] + off_v(V, nx, st, u, v, i, j)) / V->diag_v[c];
      }
  }
}

static void visc_relax(void *ctx, const sf_mg_level *L, int l, sf_real *x, const sf_real *b,
                       bool reverse) {
  const sf_visc_level *V = &((sf_viscous *)ctx)->lev[l];
  sf_real *u = x, *v = x + L->plane;
  if (!reverse) {
    sweep(L, V, u, v, b, 0, 0);
    sweep(L, V, u, v, b, 0, 1);
    sweep(L, V, u, v, b, 1, 0);
    sweep(L, V, u, v, b, 1, 1);
  } else {
    sweep(L, V, u, v, b, 1, 1);
    sweep(L, V, u, v, b, 1, 0);
    sweep(L, V, u, v, b, 0, 1);
    sweep(L, V, u, v, b, 0, 0);
  }
}

sf_mg_operator sf_viscous_operator(sf_viscous *v) {
  sf_mg_operator op = {v, visc_residual, visc_relax};
  return op;
}
