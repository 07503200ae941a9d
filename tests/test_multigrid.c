/* test_multigrid.c — the generic multigrid driver on manufactured solutions.
 *
 * Problems A x = c0 x - div(a grad x) = s on [0,1]^2 with exact solutions chosen to satisfy the
 * boundary conditions exactly, s evaluated analytically at cell centres, a at face centres:
 *   * Dirichlet on all sides, x = sin(pi X) sin(pi Y);
 *   * Neumann on the sides and bottom, Dirichlet on top (the silo's pressure problem),
 *     x = cos(pi X) cos(pi Y / 2);
 * with a = 1 (Poisson; and Helmholtz c0 = 10) and a = 10^(3 (X + Y)) (contrast 1e6).
 * Checks:
 *   * second order: the cell-centred 5-point scheme has an O(h^2) truncation error inside and
 *     a Dirichlet closure that keeps the solution error O(h^2), so the max error ratio between
 *     h and h/2 tends to 4; we require an observed order > 1.8 on 32/64/128 (the asymptotic
 *     range starts near 16 cells for these smooth solutions);
 *   * convergence factor of plain V(2,2)-cycles with a = 1: smoothing + coarse-grid analysis of
 *     red-black GS with bilinear prolongation predicts about 0.1 per cycle; we require < 0.2 at
 *     every resolution 32..256, and that it does not grow by more than 0.05 from 32 to 256
 *     (resolution independence);
 *   * with the 1e6 contrast, BiCGStab preconditioned by the V-cycle: factor per V-cycle < 0.3 and
 *     converged to 1e-10 within 30 V-cycles at every resolution;
 *   * the drift term, A x = c0 x - div(a (grad x + c x_f)) with a constant vector c (the
 *     pressure operator of the friction implicit in p, continuum friction.c), Dirichlet on all
 *     sides (x = 0 on the boundary, where the operator drops the drift, consistently): s =
 *     c0 u - a (lap u + kk (ux + uy)) - a (c . grad u + kk (cx + cy) u) for a = e^(kk (X + Y));
 *     central face values make it second order (order > 1.8 on 32/64/128, c h <= 1.6 at 32
 *     cells, the M-matrix range is c h <= 2), with a = 1 and with the 1e6 contrast; and
 *     BiCGStab + V-cycle converges to 1e-10 within 40 V-cycles for a drift of 150 (the thin
 *     silo's 2 mu_w / W is 50 per L) at every resolution 32..256, including 32 cells where
 *     c h = 4.7 and the finest level takes the upwind face value (coarse levels where c h > 1;
 *     measured 14 - 23 V-cycles). */
#include <math.h>
#include <omp.h>
#include <stdlib.h>

#include "sf_test.h"
#include "siloflow/arena.h"
#include "siloflow/multigrid.h"

typedef enum { BC_DIRICHLET_ALL, BC_SILO } bc_set;

typedef struct problem {
  bc_set bcs;
  sf_real contrast_log10; /* a = 10^(k (X + Y)) with k = contrast_log10 / 2 */
  sf_real c0;
  sf_real cx, cy; /* drift vector (0, 0: none) */
} problem;

static sf_real coef(const problem *p, sf_real X, sf_real Y) {
  return pow(10.0, 0.5 * p->contrast_log10 * (X + Y));
}

static void exact(const problem *p, sf_real X, sf_real Y, sf_real *u, sf_real *ux, sf_real *uy,
                  sf_real *lap) {
  const sf_real pi = 3.14159265358979323846;
  if (p->bcs == BC_DIRICHLET_ALL) {
    *u = sin(pi * X) * sin(pi * Y);
    *ux = pi * cos(pi * X) * sin(pi * Y);
    *uy = pi * sin(pi * X) * cos(pi * Y);
    *lap = -2.0 * pi * pi * *u;
  } else {
    *u = cos(pi * X) * cos(0.5 * pi * Y);
    *ux = -pi * sin(pi * X) * cos(0.5 * pi * Y);
    *uy = -0.5 * pi * cos(pi * X) * sin(0.5 * pi * Y);
    *lap = -(pi * pi + 0.25 * pi * pi) * *u;
  }
}

typedef struct result {
  sf_real error;  /* max |x - exact| */
  sf_real factor; /* mean residual reduction per V-cycle */
  int cycles;
  bool converged;
} result;

static result solve(const problem *p, int n, bool krylov) {
  result res = {0, 0, 0, false};
  sf_arena *arena = sf_arena_create(1 << 20);
  sf_real h = 1.0 / n;
  sf_mg_def def = sf_mg_default_def(n, n, h);
  sf_mg *mg = NULL;
  sf_error err;
  if (sf_mg_create(&def, arena, &mg, &err) != SF_OK) abort();
  for (int k = 0; k < n; k++) {
    sf_bc_kind side = p->bcs == BC_DIRICHLET_ALL ? SF_BC_DIRICHLET : SF_BC_NEUMANN;
    sf_mg_set_bc(mg, 0, SF_SIDE_LEFT, k, side);
    sf_mg_set_bc(mg, 0, SF_SIDE_RIGHT, k, side);
    sf_mg_set_bc(mg, 0, SF_SIDE_BOTTOM, k, side);
    sf_mg_set_bc(mg, 0, SF_SIDE_TOP, k, SF_BC_DIRICHLET);
  }
  sf_mg_update_bc(mg);
  sf_diffusion *d = NULL;
  if (sf_diffusion_create(mg, arena, &d, &err) != SF_OK) abort();
  const sf_mg_level *L = sf_mg_get_level(mg, 0);
  sf_real *ax = sf_diffusion_ax(d), *ay = sf_diffusion_ay(d), *c0 = sf_diffusion_c0(d);
  const bool drift = p->cx != 0 || p->cy != 0;
  if (drift) {
    if (sf_diffusion_enable_drift(d, arena, &err) != SF_OK) abort();
    sf_real *cxf = sf_diffusion_cx(d), *cyf = sf_diffusion_cy(d);
    for (int j = 0; j < n; j++)
      for (int i = 0; i <= n; i++) cxf[j * (n + 1) + i] = p->cx;
    for (int j = 0; j <= n; j++)
      for (int i = 0; i < n; i++) cyf[j * n + i] = p->cy;
    sf_diffusion_set_drift(d, true);
  }
  for (int j = 0; j < n; j++)
    for (int i = 0; i <= n; i++) ax[j * (n + 1) + i] = coef(p, i * h, (j + 0.5) * h);
  for (int j = 0; j <= n; j++)
    for (int i = 0; i < n; i++) ay[j * n + i] = coef(p, (i + 0.5) * h, j * h);
  /* zeroed: x is the initial guess, and the ghosts of both are read */
  sf_real *x = sf_arena_doubles_zeroed(arena, L->plane),
          *b = sf_arena_doubles_zeroed(arena, L->plane);
  const sf_real kk = 0.5 * p->contrast_log10 * log(10.0);
  for (int j = 0; j < n; j++)
    for (int i = 0; i < n; i++) {
      sf_real X = (i + 0.5) * h, Y = (j + 0.5) * h, u, ux, uy, lap;
      exact(p, X, Y, &u, &ux, &uy, &lap);
      sf_real a = coef(p, X, Y);
      c0[sf_mg_index(L->stride, i, j)] = p->c0;
      b[sf_mg_index(L->stride, i, j)] = p->c0 * u - a * (lap + kk * (ux + uy)) -
                                        a * (p->cx * ux + p->cy * uy + kk * (p->cx + p->cy) * u);
    }
  sf_diffusion_update(d);
  sf_mg_operator op = sf_diffusion_operator(d);
  sf_mg_options o = sf_mg_default_options();
  o.tolerance = 1e-10;
  o.max_cycles = krylov ? (drift ? 40 : 30) : 12;
  o.krylov = krylov;
  sf_mg_stats st;
  if (sf_mg_solve(mg, &op, x, b, &o, &st, &err) != SF_OK) abort();
  for (int j = 0; j < n; j++)
    for (int i = 0; i < n; i++) {
      sf_real u, ux, uy, lap;
      exact(p, (i + 0.5) * h, (j + 0.5) * h, &u, &ux, &uy, &lap);
      res.error = fmax(res.error, fabs(x[sf_mg_index(L->stride, i, j)] - u));
    }
  res.cycles = st.cycles;
  res.converged = st.converged;
  res.factor = pow(st.residual_final / st.residual_initial, 1.0 / st.cycles);
  sf_arena_destroy(&arena);
  return res;
}

static void check_order(sf_test *t, const problem *p, bool krylov) {
  result r[3];
  for (int k = 0; k < 3; k++) r[k] = solve(p, 32 << k, krylov);
  for (int k = 0; k < 2; k++) {
    sf_real order = log2(r[k].error / r[k + 1].error);
    printf("    n=%d err=%.3e  n=%d err=%.3e  order %.3f\n", 32 << k, r[k].error, 64 << k,
           r[k + 1].error, order);
    SF_CHECK(t, order > 1.8);
  }
}

static void poisson_second_order(sf_test *t) {
  problem p = {BC_DIRICHLET_ALL, 0.0, 0.0, 0.0, 0.0};
  check_order(t, &p, true);
  problem q = {BC_SILO, 0.0, 0.0, 0.0, 0.0};
  check_order(t, &q, true);
}

static void helmholtz_contrast_second_order(sf_test *t) {
  problem p = {BC_DIRICHLET_ALL, 6.0, 10.0, 0.0, 0.0};
  check_order(t, &p, true);
  problem q = {BC_SILO, 6.0, 0.0, 0.0, 0.0};
  check_order(t, &q, true);
}

static void vcycle_factor_bounded(sf_test *t) {
  const problem ps[2] = {{BC_DIRICHLET_ALL, 0.0, 0.0, 0.0, 0.0}, {BC_SILO, 0.0, 10.0, 0.0, 0.0}};
  for (int k = 0; k < 2; k++) {
    sf_real first = 0;
    for (int n = 32; n <= 256; n *= 2) {
      result r = solve(&ps[k], n, false);
      printf("    V-cycles, problem %d, n=%d: factor %.3f (%d cycles)\n", k, n, r.factor, r.cycles);
      SF_CHECK(t, r.factor < 0.2);
      if (n == 32) first = r.factor;
      SF_CHECK(t, r.factor < first + 0.05);
    }
  }
}

static void krylov_contrast_factor_bounded(sf_test *t) {
  const problem ps[2] = {{BC_DIRICHLET_ALL, 6.0, 0.0, 0.0, 0.0}, {BC_SILO, 6.0, 0.0, 0.0, 0.0}};
  for (int k = 0; k < 2; k++)
    for (int n = 32; n <= 256; n *= 2) {
      result r = solve(&ps[k], n, true);
      printf("    BiCGStab+V, contrast 1e6, problem %d, n=%d: factor %.3f (%d cycles)\n", k, n,
             r.factor, r.cycles);
      SF_CHECK(t, r.converged);
      SF_CHECK(t, r.factor < 0.3);
    }
}

static void drift_second_order(sf_test *t) {
  problem p = {BC_DIRICHLET_ALL, 0.0, 0.0, 20.0, -50.0};
  check_order(t, &p, true);
  problem q = {BC_DIRICHLET_ALL, 6.0, 10.0, -30.0, 40.0};
  check_order(t, &q, true);
}

static void drift_krylov_converges(sf_test *t) {
  const problem ps[2] = {{BC_DIRICHLET_ALL, 0.0, 0.0, 0.0, -150.0},
                         {BC_DIRICHLET_ALL, 6.0, 0.0, 40.0, -150.0}};
  for (int k = 0; k < 2; k++)
    for (int n = 32; n <= 256; n *= 2) {
      result r = solve(&ps[k], n, true);
      printf("    BiCGStab+V, drift (%g, %g), problem %d, n=%d: factor %.3f (%d cycles)\n",
             ps[k].cx, ps[k].cy, k, n, r.factor, r.cycles);
      SF_CHECK(t, r.converged);
    }
}

int main(int argc, char **argv) {
  omp_set_num_threads(1); /* CTest runs tests in parallel: avoid oversubscribed OpenMP barriers */
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(poisson_second_order),  SF_TEST_ENTRY(helmholtz_contrast_second_order),
      SF_TEST_ENTRY(vcycle_factor_bounded), SF_TEST_ENTRY(krylov_contrast_factor_bounded),
      SF_TEST_ENTRY(drift_second_order),    SF_TEST_ENTRY(drift_krylov_converges)};
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
