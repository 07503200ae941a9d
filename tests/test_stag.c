/* test_stag.c — the staggered grid on PETSc (stag.h) against exact answers: manufactured
 * solutions of the variable-coefficient Poisson and viscous operators in 2D and 3D (second
 * order), plane Poiseuille (exact), duct Poiseuille against its series solution, the exact
 * projection's divergence next to an orifice, iteration counts that do not grow with the grid
 * and at density and viscosity contrasts of 1e4 and 1e7, and reproducibility. Runs on any
 * number of ranks (tests/grid.cmake runs it on 1 and on 2).
 *
 * Observed orders are checked in [1.8, 2.2] (a second-order method whose error constant
 * settles within a few percent between the grids used; the open and wall closures are first
 * order on one layer of cells, which costs no global order). */
#include <math.h>
#include <stdlib.h>

#include "sf_test.h"
#include "siloflow/stag.h"

static const double PI = 3.14159265358979323846;

/* a precise solve, so that solver error is far below discretisation error */
static const sf_stag_solver_def TIGHT = {.rtol = 1e-12, .atol = 1e-50, .max_iterations = 500};

typedef struct {
  int dim;
} mms;

/* ---- Poisson: p = cos(pi x/2) prod_{a>0} cos(pi x_a), rho = exp(x + y), p = 0 open at x = 1 */

static double mms_p(void *ctx, int dir, const double x[3]) {
  const mms *m = ctx;
  double p = cos(0.5 * PI * x[0]);
  for (int a = 1; a < m->dim; a++) p *= cos(PI * x[a]);
  return p;
}
static double mms_rho(void *ctx, int dir, const double x[3]) {
  return exp(x[0] + x[1]);
}
static double mms_poisson_rhs(void *ctx, int dir, const double x[3]) {
  const mms *m = ctx;
  double rest = 1.0, rest1 = 1.0; /* prod over a >= 1 and over a >= 2 */
  for (int a = 1; a < m->dim; a++) rest *= cos(PI * x[a]);
  for (int a = 2; a < m->dim; a++) rest1 *= cos(PI * x[a]);
  const double p = cos(0.5 * PI * x[0]) * rest;
  const double px = -0.5 * PI * sin(0.5 * PI * x[0]) * rest;
  const double py = -PI * cos(0.5 * PI * x[0]) * sin(PI * x[1]) * rest1;
  const double lap = -(0.25 + (m->dim - 1)) * PI * PI * p;
  return exp(-(x[0] + x[1])) * (lap - px - py);
}
static bool open_x_high(void *ctx, int dir, int side, const double x[3]) {
  return dir == 0 && side == 1;
}

static sf_stag_def unit_box(int dim, int n) {
  sf_stag_def def = {.dim = dim};
  for (int d = 0; d < 3; d++) {
    def.n[d] = n;
    def.lo[d] = 0.0;
    def.hi[d] = 1.0;
  }
  return def;
}

/* A Poisson problem: its grid, solver and fields (cells: rho, rhs, p, div; faces: u). */
typedef struct {
  sf_stag *g;
  sf_stag_poisson *P;
  sf_stag_field *rho, *rhs, *p, *div, *u;
} poisson_case;

static void poisson_open(sf_test *t, poisson_case *c, const sf_stag_def *def,
                         const sf_stag_solver_def *sd) {
  sf_error err = {0};
  SF_CHECK(t, sf_stag_create(def, &c->g, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(c->g, SF_STAG_CELL, &c->rho, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(c->g, SF_STAG_CELL, &c->rhs, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(c->g, SF_STAG_CELL, &c->p, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(c->g, SF_STAG_CELL, &c->div, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(c->g, SF_STAG_FACE, &c->u, &err) == SF_OK);
  SF_CHECK(t, sf_stag_poisson_create(c->g, sd, &c->P, &err) == SF_OK);
}
static void poisson_close(poisson_case *c) {
  sf_stag_poisson_destroy(&c->P);
  sf_stag_field_destroy(&c->rho);
  sf_stag_field_destroy(&c->rhs);
  sf_stag_field_destroy(&c->p);
  sf_stag_field_destroy(&c->div);
  sf_stag_field_destroy(&c->u);
  sf_stag_destroy(&c->g);
}

/* Max error of the Poisson solve on n^dim cells; *its the iterations. */
static double poisson_error(sf_test *t, int dim, int n, int *its) {
  mms m = {dim};
  sf_stag_def def = unit_box(dim, n);
  def.is_open = open_x_high;
  poisson_case c = {0};
  poisson_open(t, &c, &def, &TIGHT);
  sf_stag_field_set(c.rho, mms_rho, &m);
  sf_stag_field_set(c.rhs, mms_poisson_rhs, &m);
  sf_error err = {0};
  sf_stag_solve_info info = {0};
  SF_CHECK(t, sf_stag_poisson_set_density(c.P, c.rho, &err) == SF_OK);
  SF_CHECK(t, sf_stag_poisson_solve(c.P, c.rhs, 0.0, c.p, &info, &err) == SF_OK);
  *its = info.iterations;
  const double e = sf_stag_field_max_error(c.p, -1, mms_p, &m);
  poisson_close(&c);
  return e;
}

static void check_order(sf_test *t, const char *what, const int *n, const double *e, int k) {
  for (int i = 1; i < k; i++) {
    const double order = log(e[i - 1] / e[i]) / log((double)n[i] / n[i - 1]);
    printf("  %s: n = %d -> %d, error %.3e -> %.3e, order %.3f\n", what, n[i - 1], n[i], e[i - 1],
           e[i], order);
    SF_CHECK(t, order >= 1.8 && order <= 2.2);
  }
}

/* iterations may not grow with the grid: at most 1.5 times the coarsest count, plus 2 */
static void check_iterations(sf_test *t, const char *what, const int *its, int k) {
  for (int i = 0; i < k; i++) printf("  %s: %d iterations on grid %d\n", what, its[i], i);
  for (int i = 1; i < k; i++) SF_CHECK(t, its[i] <= 1.5 * its[0] + 2);
}

/* errors and iterations of solve on three grids n[i]^dim: second order, iterations bounded */
typedef double (*error_fn)(sf_test *t, int dim, int n, int *its);
static void order_study(sf_test *t, const char *what, error_fn solve, int dim, const int n[3]) {
  double e[3];
  int its[3];
  for (int i = 0; i < 3; i++) e[i] = solve(t, dim, n[i], &its[i]);
  check_order(t, what, n, e, 3);
  check_iterations(t, what, its, 3);
}

static const int GRIDS_2D[3] = {16, 32, 64}, GRIDS_3D[3] = {8, 16, 32};

static void poisson_2d_second_order(sf_test *t) {
  order_study(t, "Poisson 2D", poisson_error, 2, GRIDS_2D);
}
static void poisson_3d_second_order(sf_test *t) {
  order_study(t, "Poisson 3D", poisson_error, 3, GRIDS_3D);
}

/* ---- viscous: u_d = prod_a sin(pi m_da x_a), eta = exp(x + y (+ z)), rho = 1 + y/2, k = 1 */

static int mode(int d, int a) {
  return d == a ? 2 : 1;
}

/* d_i d_j of prod_{b < dim} sin(k_b x_b) (i, j = -1: no derivative) */
static double prod_sin(int dim, const double k[3], const double x[3], int i, int j) {
  double v = 1.0;
  for (int b = 0; b < dim; b++) {
    const int order = (b == i) + (b == j);
    const double s = sin(k[b] * x[b]), c = cos(k[b] * x[b]);
    v *= order == 0 ? s : order == 1 ? k[b] * c : -k[b] * k[b] * s;
  }
  return v;
}
static void wave(int dim, int d, double k[3]) {
  for (int a = 0; a < 3; a++) k[a] = a < dim ? PI * mode(d, a) : 0.0;
}
static double mms_u(void *ctx, int dir, const double x[3]) {
  const mms *m = ctx;
  double k[3];
  wave(m->dim, dir, k);
  return prod_sin(m->dim, k, x, -1, -1);
}
static double mms_eta(void *ctx, int dir, const double x[3]) {
  const mms *m = ctx;
  double s = 0.0;
  for (int a = 0; a < m->dim; a++) s += x[a];
  return exp(s);
}
static double mms_rho_v(void *ctx, int dir, const double x[3]) {
  return 1.0 + 0.5 * x[1];
}
static double one(void *ctx, int dir, const double x[3]) {
  return 1.0;
}
static double mms_viscous_rhs(void *ctx, int d, const double x[3]) {
  const mms *m = ctx;
  const double eta = mms_eta(ctx, -1, x); /* d_a eta = eta */
  double kd[3];
  wave(m->dim, d, kd);
  double f = (mms_rho_v(ctx, d, x) + 1.0) * prod_sin(m->dim, kd, x, -1, -1); /* dt = 1, k = 1 */
  for (int a = 0; a < m->dim; a++) {
    double ka[3];
    wave(m->dim, a, ka);
    const double s = prod_sin(m->dim, kd, x, a, -1) + prod_sin(m->dim, ka, x, d, -1);
    const double ds = prod_sin(m->dim, kd, x, a, a) + prod_sin(m->dim, ka, x, d, a);
    f -= eta * s + eta * ds;
  }
  return f;
}

typedef struct {
  sf_stag *g;
  sf_stag_viscous *V;
  sf_stag_field *eta, *rho, *drag, *rhs, *u;
} viscous_case;

static void viscous_open(sf_test *t, viscous_case *c, const sf_stag_def *def,
                         const sf_stag_solver_def *sd) {
  sf_error err = {0};
  SF_CHECK(t, sf_stag_create(def, &c->g, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(c->g, SF_STAG_CELL, &c->eta, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(c->g, SF_STAG_CELL, &c->rho, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(c->g, SF_STAG_FACE, &c->drag, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(c->g, SF_STAG_FACE, &c->rhs, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(c->g, SF_STAG_FACE, &c->u, &err) == SF_OK);
  SF_CHECK(t, sf_stag_viscous_create(c->g, sd, &c->V, &err) == SF_OK);
}
static void viscous_close(viscous_case *c) {
  sf_stag_viscous_destroy(&c->V);
  sf_stag_field_destroy(&c->eta);
  sf_stag_field_destroy(&c->rho);
  sf_stag_field_destroy(&c->drag);
  sf_stag_field_destroy(&c->rhs);
  sf_stag_field_destroy(&c->u);
  sf_stag_destroy(&c->g);
}

static double viscous_error(sf_test *t, int dim, int n, int *its) {
  mms m = {dim};
  const sf_stag_def def = unit_box(dim, n);
  viscous_case c = {0};
  viscous_open(t, &c, &def, &TIGHT);
  sf_stag_field_set(c.eta, mms_eta, &m);
  sf_stag_field_set(c.rho, mms_rho_v, &m);
  sf_stag_field_set(c.drag, one, &m);
  sf_stag_field_set(c.rhs, mms_viscous_rhs, &m);
  sf_error err = {0};
  sf_stag_solve_info info = {0};
  SF_CHECK(t, sf_stag_viscous_set(c.V, c.eta, c.rho, c.drag, 1.0, &err) == SF_OK);
  SF_CHECK(t, sf_stag_viscous_solve(c.V, c.rhs, c.u, &info, &err) == SF_OK);
  *its = info.iterations;
  const double e = sf_stag_field_max_error(c.u, -1, mms_u, &m);
  viscous_close(&c);
  return e;
}

static void viscous_2d_second_order(sf_test *t) {
  order_study(t, "viscous 2D", viscous_error, 2, GRIDS_2D);
}
static void viscous_3d_second_order(sf_test *t) {
  order_study(t, "viscous 3D", viscous_error, 3, GRIDS_3D);
}

/* ---- Poiseuille: steady Stokes, eta = 1, force G along x (plane) or z (duct) -------------- */

static const double G = 3.0;

static double plane_exact(void *ctx, int dir, const double x[3]) {
  return dir == 0 ? 0.5 * G * x[1] * (1.0 - x[1]) : 0.0;
}
static double plane_force(void *ctx, int dir, const double x[3]) {
  return dir == 0 ? G : 0.0;
}

static void plane_poiseuille(sf_test *t, int dim) {
  sf_stag_def def = unit_box(dim, 12);
  def.periodic[0] = def.periodic[2] = true;
  const sf_stag_solver_def sd = {.rtol = 1e-14, .atol = 1e-50, .max_iterations = 500};
  viscous_case c = {0};
  viscous_open(t, &c, &def, &sd);
  sf_stag_field_set(c.eta, one, NULL);
  sf_stag_field_set(c.rhs, plane_force, NULL);
  sf_error err = {0};
  SF_CHECK(t, sf_stag_viscous_set(c.V, c.eta, c.rho, NULL, INFINITY, &err) == SF_OK);
  SF_CHECK(t, sf_stag_viscous_solve(c.V, c.rhs, c.u, NULL, &err) == SF_OK);
  const double e = sf_stag_field_max_error(c.u, -1, plane_exact, NULL);
  printf("  plane Poiseuille %dD: max error %.3e (u_max %.3f)\n", dim, e, G / 8);
  SF_CHECK(t, e <= 1e-12 * G / 8); /* the closure is exact for a parabola */
  viscous_close(&c);
}
static void plane_poiseuille_2d_is_exact(sf_test *t) {
  plane_poiseuille(t, 2);
}
static void plane_poiseuille_3d_is_exact(sf_test *t) {
  plane_poiseuille(t, 3);
}

/* Duct [0,1]^2, force G along the periodic z: w = G [x(1-x)/2 - (4/pi^3) sum_{n odd}
 * sin(n pi x) cosh(n pi (y - 1/2)) / (n^3 cosh(n pi / 2))] (eta = 1). */
static double duct_exact(void *ctx, int dir, const double x[3]) {
  if (dir != 2) return 0.0;
  double s = 0.0;
  const double yc = fabs(x[1] - 0.5);
  for (int n = 1; n < 400; n += 2) {
    const double ratio =
        exp(n * PI * (yc - 0.5)) * (1.0 + exp(-2.0 * n * PI * yc)) / (1.0 + exp(-n * PI));
    s += sin(n * PI * x[0]) * ratio / ((double)n * n * n);
  }
  return G * (0.5 * x[0] * (1.0 - x[0]) - 4.0 / (PI * PI * PI) * s);
}
static double duct_force(void *ctx, int dir, const double x[3]) {
  return dir == 2 ? G : 0.0;
}

static void duct_poiseuille_series(sf_test *t) {
  const int n[3] = {16, 32, 64};
  double e[3];
  for (int i = 0; i < 3; i++) {
    sf_stag_def def = unit_box(3, n[i]);
    def.n[2] = 4;
    def.periodic[2] = true;
    viscous_case c = {0};
    viscous_open(t, &c, &def, &TIGHT);
    sf_stag_field_set(c.eta, one, NULL);
    sf_stag_field_set(c.rhs, duct_force, NULL);
    sf_error err = {0};
    SF_CHECK(t, sf_stag_viscous_set(c.V, c.eta, c.rho, NULL, INFINITY, &err) == SF_OK);
    SF_CHECK(t, sf_stag_viscous_solve(c.V, c.rhs, c.u, NULL, &err) == SF_OK);
    e[i] = sf_stag_field_max_error(c.u, 2, duct_exact, NULL);
    SF_CHECK(t, sf_stag_field_max_error(c.u, 0, NULL, NULL) <= 1e-12);
    viscous_close(&c);
  }
  check_order(t, "duct Poiseuille", n, e, 3);
  /* the centre-line velocity is 0.0736713 G (series): within 0.1 % of it on 64 x 64 */
  SF_CHECK(t, e[2] <= 1e-3 * 0.0737 * G);
}

/* ---- projection ------------------------------------------------------------------------ */

/* an orifice on the right wall, 0.25 < y < 0.5 (and the whole depth in z) */
static bool orifice(void *ctx, int dir, int side, const double x[3]) {
  return dir == 0 && side == 1 && x[1] > 0.25 && x[1] < 0.5;
}
/* a smooth field with an outflow: u_d = cos(d + x + 2y + 3z) inside, 0 on the walls */
static double swirl(void *ctx, int dir, const double x[3]) {
  return cos(dir + x[0] + 2.0 * x[1] + 3.0 * x[2]);
}
/* two layers: dense grains (1) below y = 0.6, air (*ctx, e.g. 1e-4) above */
static double layers(void *ctx, int dir, const double x[3]) {
  return x[1] < 0.6 ? 1.0 : *(const double *)ctx;
}

/* The projection with a tight tolerance. The corrected divergence is a sum of 2 dim face
 * values over h, each the difference u* - dt beta (grad p): it is zero to the rounding of those
 * terms, R = eps (dt beta_max max|p| / h + max|u|) 2 dim / h (with beta_max = 1e4 the pressure's
 * own rounding, eps |p|, is amplified 1e4 times); checked at 10 R (10 R sqrt(cells) in a closed
 * box, see below). */
static void projection(sf_test *t, int dim, int n, double rho_air, bool open) {
  sf_stag_def def = unit_box(dim, n);
  def.is_open = open ? orifice : NULL;
  const sf_stag_solver_def sd = {.rtol = 1e-15, .atol = 1e-50, .max_iterations = 200};
  poisson_case c = {0};
  poisson_open(t, &c, &def, &sd);
  sf_stag_field_set(c.rho, layers, &rho_air);
  sf_stag_field_set(c.u, swirl, NULL);
  sf_error err = {0};
  SF_CHECK(t, sf_stag_poisson_set_density(c.P, c.rho, &err) == SF_OK);
  sf_stag_solve_info info = {0};
  const double dt = 1e-3, h = 1.0 / n;
  sf_stag_divergence(c.u, c.div);
  const double d0 = sf_stag_field_max_error(c.div, -1, NULL, NULL);
  SF_CHECK(t, sf_stag_project(c.P, c.u, dt, 0.0, c.p, &info, &err) == SF_OK);
  sf_stag_divergence(c.u, c.div);
  const double dmax = sf_stag_field_max_error(c.div, -1, NULL, NULL);
  const double pmax = sf_stag_field_max_error(c.p, -1, NULL, NULL);
  const double umax = sf_stag_field_max_error(c.u, -1, NULL, NULL);
  const double R = 2.22e-16 * (dt / rho_air * pmax / h + umax) * 2 * dim / h;
  const double x_out[3] = {1.0, 0.375, 0.5}, x_first[3] = {0.5 * h, 0.5 * h, 0.5 * h};
  const double q = sf_stag_field_probe(c.u, 0, x_out);
  const double d_first = sf_stag_field_probe(c.div, -1, x_first);
  printf(
      "  projection %dD n = %d, density ratio %g, %s: max |div u| %.3e -> %.3e (rounding "
      "scale R = %.2e; cell 0: %.3e) in %d iterations; u at the orifice %.3f\n",
      dim, n, 1.0 / rho_air, open ? "orifice" : "closed", d0, dmax, R, d_first, info.iterations, q);
  /* a closed box: cell 0's pressure is fixed and its row dropped; its divergence is minus the
   * sum of the other rows' residuals, which grows like sqrt(cells) */
  const double cells = pow((double)n, (double)dim);
  SF_CHECK(t, dmax <= 10.0 * R * (open ? 1.0 : sqrt(cells)));
  SF_CHECK(t, d0 > 1.0);               /* there was something to project */
  SF_CHECK(t, open ? q != 0.0 : true); /* the orifice faces are unknowns, not walls */
  poisson_close(&c);
}
static void projection_2d_is_exact_at_the_orifice(sf_test *t) {
  projection(t, 2, 48, 1.0, true);
  projection(t, 2, 48, 1e-4, true);
  projection(t, 2, 48, 1.0, false);
}
static void projection_3d_is_exact_at_the_orifice(sf_test *t) {
  projection(t, 3, 16, 1.0, true);
  projection(t, 3, 16, 1e-4, true);
  projection(t, 3, 16, 1.0, false);
}

/* ---- robustness at the contrasts ------------------------------------------------------- */

static double inclusion(void *ctx, int dir, const double x[3]) {
  const double c = *(const double *)ctx; /* contrast */
  const double r2 = (x[0] - 0.4) * (x[0] - 0.4) + (x[1] - 0.55) * (x[1] - 0.55);
  return r2 < 0.04 || x[1] > 0.8 ? c : 1.0;
}

static void poisson_density_contrast_1e4(sf_test *t) {
  int its[2];
  const int n[2] = {32, 64};
  for (int i = 0; i < 2; i++) {
    sf_stag_def def = unit_box(2, n[i]);
    def.is_open = orifice;
    const sf_stag_solver_def sd = {.rtol = 1e-10, .atol = 1e-50, .max_iterations = 200};
    poisson_case c = {0};
    poisson_open(t, &c, &def, &sd);
    double contrast = 1e-4;
    sf_stag_field_set(c.rho, inclusion, &contrast);
    sf_stag_field_set(c.rhs, one, NULL);
    sf_error err = {0};
    sf_stag_solve_info info = {0};
    SF_CHECK(t, sf_stag_poisson_set_density(c.P, c.rho, &err) == SF_OK);
    SF_CHECK(t, sf_stag_poisson_solve(c.P, c.rhs, 0.0, c.p, &info, &err) == SF_OK);
    its[i] = info.iterations;
    poisson_close(&c);
  }
  check_iterations(t, "Poisson, density contrast 1e4", its, 2);
  SF_CHECK(t, its[1] <= 40);
}

/* The contrast case below on n^2 cells: eta 1 and 1e7, rho 1, the swirl force, solved once at
 * dt with max_it iterations at most (c is open on return: viscous_close it). */
static sf_stag_solve_info contrast_solve(sf_test *t, viscous_case *c, int n, double dt,
                                         int max_it) {
  const sf_stag_def def = unit_box(2, n);
  const sf_stag_solver_def sd = {.rtol = 1e-10, .atol = 1e-50, .max_iterations = max_it};
  viscous_open(t, c, &def, &sd);
  double contrast = 1e7;
  sf_stag_field_set(c->eta, inclusion, &contrast);
  sf_stag_field_set(c->rho, one, NULL);
  sf_stag_field_set(c->rhs, swirl, NULL);
  sf_error err = {0};
  sf_stag_solve_info info = {0};
  SF_CHECK(t, sf_stag_viscous_set(c->V, c->eta, c->rho, NULL, dt, &err) == SF_OK);
  SF_CHECK(t, sf_stag_viscous_solve(c->V, c->rhs, c->u, &info, &err) == SF_OK);
  return info;
}

/* eta 1 and 1e7 (an inclusion and a top layer), rho / dt = 1e3: the iterative solve of the
 * default cannot finish (docs/continuum-staggered.md, "Solvers") and the LU fallback gives the
 * answer, whose residual is checked here; with a mass term that dominates where eta = 1
 * (rho / dt = 1e6, the CFL-limited steps of a silo) the iterative solve converges alone. */
static void viscous_contrast_1e7(sf_test *t) {
  const int n[2] = {32, 64};
  const double dts[2] = {1e-3, 1e-6};
  for (int k = 0; k < 2; k++) {
    int its[2];
    for (int i = 0; i < 2; i++) {
      viscous_case c = {0};
      const sf_stag_solve_info info = contrast_solve(t, &c, n[i], dts[k], 300);
      const double contrast = 1e7;
      sf_stag_viscous_residual(c.V, c.rhs, c.u, c.drag);
      /* the size of the terms of a row: rhs, and the largest coefficient times |u| (the LU
       * of a matrix of condition ~1e11 is backward stable, not exact) */
      const double r = sf_stag_field_max_error(c.drag, -1, NULL, NULL);
      const double scale =
          sf_stag_field_max_error(c.rhs, -1, NULL, NULL) +
          8.0 * contrast * n[i] * n[i] * sf_stag_field_max_error(c.u, -1, NULL, NULL);
      printf(
          "  contrast 1e7, rho/dt %g, n = %d: %d iterations%s, max residual / row scale "
          "%.2e\n",
          1.0 / dts[k], n[i], info.iterations, info.direct ? " then LU" : "", r / scale);
      SF_CHECK(t, r <= 1e-10 * scale);
      SF_CHECK(t, k == 0 || !info.direct);
      its[i] = info.iterations;
      viscous_close(&c);
    }
    if (k == 1) check_iterations(t, "viscous, contrast 1e7, rho/dt = 1e6", its, 2);
  }
}

/* The LU fallback of the viscous solve gives the same bits every time, on any number of
 * ranks: the contrast 1e7 with rho/dt = 1e3 (the first case above, where 300 iterations do not
 * converge; here 20, to reach the LU sooner) on 128^2 cells, solved 5 times with operators
 * made afresh; the hashes of u must be equal. MUMPS's parallel factorisation is not
 * reproducible: on 2 ranks 3 and 4 of 4 solves gave other bits than the first in two runs, 1
 * and 0 of 3 in two more (so 5 solves: a check that catches it most of the time, not always);
 * at 32^2 it happened not to show. On several ranks the fallback therefore factorises the
 * whole matrix on every rank (PCREDUNDANT). */
static void viscous_fallback_same_bits(sf_test *t) {
  unsigned long long hash[5];
  bool direct = true;
  for (int q = 0; q < 5; q++) {
    viscous_case c = {0};
    const sf_stag_solve_info info = contrast_solve(t, &c, 128, 1e-3, 20); /* LU after 20 */
    direct = direct && info.direct;
    hash[q] = sf_stag_field_hash(c.u);
    if (sf_parallel_rank() == 0)
      printf("  solve %d: %s, hash %016llx\n", q, info.direct ? "LU" : "iterative", hash[q]);
    viscous_close(&c);
  }
  SF_CHECK(t, direct);
  for (int q = 1; q < 5; q++) SF_CHECK(t, hash[q] == hash[0]);
}

/* ---- bad input and reproducibility ------------------------------------------------------ */

static void bad_definitions_are_refused(sf_test *t) {
  sf_stag *g = NULL;
  sf_error err = {0};
  sf_stag_def def = unit_box(4, 8);
  SF_CHECK(t, sf_stag_create(&def, &g, &err) == SF_ERR_INPUT && g == NULL);
  SF_CHECK(t, strstr(err.message, "accepted: 2 or 3") != NULL);
  def = unit_box(2, 3);
  SF_CHECK(t, sf_stag_create(&def, &g, &err) == SF_ERR_INPUT);
  SF_CHECK(t, strstr(err.message, "n[0] = 3; accepted: 4") != NULL);
  def = unit_box(3, 8);
  def.hi[2] = 0.0;
  SF_CHECK(t, sf_stag_create(&def, &g, &err) == SF_ERR_INPUT);
  SF_CHECK(t, strstr(err.message, "hi[2]") != NULL);
}

/* ---- the natural order: gather, scatter, boxes, a rank's cells, cell-centred velocity ---- */

/* a field whose every value differs and is exact in binary: 1 + i + 64 j + 4096 k + 2^18 dir
 * at the point of centre x on the box [0, n] (h = 1) */
static double tag(void *ctx, int dir, const double x[3]) {
  return 1.0 + (x[0] - 0.5) + 64.0 * (x[1] - 0.5) + 4096.0 * (x[2] - 0.5) + 262144.0 * (dir + 1);
}
static sf_stag_def tag_box(int dim) {
  sf_stag_def def = {.dim = dim, .n = {9, 7, 6}};
  for (int d = 0; d < 3; d++) def.hi[d] = def.n[d]; /* h = 1: exact coordinates */
  def.periodic[1] = true;                           /* n[1] faces in y, n + 1 in the others */
  return def;
}

/* The point of natural index k of a field at loc, written from the definition of stag.h. */
static void natural_point(const sf_stag_def *def, sf_stag_location loc, long k, int *dir,
                          double x[3]) {
  *dir = -1;
  long m[3];
  for (int d = 0; loc == SF_STAG_FACE && d < def->dim; d++) {
    for (int a = 0; a < 3; a++) m[a] = a < def->dim ? def->n[a] + (a == d && !def->periodic[a]) : 1;
    if (k < m[0] * m[1] * m[2]) {
      *dir = d;
      break;
    }
    k -= m[0] * m[1] * m[2];
  }
  for (int a = 0; a < 3; a++)
    m[a] = a < def->dim ? def->n[a] + (a == *dir && !def->periodic[a]) : 1;
  const long e[3] = {k % m[0], k / m[0] % m[1], k / (m[0] * m[1])};
  for (int a = 0; a < 3; a++) x[a] = a < def->dim ? (double)e[a] + (a == *dir ? 0.0 : 0.5) : 0.5;
}
static double tag_2d(void *ctx, int dir, const double x[3]) {
  const double y[3] = {x[0], x[1], 0.5};
  return tag(ctx, dir, y);
}

static void gather_scatter(sf_test *t, int dim, sf_stag_location loc) {
  sf_stag_def def = tag_box(dim);
  sf_stag *g = NULL;
  sf_stag_field *f = NULL, *h = NULL;
  sf_error err = {0};
  SF_CHECK(t, sf_stag_create(&def, &g, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(g, loc, &f, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(g, loc, &h, &err) == SF_OK);
  sf_stag_fn fn = dim == 2 ? tag_2d : tag;
  sf_stag_field_set(f, fn, NULL);
  const long n = sf_stag_count(g, loc);
  const bool root = sf_parallel_rank() == 0;
  double *all = root ? malloc((size_t)n * sizeof *all) : NULL;
  if (root) SF_CHECK(t, all != NULL);
  SF_CHECK(t, sf_stag_field_gather(f, all, &err) == SF_OK);
  long wrong = 0;
  for (long k = 0; root && k < n; k++) {
    int dir;
    double x[3];
    natural_point(&def, loc, k, &dir, x);
    wrong += all[k] != fn(NULL, dir, x); /* the same arithmetic: exact */
  }
  SF_CHECK_INT(t, wrong, 0);
  /* the reverse: the gathered array scattered into another field is the analytic field */
  SF_CHECK(t, sf_stag_field_scatter(h, all, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_max_error(h, -1, fn, NULL) == 0.0);
  free(all);
  sf_stag_field_destroy(&h);
  sf_stag_field_destroy(&f);
  sf_stag_destroy(&g);
}

static void gather_scatter_natural_order(sf_test *t) {
  gather_scatter(t, 2, SF_STAG_CELL);
  gather_scatter(t, 2, SF_STAG_FACE);
  gather_scatter(t, 3, SF_STAG_CELL);
  gather_scatter(t, 3, SF_STAG_FACE);
}

/* The ranks' boxes tile the grid once; each rank's own cells are its box of the field. */
static void rank_boxes_and_owned_cells(sf_test *t) {
  sf_stag_def def = tag_box(3);
  sf_stag *g = NULL;
  sf_stag_field *f = NULL;
  sf_error err = {0};
  SF_CHECK(t, sf_stag_create(&def, &g, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(g, SF_STAG_CELL, &f, &err) == SF_OK);
  sf_stag_field_set(f, tag, NULL);
  SF_CHECK_INT(t, sf_stag_ranks(g), sf_parallel_size());
  int *hits = calloc((size_t)sf_stag_count(g, SF_STAG_CELL), sizeof *hits);
  for (int r = 0; r < sf_stag_ranks(g); r++) {
    int s[3], c[3];
    sf_stag_rank_cells(g, r, s, c);
    for (int k = s[2]; k < s[2] + c[2]; k++)
      for (int j = s[1]; j < s[1] + c[1]; j++)
        for (int i = s[0]; i < s[0] + c[0]; i++) hits[i + def.n[0] * (j + def.n[1] * k)]++;
  }
  long bad = 0;
  for (long k = 0; k < sf_stag_count(g, SF_STAG_CELL); k++) bad += hits[k] != 1;
  SF_CHECK_INT(t, bad, 0);
  free(hits);
  int s[3], c[3];
  sf_stag_rank_cells(g, sf_parallel_rank(), s, c);
  double *mine = malloc((size_t)c[0] * c[1] * c[2] * sizeof *mine);
  sf_stag_field_owned_cells(f, mine);
  long wrong = 0, q = 0;
  for (int k = s[2]; k < s[2] + c[2]; k++)
    for (int j = s[1]; j < s[1] + c[1]; j++)
      for (int i = s[0]; i < s[0] + c[0]; i++) {
        const double x[3] = {i + 0.5, j + 0.5, k + 0.5};
        wrong += mine[q++] != tag(NULL, -1, x);
      }
  SF_CHECK_INT(t, wrong, 0);
  free(mine);
  sf_stag_field_destroy(&f);
  sf_stag_destroy(&g);
}

/* u_d = a + b x_d on the faces: the cell-centred component is exactly a + b x_d (cell centre) */
static double linear_u(void *ctx, int dir, const double x[3]) {
  return dir < 0 ? 0.0 : 0.25 + (dir + 1) * 0.5 * x[dir];
}
static double linear_u_at_cell(void *ctx, int dir, const double x[3]) {
  const int *d = ctx;
  return 0.25 + (*d + 1) * 0.5 * x[*d];
}
static void face_to_cell_is_exact_for_linear_velocity(sf_test *t) {
  sf_stag_def def = tag_box(3);
  def.periodic[1] = false; /* a linear profile does not wrap around */
  sf_stag *g = NULL;
  sf_stag_field *u = NULL, *c = NULL;
  sf_error err = {0};
  SF_CHECK(t, sf_stag_create(&def, &g, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(g, SF_STAG_FACE, &u, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(g, SF_STAG_CELL, &c, &err) == SF_OK);
  sf_stag_field_set(u, linear_u, NULL);
  for (int d = 0; d < 3; d++) {
    sf_stag_face_to_cell(u, d, c);
    SF_CHECK(t, sf_stag_field_max_error(c, -1, linear_u_at_cell, &d) == 0.0); /* dyadic: exact */
  }
  sf_stag_field_destroy(&c);
  sf_stag_field_destroy(&u);
  sf_stag_destroy(&g);
}

/* the 2D projection, from scratch twice: the same bits */
static unsigned long long projection_hash(sf_test *t, double *pmax) {
  sf_stag_def def = unit_box(2, 40);
  def.is_open = orifice;
  const sf_stag_solver_def sd = {.rtol = 1e-12, .atol = 1e-50, .max_iterations = 500};
  poisson_case c = {0};
  poisson_open(t, &c, &def, &sd);
  double air = 1e-4;
  sf_stag_field_set(c.rho, layers, &air);
  sf_stag_field_set(c.u, swirl, NULL);
  sf_error err = {0};
  SF_CHECK(t, sf_stag_poisson_set_density(c.P, c.rho, &err) == SF_OK);
  SF_CHECK(t, sf_stag_project(c.P, c.u, 1e-3, 0.0, c.p, NULL, &err) == SF_OK);
  const unsigned long long h = sf_stag_field_hash(c.u) ^ (sf_stag_field_hash(c.p) << 1);
  *pmax = sf_stag_field_max_error(c.p, -1, NULL, NULL);
  poisson_close(&c);
  return h;
}

static void same_ranks_same_bits(sf_test *t) {
  double p1, p2;
  const unsigned long long a = projection_hash(t, &p1), b = projection_hash(t, &p2);
  SF_CHECK(t, a == b);
  SF_CHECK(t, p1 > 0.0);
}

/* With SF_STAG_RESULT=FILE: mode "write" stores max |p| of the projection, the rank count and
 * the hash of u and p; "compare" checks a run against it: on the same rank count the same bits
 * (another process), on another rank count max |p| to the solver tolerance. */
static void ranks_agree(sf_test *t) {
  const char *path = getenv("SF_STAG_RESULT"), *mode_s = getenv("SF_STAG_MODE");
  if (!path || !mode_s) {
    printf("  (SF_STAG_RESULT and SF_STAG_MODE not set: nothing to compare)\n");
    return;
  }
  double pmax;
  const unsigned long long h = projection_hash(t, &pmax);
  if (strcmp(mode_s, "write") == 0) {
    if (sf_parallel_rank() == 0) {
      FILE *f = fopen(path, "w");
      SF_CHECK(t, f != NULL);
      if (f) {
        fprintf(f, "%.17g %d %llu\n", pmax, sf_parallel_size(), h);
        fclose(f);
      }
    }
    return;
  }
  FILE *f = fopen(path, "r");
  SF_CHECK(t, f != NULL);
  if (!f) return;
  double ref = 0.0;
  int ranks = 0;
  unsigned long long ref_h = 0;
  SF_CHECK(t, fscanf(f, "%lf %d %llu", &ref, &ranks, &ref_h) == 3);
  fclose(f);
  printf("  max |p|: %.17g on %d rank(s), %.17g on %d\n", ref, ranks, pmax, sf_parallel_size());
  if (ranks == sf_parallel_size())
    SF_CHECK(t, h == ref_h); /* a given rank count: bit for bit */
  else
    SF_CHECK_REL(t, pmax, ref, 1e-9); /* solver tolerance 1e-12 times the conditioning */
}

int main(int argc, char **argv) {
  sf_error err = {0};
  if (sf_parallel_init(NULL, &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    return 1;
  }
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(poisson_2d_second_order),
      SF_TEST_ENTRY(poisson_3d_second_order),
      SF_TEST_ENTRY(viscous_2d_second_order),
      SF_TEST_ENTRY(viscous_3d_second_order),
      SF_TEST_ENTRY(plane_poiseuille_2d_is_exact),
      SF_TEST_ENTRY(plane_poiseuille_3d_is_exact),
      SF_TEST_ENTRY(duct_poiseuille_series),
      SF_TEST_ENTRY(projection_2d_is_exact_at_the_orifice),
      SF_TEST_ENTRY(projection_3d_is_exact_at_the_orifice),
      SF_TEST_ENTRY(poisson_density_contrast_1e4),
      SF_TEST_ENTRY(viscous_contrast_1e7),
      SF_TEST_ENTRY(viscous_fallback_same_bits),
      SF_TEST_ENTRY(bad_definitions_are_refused),
      SF_TEST_ENTRY(same_ranks_same_bits),
      SF_TEST_ENTRY(ranks_agree),
      SF_TEST_ENTRY(gather_scatter_natural_order),
      SF_TEST_ENTRY(rank_boxes_and_owned_cells),
      SF_TEST_ENTRY(face_to_cell_is_exact_for_linear_velocity),
  };
  const int code = sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
  sf_parallel_finalize();
  return code;
}
