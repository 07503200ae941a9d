/* diffusion.c — the scalar operator A x = c0 x - div(a grad x) for the multigrid driver.
 *
 * Five-point finite volumes on square cells: (A x)_P = c0_P x_P + sum_faces a_f (x_P - x_N)/h^2,
 * with the neighbour N across interior faces (or across the periodic seam) and, on a
 * Dirichlet boundary face (value 0 half a cell from the centre), a_f (x_P - 0)/(h^2/2).
 * Second order for smooth a (standard result for the cell-centred 5-point scheme; the
 * Dirichlet closure is second order in the solution although first order locally).
 *
 * Coarse levels: faces restricted by averaging the two fine faces they cover, c0 by averaging
 * the 4 children (as Basilisk's poisson.h restricts alpha and lambda). Smoother: red-black
 * Gauss–Seidel, colours in reverse order for post-smoothing (a symmetric cycle). */
#include <math.h>
#include <string.h>

#include "siloflow/assert.h"
#include "siloflow/multigrid.h"

typedef struct diff_level {
  sf_real *ax, *ay, *c0; /* coefficients */
  sf_real *cx, *cy;      /* drift coefficients on faces (NULL without sf_diffusion_enable_drift) */
  sf_real *dd, *ew, *ee, *es, *en; /* drift's diagonal and neighbour weights (cells) */
  sf_real *wx, *wy;         /* off-diagonal weights / h^2 (zero on non-periodic boundary faces) */
  sf_real *diag, *inv_diag; /* diagonal and its inverse (ghosted cell layout) */
} diff_level;

struct sf_diffusion {
  sf_mg *mg;
  bool drift; /* the drift term is enabled and on */
  diff_level lev[SF_MG_MAX_LEVELS];
};

sf_status sf_diffusion_create(sf_mg *mg, sf_arena *arena, sf_diffusion **out, sf_error *err) {
  *out = NULL;
  SF_ASSERT(sf_mg_ncomp(mg) == 1);
  sf_diffusion *d = sf_arena_alloc_zeroed(arena, sizeof *d); /* drift off, no drift arrays */
  if (!d) return sf_error_set(err, SF_ERR_NOMEM, "diffusion: out of memory");
  d->mg = mg;
  for (int l = 0; l < sf_mg_level_count(mg); l++) {
    const sf_mg_level *L = sf_mg_get_level(mg, l);
    size_t nfx = (size_t)(L->nx + 1) * (size_t)L->ny, nfy = (size_t)L->nx * (size_t)(L->ny + 1);
    diff_level *D = &d->lev[l];
    D->ax = sf_arena_doubles(arena, nfx);
    D->wx = sf_arena_doubles(arena, nfx);
    D->ay = sf_arena_doubles(arena, nfy);
    D->wy = sf_arena_doubles(arena, nfy);
    D->c0 = sf_arena_doubles_zeroed(arena, L->plane); /* zero unless set: Poisson */
    D->inv_diag = sf_arena_doubles(arena, L->plane);
    D->diag = sf_arena_doubles(arena, L->plane);
    if (!D->ax || !D->wx || !D->ay || !D->wy || !D->c0 || !D->inv_diag || !D->diag)
      return sf_error_set(err, SF_ERR_NOMEM, "diffusion: out of memory");
  }
  *out = d;
  return SF_OK;
}

sf_status sf_diffusion_enable_drift(sf_diffusion *d, sf_arena *arena, sf_error *err) {
  for (int l = 0; l < sf_mg_level_count(d->mg); l++) {
    const sf_mg_level *L = sf_mg_get_level(d->mg, l);
    size_t nfx = (size_t)(L->nx + 1) * (size_t)L->ny, nfy = (size_t)L->nx * (size_t)(L->ny + 1);
    diff_level *D = &d->lev[l];
    D->cx = sf_arena_doubles(arena, nfx);
    D->cy = sf_arena_doubles(arena, nfy);
    sf_real **cell[] = {&D->dd, &D->ew, &D->ee, &D->es, &D->en};
    for (size_t k = 0; k < sizeof cell / sizeof cell[0]; k++) {
      *cell[k] = sf_arena_doubles(arena, L->plane);
      if (!*cell[k]) return sf_error_set(err, SF_ERR_NOMEM, "diffusion: out of memory");
    }
    if (!D->cx || !D->cy) return sf_error_set(err, SF_ERR_NOMEM, "diffusion: out of memory");
  }
  return SF_OK;
}

sf_real *sf_diffusion_cx(sf_diffusion *d) {
  return d->lev[0].cx;
}
sf_real *sf_diffusion_cy(sf_diffusion *d) {
  return d->lev[0].cy;
}
void sf_diffusion_set_drift(sf_diffusion *d, bool on) {
  d->drift = on && d->lev[0].cx;
}

sf_real *sf_diffusion_ax(sf_diffusion *d) {
  return d->lev[0].ax;
}
sf_real *sf_diffusion_ay(sf_diffusion *d) {
  return d->lev[0].ay;
}
sf_real *sf_diffusion_c0(sf_diffusion *d) {
  return d->lev[0].c0;
}

static void prepare_level(const sf_mg_level *L, diff_level *D) {
  const int nx = L->nx, ny = L->ny, st = L->stride;
  const sf_real ih2 = 1.0 / (L->h * L->h);
  const unsigned char *bl = L->bc[0][SF_SIDE_LEFT], *br = L->bc[0][SF_SIDE_RIGHT];
  const unsigned char *bb = L->bc[0][SF_SIDE_BOTTOM], *bt = L->bc[0][SF_SIDE_TOP];
  for (int j = 0; j < ny; j++)
    for (int i = 0; i <= nx; i++) {
      bool boundary = (i == 0 || i == nx) && !L->periodic_x;
      D->wx[j * (nx + 1) + i] = boundary ? 0.0 : D->ax[j * (nx + 1) + i] * ih2;
    }
  for (int j = 0; j <= ny; j++)
    for (int i = 0; i < nx; i++) {
      bool boundary = j == 0 || j == ny;
      D->wy[j * nx + i] = boundary ? 0.0 : D->ay[j * nx + i] * ih2;
    }
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t fx = (size_t)j * (nx + 1) + i, fy = (size_t)j * nx + i;
      sf_real dg =
          D->c0[sf_mg_index(st, i, j)] + D->wx[fx] + D->wx[fx + 1] + D->wy[fy] + D->wy[fy + nx];
      if (!L->periodic_x) {
        if (i == 0 && bl[j] == SF_BC_DIRICHLET) dg += 2.0 * D->ax[fx] * ih2;
        if (i == nx - 1 && br[j] == SF_BC_DIRICHLET) dg += 2.0 * D->ax[fx + 1] * ih2;
      }
      if (j == 0 && bb[i] == SF_BC_DIRICHLET) dg += 2.0 * D->ay[fy] * ih2;
      if (j == ny - 1 && bt[i] == SF_BC_DIRICHLET) dg += 2.0 * D->ay[fy + nx] * ih2;
      D->diag[sf_mg_index(st, i, j)] = dg;
      D->inv_diag[sf_mg_index(st, i, j)] = dg > 0 ? 1.0 / dg : 0.0;
    }
}

void sf_diffusion_drift_weights(sf_real c, sf_real h, bool finest, sf_real *wl, sf_real *wh) {
  if (fabs(c) * h <= (finest ? 2.0 : 1.0)) {
    *wl = *wh = 0.5;
  } else {
    *wl = c > 0 ? 0.0 : 1.0;
    *wh = 1.0 - *wl;
  }
}

/* Drift part of the rows: (A x)_P += dd_P x_P - (ew x_W + ee x_E + es x_S + en x_N), from
 * -div(a c x_f) = -[F_e - F_w + F_n - F_s] / h, F_f = a_f c_f (wl x_low + wh x_high). Boundary
 * faces carry no drift (c is taken as 0 there). Then diag += dd, inv_diag updated. */
static void prepare_drift(const sf_mg_level *L, diff_level *D, bool finest) {
  const int nx = L->nx, ny = L->ny, st = L->stride;
  const sf_real h = L->h, ih = 1.0 / h;
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t c = sf_mg_index(st, i, j), qw = (size_t)j * (nx + 1) + i, qs = (size_t)j * nx + i;
      sf_real dd = 0, w[4] = {0, 0, 0, 0}; /* W, E, S, N */
      const bool bx0 = i == 0 && !L->periodic_x, bx1 = i == nx - 1 && !L->periodic_x;
      const sf_real fc[4] = {
          bx0 ? 0 : D->ax[qw] * D->cx[qw], bx1 ? 0 : D->ax[qw + 1] * D->cx[qw + 1],
          j == 0 ? 0 : D->ay[qs] * D->cy[qs], j == ny - 1 ? 0 : D->ay[qs + nx] * D->cy[qs + nx]};
      const sf_real cc[4] = {D->cx[qw], D->cx[qw + 1], D->cy[qs], D->cy[qs + nx]};
      for (int k = 0; k < 4; k++) {
        if (fc[k] == 0) continue;
        sf_real wl, wh;
        sf_diffusion_drift_weights(cc[k], h, finest, &wl, &wh);
        if (k == 0 || k == 2) { /* west / south face: P is the high side, + F / h */
          dd += fc[k] * wh * ih;
          w[k] = -fc[k] * wl * ih;
        } else { /* east / north face: P is the low side, - F / h */
          dd -= fc[k] * wl * ih;
          w[k] = fc[k] * wh * ih;
        }
      }
      D->dd[c] = dd;
      D->ew[c] = w[0];
      D->ee[c] = w[1];
      D->es[c] = w[2];
      D->en[c] = w[3];
      sf_real dg = D->diag[c] + dd;
      D->inv_diag[c] = dg > 0 ? 1.0 / dg : 0.0;
    }
}

void sf_diffusion_update(sf_diffusion *d) {
  const int n = sf_mg_level_count(d->mg);
  for (int l = 1; l < n; l++) {
    const sf_mg_level *F = sf_mg_get_level(d->mg, l - 1), *C = sf_mg_get_level(d->mg, l);
    sf_mg_restrict_xfaces(F, d->lev[l - 1].ax, C, d->lev[l].ax);
    sf_mg_restrict_yfaces(F, d->lev[l - 1].ay, C, d->lev[l].ay);
    sf_mg_restrict_cells(F, d->lev[l - 1].c0, C, d->lev[l].c0);
  }
  for (int l = 0; l < n; l++) prepare_level(sf_mg_get_level(d->mg, l), &d->lev[l]);
  if (d->drift) {
    for (int l = 1; l < n; l++) {
      const sf_mg_level *F = sf_mg_get_level(d->mg, l - 1), *C = sf_mg_get_level(d->mg, l);
      sf_mg_restrict_xfaces(F, d->lev[l - 1].cx, C, d->lev[l].cx);
      sf_mg_restrict_yfaces(F, d->lev[l - 1].cy, C, d->lev[l].cy);
    }
    for (int l = 0; l < n; l++) prepare_drift(sf_mg_get_level(d->mg, l), &d->lev[l], l == 0);
  }
}

static void periodic_ghosts(const sf_mg_level *L, sf_real *x) {
  if (!L->periodic_x) return;
  for (int j = 0; j < L->ny; j++) {
    sf_real *row = x + sf_mg_index(L->stride, 0, j);
    row[-1] = row[L->nx - 1];
    row[L->nx] = row[0];
  }
}

static void diff_residual(void *ctx, const sf_mg_level *L, int l, sf_real *x, const sf_real *b,
                          sf_real *r) {
  const diff_level *D = &((sf_diffusion *)ctx)->lev[l];
  const bool drift = ((sf_diffusion *)ctx)->drift;
  const int nx = L->nx, ny = L->ny, st = L->stride;
  periodic_ghosts(L, x);
#pragma omp parallel for schedule(static) if (nx * ny > 4096) num_threads(L->threads)
  for (int j = 0; j < ny; j++) {
    const size_t o = sf_mg_index(st, 0, j);
    const sf_real *xc = x + o, *xb = xc - st, *xt = xc + st, *bc = b + o, *dg = D->diag + o;
    const sf_real *wx = D->wx + (size_t)j * (nx + 1), *wyb = D->wy + (size_t)j * nx,
                  *wyt = wyb + nx;
    sf_real *rc = r + o;
    for (int i = 0; i < nx; i++) {
      sf_real off = wx[i] * xc[i - 1] + wx[i + 1] * xc[i + 1] + wyb[i] * xb[i] + wyt[i] * xt[i];
      rc[i] = bc[i] - (dg[i] * xc[i] - off);
    }
    if (drift) {
      const sf_real *dd = D->dd + o, *ew = D->ew + o, *ee = D->ee + o, *es = D->es + o,
                    *en = D->en + o;
      for (int i = 0; i < nx; i++)
        if (dd[i] != 0 || ew[i] != 0 || ee[i] != 0 || es[i] != 0 || en[i] != 0)
          rc[i] -= dd[i] * xc[i] -
                   (ew[i] * xc[i - 1] + ee[i] * xc[i + 1] + es[i] * xb[i] + en[i] * xt[i]);
    }
  }
}

static void diff_relax(void *ctx, const sf_mg_level *L, int l, sf_real *x, const sf_real *b,
                       bool reverse) {
  const diff_level *D = &((sf_diffusion *)ctx)->lev[l];
  const bool drift = ((sf_diffusion *)ctx)->drift;
  const int nx = L->nx, ny = L->ny, st = L->stride;
  for (int pass = 0; pass < 2; pass++) {
    const int colour = reverse ? 1 - pass : pass;
    periodic_ghosts(L, x);
#pragma omp parallel for schedule(static) if (nx * ny > 4096) num_threads(L->threads)
    for (int j = 0; j < ny; j++) {
      const size_t o = sf_mg_index(st, 0, j);
      sf_real *xc = x + o;
      const sf_real *xb = xc - st, *xt = xc + st, *bc = b + o, *id = D->inv_diag + o;
      const sf_real *wx = D->wx + (size_t)j * (nx + 1), *wyb = D->wy + (size_t)j * nx,
                    *wyt = wyb + nx;
      for (int i = (j + colour) & 1; i < nx; i += 2) {
        sf_real off = wx[i] * xc[i - 1] + wx[i + 1] * xc[i + 1] + wyb[i] * xb[i] + wyt[i] * xt[i];
        if (drift) {
          size_t q = o + (size_t)i;
          off += D->ew[q] * xc[i - 1] + D->ee[q] * xc[i + 1] + D->es[q] * xb[i] + D->en[q] * xt[i];
        }
        xc[i] = (bc[i] + off) * id[i];
      }
    }
  }
}

sf_mg_operator sf_diffusion_operator(sf_diffusion *d) {
  sf_mg_operator op = {d, diff_residual, diff_relax};
  return op;
}

void sf_diffusion_apply(sf_diffusion *d, sf_real *x, sf_real *y) {
  const sf_mg_level *L = sf_mg_get_level(d->mg, 0);
  /* y = -(0 - A x); a zero right side is y itself after clearing */
  memset(y, 0, sizeof(sf_real) * L->plane);
  diff_residual(d, L, 0, x, y, y);
  for (size_t q = 0; q < L->plane; q++) y[q] = -y[q];
}
