/* multigrid.c — the generic geometric multigrid driver (V-cycle, BiCGStab acceleration).
 *
 * Correction scheme on a hierarchy of uniform cell-centred grids, as Basilisk's mg_solve
 * (Popinet, poisson.h): residual on the fine level, restriction of the residual by averaging
 * the 4 children, recursive solve of the correction from zero, bilinear prolongation of the
 * correction (weights 9/16, 3/16, 3/16, 1/16 from the nearest coarse cells, ghosts from the
 * homogeneous boundary conditions), smoothing before and after. The coarsest level is solved
 * directly by LU with partial pivoting of the matrix assembled column by column from the
 * residual callback (A e_k = -r(e_k, b = 0)).
 *
 * Acceleration: right-preconditioned BiCGStab (H. A. van der Vorst, SIAM J. Sci. Stat.
 * Comput. 13, 631, 1992) with one V-cycle from a zero guess as the preconditioner, which is a
 * fixed linear operator. For strongly varying coefficients (ratios 1e6 across an interface)
 * the averaged coarse operators represent the fine one poorly near the interface; the few
 * modes the V-cycle misses are exactly what the Krylov iteration removes (Oosterlee &
 * Washio 1998; Tatebe 1993), which keeps the iteration count nearly independent of contrast
 * and resolution. */
#include "siloflow/multigrid.h"

#include <math.h>
#include <omp.h>
#include <string.h>

#include "siloflow/assert.h"

/* BiCGStab vectors on the finest level. */
enum { V_R, V_R0, V_P, V_V, V_S, V_T, V_PH, V_SH, V_ZERO, V_COUNT };

struct sf_mg {
  int nlevels, ncomp;
  sf_mg_level lev[SF_MG_MAX_LEVELS];
  sf_real *kv[V_COUNT]; /* Krylov vectors (ncomp planes of level 0) */
  sf_real *rowsum;      /* ncomp * ny0 partial sums */
  /* dense coarse solve */
  int ncoarse;        /* unknowns on the coarsest level */
  sf_real *dense;     /* ncoarse^2, LU factors after factorisation */
  int *perm;          /* row permutation */
  sf_real *dense_rhs; /* ncoarse */
  bool factored;
};

sf_mg_def sf_mg_default_def(int nx, int ny, sf_real h) {
  sf_mg_def d = {.nx = nx,
                 .ny = ny,
                 .h = h,
                 .ncomp = 1,
                 .periodic_x = false,
                 .max_coarse_unknowns = 128,
                 .threads = 0};
  return d;
}

sf_mg_options sf_mg_default_options(void) {
  sf_mg_options o = {1e-6, 0.0, 50, 2, 2, true, NULL};
  return o;
}

int sf_mg_level_count(const sf_mg *mg) {
  return mg->nlevels;
}
const sf_mg_level *sf_mg_get_level(const sf_mg *mg, int l) {
  SF_ASSERT(l >= 0 && l < mg->nlevels);
  return &mg->lev[l];
}
int sf_mg_ncomp(const sf_mg *mg) {
  return mg->ncomp;
}

static sf_status level_alloc(sf_mg_level *L, int ncomp, sf_arena *arena, sf_error *err) {
  L->stride = L->nx + 2 * SF_MG_GHOSTS;
  L->plane = (size_t)L->stride * (size_t)(L->ny + 2 * SF_MG_GHOSTS);
  size_t n = L->plane * (size_t)ncomp;
  L->x = sf_arena_doubles(arena, n);
  L->b = sf_arena_doubles(arena, n);
  L->r = sf_arena_doubles(arena, n);
  if (!L->x || !L->b || !L->r) return sf_error_set(err, SF_ERR_NOMEM, "multigrid: out of memory");
  for (int c = 0; c < ncomp; c++) {
    L->bc[c][SF_SIDE_LEFT] = sf_arena_alloc(arena, (size_t)L->ny);
    L->bc[c][SF_SIDE_RIGHT] = sf_arena_alloc(arena, (size_t)L->ny);
    L->bc[c][SF_SIDE_BOTTOM] = sf_arena_alloc(arena, (size_t)L->nx);
    L->bc[c][SF_SIDE_TOP] = sf_arena_alloc(arena, (size_t)L->nx);
    for (int s = 0; s < SF_SIDE_COUNT; s++)
      if (!L->bc[c][s]) return sf_error_set(err, SF_ERR_NOMEM, "multigrid: out of memory");
  }
  return SF_OK;
}

sf_status sf_mg_create(const sf_mg_def *def, sf_arena *arena, sf_mg **out, sf_error *err) {
  *out = NULL;
  if (def->nx < 1 || def->ny < 1 || !(def->h > 0) || def->ncomp < 1 ||
      def->ncomp > SF_MG_MAX_COMPONENTS)
    return sf_error_set(err, SF_ERR_INPUT, "multigrid: bad grid %d x %d, h %g, %d components",
                        def->nx, def->ny, def->h, def->ncomp);
  sf_mg *mg = sf_arena_alloc_zeroed(arena, sizeof *mg); /* dense == NULL unless allocated */
  if (!mg) return sf_error_set(err, SF_ERR_NOMEM, "multigrid: out of memory");
  mg->ncomp = def->ncomp;
  int maxc = def->max_coarse_unknowns > 0 ? def->max_coarse_unknowns : 128;
  int nx = def->nx, ny = def->ny;
  sf_real h = def->h;
  int n = 0;
  for (;;) {
    sf_mg_level *L = &mg->lev[n];
    L->nx = nx;
    L->ny = ny;
    L->h = h;
    L->periodic_x = def->periodic_x;
    L->threads = def->threads > 0 ? def->threads : omp_get_max_threads();
    sf_status s = level_alloc(L, def->ncomp, arena, err);
    if (s != SF_OK) return s;
    n++;
    if (n == SF_MG_MAX_LEVELS || nx % 2 || ny % 2 || nx * ny * def->ncomp <= maxc) break;
    nx /= 2;
    ny /= 2;
    h *= 2;
  }
  mg->nlevels = n;
  const sf_mg_level *C = &mg->lev[n - 1];
  mg->ncoarse = C->nx * C->ny * def->ncomp;
  if (mg->ncoarse <= 4 * maxc) {
    mg->dense = sf_arena_doubles(arena, (size_t)mg->ncoarse * (size_t)mg->ncoarse);
    mg->perm = sf_arena_alloc(arena, sizeof(int) * (size_t)mg->ncoarse);
    mg->dense_rhs = sf_arena_doubles(arena, (size_t)mg->ncoarse);
    if (!mg->dense || !mg->perm || !mg->dense_rhs)
      return sf_error_set(err, SF_ERR_NOMEM, "multigrid: out of memory");
  }
  size_t n0 = mg->lev[0].plane * (size_t)def->ncomp;
  for (int k = 0; k < V_COUNT; k++) {
    /* zeroed: V_ZERO is the zero right side, and the whole-plane updates of BiCGStab read the
     * ghost values of the others, which nothing else writes */
    mg->kv[k] = sf_arena_doubles_zeroed(arena, n0);
    if (!mg->kv[k]) return sf_error_set(err, SF_ERR_NOMEM, "multigrid: out of memory");
  }
  mg->rowsum = sf_arena_doubles(arena, (size_t)def->ncomp * (size_t)def->ny);
  if (!mg->rowsum) return sf_error_set(err, SF_ERR_NOMEM, "multigrid: out of memory");
  *out = mg;
  return SF_OK;
}

void sf_mg_set_bc(sf_mg *mg, int c, sf_side side, int k, sf_bc_kind kind) {
  sf_mg_level *L = &mg->lev[0];
  SF_ASSERT(c >= 0 && c < mg->ncomp);
  SF_ASSERT(k >= 0 && k < ((side == SF_SIDE_LEFT || side == SF_SIDE_RIGHT) ? L->ny : L->nx));
  L->bc[c][side][k] = (unsigned char)kind;
}

void sf_mg_update_bc(sf_mg *mg) {
  for (int l = 1; l < mg->nlevels; l++) {
    const sf_mg_level *F = &mg->lev[l - 1];
    sf_mg_level *C = &mg->lev[l];
    for (int c = 0; c < mg->ncomp; c++)
      for (int s = 0; s < SF_SIDE_COUNT; s++) {
        int n = (s == SF_SIDE_LEFT || s == SF_SIDE_RIGHT) ? C->ny : C->nx;
        for (int k = 0; k < n; k++) {
          bool dir =
              F->bc[c][s][2 * k] == SF_BC_DIRICHLET || F->bc[c][s][2 * k + 1] == SF_BC_DIRICHLET;
          C->bc[c][s][k] = dir ? SF_BC_DIRICHLET : SF_BC_NEUMANN;
        }
      }
  }
  mg->factored = false;
}

/* ---- Ghosts, transfers, norms ---- */

void sf_mg_fill_ghosts(const sf_mg_level *L, int c, sf_real *x) {
  const int nx = L->nx, ny = L->ny, st = L->stride;
  const unsigned char *bl = L->bc[c][SF_SIDE_LEFT], *br = L->bc[c][SF_SIDE_RIGHT];
  const unsigned char *bb = L->bc[c][SF_SIDE_BOTTOM], *bt = L->bc[c][SF_SIDE_TOP];
  for (int j = 0; j < ny; j++) {
    sf_real *row = x + sf_mg_index(st, 0, j);
    if (L->periodic_x) {
      row[-1] = row[nx - 1];
      row[-2] = row[nx - 2 >= 0 ? nx - 2 : nx - 1];
      row[nx] = row[0];
      row[nx + 1] = row[nx > 1 ? 1 : 0];
    } else {
      sf_real sl = bl[j] == SF_BC_DIRICHLET ? -1.0 : 1.0;
      sf_real sr = br[j] == SF_BC_DIRICHLET ? -1.0 : 1.0;
      row[-1] = sl * row[0];
      row[-2] = sl * row[nx > 1 ? 1 : 0];
      row[nx] = sr * row[nx - 1];
      row[nx + 1] = sr * row[nx > 1 ? nx - 2 : 0];
    }
  }
  for (int i = -2; i < nx + 2; i++) {
    int ic = i < 0 ? 0 : (i >= nx ? nx - 1 : i); /* corners take the side's condition */
    sf_real sb = bb[ic] == SF_BC_DIRICHLET ? -1.0 : 1.0;
    sf_real stp = bt[ic] == SF_BC_DIRICHLET ? -1.0 : 1.0;
    x[sf_mg_index(st, i, -1)] = sb * x[sf_mg_index(st, i, 0)];
    x[sf_mg_index(st, i, -2)] = sb * x[sf_mg_index(st, i, ny > 1 ? 1 : 0)];
    x[sf_mg_index(st, i, ny)] = stp * x[sf_mg_index(st, i, ny - 1)];
    x[sf_mg_index(st, i, ny + 1)] = stp * x[sf_mg_index(st, i, ny > 1 ? ny - 2 : 0)];
  }
}

void sf_mg_restrict_cells(const sf_mg_level *F, const sf_real *xf, const sf_mg_level *C,
                          sf_real *xc) {
  const int fs = F->stride, cs = C->stride;
#pragma omp parallel for schedule(static) if (C->nx * C->ny > 8192) num_threads(C->threads)
  for (int j = 0; j < C->ny; j++) {
    const sf_real *r0 = xf + sf_mg_index(fs, 0, 2 * j), *r1 = xf + sf_mg_index(fs, 0, 2 * j + 1);
    sf_real *out = xc + sf_mg_index(cs, 0, j);
    for (int i = 0; i < C->nx; i++)
      out[i] = 0.25 * (r0[2 * i] + r0[2 * i + 1] + r1[2 * i] + r1[2 * i + 1]);
  }
}

void sf_mg_restrict_xfaces(const sf_mg_level *F, const sf_real *af, const sf_mg_level *C,
                           sf_real *ac) {
  const int fn = F->nx + 1, cn = C->nx + 1;
  for (int j = 0; j < C->ny; j++)
    for (int i = 0; i <= C->nx; i++)
      ac[j * cn + i] = 0.5 * (af[(2 * j) * fn + 2 * i] + af[(2 * j + 1) * fn + 2 * i]);
}

void sf_mg_restrict_yfaces(const sf_mg_level *F, const sf_real *af, const sf_mg_level *C,
                           sf_real *ac) {
  const int fn = F->nx, cn = C->nx;
  for (int j = 0; j <= C->ny; j++)
    for (int i = 0; i < C->nx; i++)
      ac[j * cn + i] = 0.5 * (af[(2 * j) * fn + 2 * i] + af[(2 * j) * fn + 2 * i + 1]);
}

sf_real sf_mg_dot(sf_mg *mg, int l, const sf_real *x, const sf_real *y) {
  const sf_mg_level *L = &mg->lev[l];
  const int nx = L->nx, ny = L->ny, nc = mg->ncomp;
  sf_real *rs = mg->rowsum;
#pragma omp parallel for schedule(static) if (nx * ny > 8192) num_threads(L->threads)
  for (int cj = 0; cj < nc * ny; cj++) {
    int c = cj / ny, j = cj % ny;
    size_t o = (size_t)c * L->plane + sf_mg_index(L->stride, 0, j);
    sf_real s = 0;
    for (int i = 0; i < nx; i++) s += x[o + i] * y[o + i];
    rs[cj] = s;
  }
  sf_real s = 0;
  for (int cj = 0; cj < nc * ny; cj++) s += rs[cj];
  return s;
}

sf_real sf_mg_norm_max(const sf_mg *mg, int l, const sf_real *x) {
  const sf_mg_level *L = &mg->lev[l];
  sf_real m = 0;
  bool nan = false;
  for (int c = 0; c < mg->ncomp; c++)
    for (int j = 0; j < L->ny; j++) {
      const sf_real *row = x + (size_t)c * L->plane + sf_mg_index(L->stride, 0, j);
      for (int i = 0; i < L->nx; i++) {
        sf_real a = fabs(row[i]);
        nan |= a != a;
        m = a > m ? a : m;
      }
    }
  return nan ? NAN : m;
}

/* max |w x| (w NULL: max |x|) on level 0 */
static sf_real norm_w(const sf_mg *mg, const sf_real *w, const sf_real *x) {
  if (!w) return sf_mg_norm_max(mg, 0, x);
  const sf_mg_level *L = &mg->lev[0];
  sf_real m = 0;
  bool nan = false;
  for (int c = 0; c < mg->ncomp; c++)
    for (int j = 0; j < L->ny; j++) {
      size_t o = (size_t)c * L->plane + sf_mg_index(L->stride, 0, j);
      for (int i = 0; i < L->nx; i++) {
        sf_real a = fabs(w[o + i] * x[o + i]);
        nan |= a != a;
        m = a > m ? a : m;
      }
    }
  return nan ? NAN : m;
}

/* x_fine += bilinear interpolation of the coarse correction xc (ghosts filled here). */
static void prolong_add(sf_mg *mg, int lc, sf_real *xc, sf_real *xf) {
  const sf_mg_level *C = &mg->lev[lc], *F = &mg->lev[lc - 1];
  for (int c = 0; c < mg->ncomp; c++) {
    sf_real *pc = xc + (size_t)c * C->plane, *pf = xf + (size_t)c * F->plane;
    sf_mg_fill_ghosts(C, c, pc);
    const int cs = C->stride, fs = F->stride;
#pragma omp parallel for schedule(static) if (C->nx * C->ny > 4096) num_threads(C->threads)
    for (int j = 0; j < C->ny; j++) {
      const sf_real *m0 = pc + sf_mg_index(cs, 0, j);
      const sf_real *mb = m0 - cs, *mt = m0 + cs;
      sf_real *f0 = pf + sf_mg_index(fs, 0, 2 * j), *f1 = f0 + fs;
      for (int i = 0; i < C->nx; i++) {
        sf_real c0 = 9.0 * m0[i];
        f0[2 * i] += (c0 + 3.0 * (m0[i - 1] + mb[i]) + mb[i - 1]) * (1.0 / 16.0);
        f0[2 * i + 1] += (c0 + 3.0 * (m0[i + 1] + mb[i]) + mb[i + 1]) * (1.0 / 16.0);
        f1[2 * i] += (c0 + 3.0 * (m0[i - 1] + mt[i]) + mt[i - 1]) * (1.0 / 16.0);
        f1[2 * i + 1] += (c0 + 3.0 * (m0[i + 1] + mt[i]) + mt[i + 1]) * (1.0 / 16.0);
      }
    }
  }
}

static void zero_planes(const sf_mg_level *L, int ncomp, sf_real *x) {
  memset(x, 0, sizeof(sf_real) * L->plane * (size_t)ncomp);
}

/* ---- Dense coarsest solve ---- */

static size_t coarse_offset(const sf_mg_level *C, int k) {
  int n = C->nx * C->ny, c = k / n, ij = k % n;
  return (size_t)c * C->plane + sf_mg_index(C->stride, ij % C->nx, ij / C->nx);
}

static void coarse_factor(sf_mg *mg, const sf_mg_operator *op) {
  const int l = mg->nlevels - 1, n = mg->ncoarse;
  sf_mg_level *C = &mg->lev[l];
  sf_real *A = mg->dense;
  /* Column k of A is -r(e_k) with b = 0; e_k in C->x (restored to zero by the caller), the
   * never-written zero vector as b, C->r as output (C->b holds the right side: keep it). */
  const sf_real *zero = mg->kv[V_ZERO];
  for (int k = 0; k < n; k++) {
    zero_planes(C, mg->ncomp, C->x);
    C->x[coarse_offset(C, k)] = 1.0;
    op->residual(op->ctx, C, l, C->x, zero, C->r);
    for (int m = 0; m < n; m++) A[(size_t)m * n + k] = -C->r[coarse_offset(C, m)];
  }
  sf_real scale = 0;
  for (size_t q = 0; q < (size_t)n * n; q++) scale = fmax(scale, fabs(A[q]));
  for (int k = 0; k < n; k++) mg->perm[k] = k;
  for (int k = 0; k < n; k++) {
    int p = k;
    for (int m = k + 1; m < n; m++)
      if (fabs(A[(size_t)m * n + k]) > fabs(A[(size_t)p * n + k])) p = m;
    if (p != k) {
      for (int q = 0; q < n; q++) {
        sf_real t = A[(size_t)k * n + q];
        A[(size_t)k * n + q] = A[(size_t)p * n + q];
        A[(size_t)p * n + q] = t;
      }
      int t = mg->perm[k];
      mg->perm[k] = mg->perm[p];
      mg->perm[p] = t;
    }
    sf_real piv = A[(size_t)k * n + k];
    if (fabs(piv) <= 1e-12 * scale) {
      /* Null pivot (singular pure-Neumann problem): pin this unknown. */
      A[(size_t)k * n + k] = piv = scale > 0 ? scale : 1.0;
    }
    for (int m = k + 1; m < n; m++) {
      sf_real f = A[(size_t)m * n + k] / piv;
      A[(size_t)m * n + k] = f;
      if (f != 0)
        for (int q = k + 1; q < n; q++) A[(size_t)m * n + q] -= f * A[(size_t)k * n + q];
    }
  }
  mg->factored = true;
}

static void coarse_solve(sf_mg *mg, const sf_mg_operator *op) {
  const int l = mg->nlevels - 1, n = mg->ncoarse;
  sf_mg_level *C = &mg->lev[l];
  if (!mg->dense) { /* too large for a dense solve: many smoothing sweeps */
    zero_planes(C, mg->ncomp, C->x);
    for (int s = 0; s < 50; s++) op->relax(op->ctx, C, l, C->x, C->b, s % 2 == 1);
    return;
  }
  if (!mg->factored) coarse_factor(mg, op);
  const sf_real *A = mg->dense;
  sf_real *y = mg->dense_rhs;
  for (int k = 0; k < n; k++) y[k] = C->b[coarse_offset(C, mg->perm[k])];
  for (int k = 0; k < n; k++)
    for (int q = 0; q < k; q++) y[k] -= A[(size_t)k * n + q] * y[q];
  for (int k = n - 1; k >= 0; k--) {
    for (int q = k + 1; q < n; q++) y[k] -= A[(size_t)k * n + q] * y[q];
    y[k] /= A[(size_t)k * n + k];
  }
  zero_planes(C, mg->ncomp, C->x);
  for (int k = 0; k < n; k++) C->x[coarse_offset(C, k)] = y[k];
}

/* ---- The cycle ---- */

/* One V-cycle on level l for lev[l].x with right side lev[l].b (level 0 uses x0, b0). */
static void vcycle(sf_mg *mg, const sf_mg_operator *op, const sf_mg_options *o, int l, sf_real *x,
                   const sf_real *b) {
  if (l == mg->nlevels - 1) {
    sf_mg_level *C = &mg->lev[l];
    if (b != C->b) memcpy(C->b, b, sizeof(sf_real) * C->plane * (size_t)mg->ncomp);
    coarse_solve(mg, op);
    memcpy(x, C->x, sizeof(sf_real) * C->plane * (size_t)mg->ncomp);
    return;
  }
  sf_mg_level *L = &mg->lev[l], *C = &mg->lev[l + 1];
  for (int s = 0; s < o->pre_sweeps; s++) op->relax(op->ctx, L, l, x, b, false);
  op->residual(op->ctx, L, l, x, b, L->r);
  for (int c = 0; c < mg->ncomp; c++)
    sf_mg_restrict_cells(L, L->r + (size_t)c * L->plane, C, C->b + (size_t)c * C->plane);
  zero_planes(C, mg->ncomp, C->x);
  vcycle(mg, op, o, l + 1, C->x, C->b);
  prolong_add(mg, l + 1, C->x, x);
  for (int s = 0; s < o->post_sweeps; s++) op->relax(op->ctx, L, l, x, b, true);
}

/* z = M^-1 r: one V-cycle from zero. */
static void precondition(sf_mg *mg, const sf_mg_operator *op, const sf_mg_options *o,
                         const sf_real *r, sf_real *z) {
  zero_planes(&mg->lev[0], mg->ncomp, z);
  vcycle(mg, op, o, 0, z, r);
}

/* y = A x = -(0 - A x) */
static void apply(sf_mg *mg, const sf_mg_operator *op, sf_real *x, sf_real *y, sf_real *zero) {
  const sf_mg_level *L = &mg->lev[0];
  op->residual(op->ctx, L, 0, x, zero, y);
  size_t n = L->plane * (size_t)mg->ncomp;
  for (size_t q = 0; q < n; q++) y[q] = -y[q];
}

/* y += a x over all values (ghosts included; they are overwritten before use anyway). */
static void axpy(int threads, size_t n, sf_real a, const sf_real *x, sf_real *y) {
#pragma omp parallel for schedule(static) if (n > 16384) num_threads(threads)
  for (size_t q = 0; q < n; q++) y[q] += a * x[q];
}

sf_status sf_mg_solve(sf_mg *mg, const sf_mg_operator *op, sf_real *x, const sf_real *b,
                      const sf_mg_options *opt, sf_mg_stats *st, sf_error *err) {
  sf_mg_options o = opt ? *opt : sf_mg_default_options();
  sf_mg_level *L = &mg->lev[0];
  const size_t n = L->plane * (size_t)mg->ncomp;
  const int threads = L->threads;
  mg->factored = false; /* coefficients may have changed since the last solve */
  sf_mg_stats s = {0, 0, 0, false};
  sf_real *r = mg->kv[V_R];
  op->residual(op->ctx, L, 0, x, b, r);
  sf_real bnorm = norm_w(mg, o.weight, b);
  sf_real rn = norm_w(mg, o.weight, r);
  s.residual_initial = s.residual_final = rn;
  if (!(rn == rn) || !(bnorm == bnorm)) {
    if (st) *st = s;
    return sf_error_set(err, SF_ERR_NUMERIC, "multigrid: NaN in the right-hand side or guess");
  }
  const sf_real target = fmax(o.tolerance * bnorm, o.abs_tolerance);
  if (rn <= target) {
    s.converged = true;
    if (st) *st = s;
    return SF_OK;
  }
  if (!o.krylov) {
    /* Plain V-cycles on the full equation. */
    while (s.cycles < o.max_cycles) {
      /* the cycle's work arrays on level 0 are L->r; x and b are the caller's */
      vcycle(mg, op, &o, 0, x, b);
      s.cycles++;
      op->residual(op->ctx, L, 0, x, b, r);
      rn = norm_w(mg, o.weight, r);
      if (!(rn == rn)) {
        s.residual_final = rn;
        if (st) *st = s;
        return sf_error_set(err, SF_ERR_NUMERIC, "multigrid: NaN after %d cycles", s.cycles);
      }
      if (rn <= target) {
        s.converged = true;
        break;
      }
    }
    s.residual_final = rn;
    if (st) *st = s;
    return SF_OK;
  }
  /* BiCGStab, right preconditioned. */
  sf_real *r0 = mg->kv[V_R0], *p = mg->kv[V_P], *v = mg->kv[V_V], *sv = mg->kv[V_S];
  sf_real *t = mg->kv[V_T], *ph = mg->kv[V_PH], *sh = mg->kv[V_SH];
  sf_real *zero = mg->kv[V_ZERO]; /* the zero right side for apply(), never written */
  memcpy(r0, r, sizeof(sf_real) * n);
  memset(p, 0, sizeof(sf_real) * n);
  memset(v, 0, sizeof(sf_real) * n);
  sf_real rho = 1, alpha = 1, omega = 1;
  int restarts = 0;
  while (s.cycles < o.max_cycles) {
    sf_real rho1 = sf_mg_dot(mg, 0, r0, r);
    if (rho1 == 0 || !(rho1 == rho1)) {
      if (restarts++ > 3 || !(rho1 == rho1)) break;
      memcpy(r0, r, sizeof(sf_real) * n); /* breakdown: restart with the current residual */
      memset(p, 0, sizeof(sf_real) * n);
      memset(v, 0, sizeof(sf_real) * n);
      rho = alpha = omega = 1;
      continue;
    }
    sf_real beta = (rho1 / rho) * (alpha / omega);
    rho = rho1;
#pragma omp parallel for schedule(static) if (n > 16384) num_threads(threads)
    for (size_t q = 0; q < n; q++) p[q] = r[q] + beta * (p[q] - omega * v[q]);
    precondition(mg, op, &o, p, ph);
    s.cycles++;
    apply(mg, op, ph, v, zero);
    sf_real r0v = sf_mg_dot(mg, 0, r0, v);
    if (r0v == 0 || !(r0v == r0v)) break;
    alpha = rho / r0v;
#pragma omp parallel for schedule(static) if (n > 16384) num_threads(threads)
    for (size_t q = 0; q < n; q++) sv[q] = r[q] - alpha * v[q];
    sf_real sn = norm_w(mg, o.weight, sv);
    if (sn <= target) {
      axpy(threads, n, alpha, ph, x);
      rn = sn;
      break;
    }
    precondition(mg, op, &o, sv, sh);
    s.cycles++;
    apply(mg, op, sh, t, zero);
    sf_real tt = sf_mg_dot(mg, 0, t, t);
    omega = tt > 0 ? sf_mg_dot(mg, 0, t, sv) / tt : 0;
#pragma omp parallel for schedule(static) if (n > 16384) num_threads(threads)
    for (size_t q = 0; q < n; q++) {
      x[q] += alpha * ph[q] + omega * sh[q];
      r[q] = sv[q] - omega * t[q];
    }
    rn = norm_w(mg, o.weight, r);
    if (!(rn == rn)) break;
    if (rn <= target) break;
    if (omega == 0) break;
  }
  /* the true residual (the recursive one drifts by round-off) */
  op->residual(op->ctx, L, 0, x, b, r);
  rn = norm_w(mg, o.weight, r);
  s.residual_final = rn;
  s.converged = rn <= target;
  if (st) *st = s;
  if (!(rn == rn))
    return sf_error_set(err, SF_ERR_NUMERIC, "multigrid: NaN after %d cycles", s.cycles);
  return SF_OK;
}
