/* test_stag_step.c — the Navier–Stokes time step on the staggered grid (stag_step.h) against
 * exact solutions: the start-up of plane Poiseuille flow (series solution; first order in
 * time, 2D and 3D), a Taylor–Green vortex carried by a uniform stream (exact; first order in
 * space and time together: the upwind advection), and the discrete divergence after every step
 * at the projection's tolerance. Runs on any number of ranks (tests/stag_step.cmake runs it on
 * 1 and on 2). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ghia_data.h"
#include "sf_test.h"
#include "siloflow/stag_step.h"

static const double PI = 3.14159265358979323846;
static const sf_stag_solver_def TIGHT = {.rtol = 1e-12, .atol = 1e-50, .max_iterations = 500};

typedef struct {
  sf_stag *g;
  sf_stag_step *S;
  sf_stag_field *u, *p, *div;
  double max_div_ratio; /* max over the steps of max |D u| / its bound */
} flow;

static void flow_open(sf_test *t, flow *f, const sf_stag_def *def, const sf_stag_step_def *sd) {
  sf_error err = {0};
  SF_CHECK(t, sf_stag_create(def, &f->g, &err) == SF_OK);
  SF_CHECK(t, sf_stag_step_create(f->g, sd, &f->S, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(f->g, SF_STAG_FACE, &f->u, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(f->g, SF_STAG_CELL, &f->p, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(f->g, SF_STAG_CELL, &f->div, &err) == SF_OK);
  f->max_div_ratio = 0.0;
}
static void flow_close(flow *f) {
  sf_stag_field_destroy(&f->u);
  sf_stag_field_destroy(&f->p);
  sf_stag_field_destroy(&f->div);
  sf_stag_step_destroy(&f->S);
  sf_stag_destroy(&f->g);
}

/* Bound on max |D u| after a projection: the solve stops at ||r||_2 <= rtol ||D u* / dt||_2
 * and D u = -dt r, with |D u*| <= 2 dim max|u| / h per cell, so |D u| <= rtol sqrt(cells)
 * 2 dim max|u| / h; plus the rounding floor R of docs/continuum-staggered.md §4,
 * eps (dt max|p| / (rho h) + max|u|) 2 dim / h, ten times. */
static double divergence_bound(const flow *f, double dt, double rho) {
  const int dim = sf_stag_dim(f->g);
  double h = INFINITY;
  for (int d = 0; d < dim; d++) h = fmin(h, sf_stag_h(f->g, d));
  const double umax = sf_stag_field_max_error(f->u, -1, NULL, NULL);
  const double pmax = sf_stag_field_max_error(f->p, -1, NULL, NULL);
  const double cells = (double)sf_stag_count(f->g, SF_STAG_CELL);
  const double R = 2.2e-16 * (dt * pmax / (rho * h) + umax) * 2 * dim / h;
  return TIGHT.rtol * sqrt(cells) * 2 * dim * umax / h + 10 * R;
}

/* steps of dt from the current u; checks the divergence after every one */
static void flow_run(sf_test *t, flow *f, int steps, double dt, double rho) {
  sf_error err = {0};
  for (int s = 0; s < steps; s++) {
    sf_stag_step_info info = {0};
    const sf_status st = sf_stag_step_advance(f->S, f->u, f->p, dt, &info, &err);
    SF_CHECK(t, st == SF_OK);
    if (st != SF_OK) {
      fprintf(stderr, "  %s\n", err.message);
      return;
    }
    sf_stag_divergence(f->u, f->div);
    const double r = sf_stag_field_max_error(f->div, -1, NULL, NULL) / divergence_bound(f, dt, rho);
    if (!(r <= f->max_div_ratio)) f->max_div_ratio = r;
  }
  SF_CHECK(t, f->max_div_ratio <= 1.0);
}

static sf_stag_step_def fluid(double rho, double eta) {
  return (sf_stag_step_def){.rho = rho, .eta = eta, .cfl = 0.5, .poisson = TIGHT, .viscous = TIGHT};
}

/* ---- start-up of plane Poiseuille flow ----------------------------------------------------
 * Channel 0 < y < 1, periodic in x (and z), no-slip walls, at rest at t = 0, driven by the
 * acceleration G along x; nu = eta / rho:
 *   u(y, t) = G y (1 - y) / (2 nu) - sum_{n odd} 4 G / (nu n^3 pi^3) sin(n pi y) exp(-nu n^2 pi^2
 * t). The flow does not advect (u = u(y), v = 0) and the pressure stays constant, so the error is
 * backward Euler's, first order in dt, plus the second-order spatial error (<= 2 % of the
 * finest temporal error at 128 cells across). */
static const double G = 8.0, NU = 1.0, T_END = 0.1;

static double startup_exact(void *ctx, int dir, const double x[3]) {
  if (dir != 0) return 0.0;
  const double t = *(const double *)ctx, y = x[1];
  double s = 0.0;
  for (int n = 1; n < 200; n += 2)
    s += sin(n * PI * y) * exp(-NU * n * n * PI * PI * t) / ((double)n * n * n);
  return G * y * (1.0 - y) / (2.0 * NU) - 4.0 * G / (NU * PI * PI * PI) * s;
}

static double startup_error(sf_test *t, int dim, int steps, double *div_ratio) {
  sf_stag_def def = {.dim = dim, .n = {4, 128, 4}, .lo = {0, 0, 0}, .hi = {0.25, 1, 0.25}};
  def.periodic[0] = def.periodic[2] = true;
  sf_stag_step_def sd = fluid(2.0, 2.0 * NU);
  sd.g[0] = G;
  flow f = {0};
  flow_open(t, &f, &def, &sd);
  flow_run(t, &f, steps, T_END / steps, sd.rho);
  double t_end = T_END;
  const double e = sf_stag_field_max_error(f.u, -1, startup_exact, &t_end);
  *div_ratio = f.max_div_ratio;
  flow_close(&f);
  return e;
}

/* Backward Euler's error is C dt (1 + O(lambda_1 dt)), lambda_1 = nu pi^2: at
 * lambda_1 dt <= 0.1 the observed order between halvings lies within 0.9 – 1.1. */
static void poiseuille_startup_first_order_in_time(sf_test *t) {
  const int steps[4] = {10, 20, 40, 80};
  double e[4], div = 0.0;
  for (int i = 0; i < 4; i++) e[i] = startup_error(t, 2, steps[i], &div);
  for (int i = 1; i < 4; i++) {
    const double order = log(e[i - 1] / e[i]) / log(2.0);
    printf("  Poiseuille start-up: %d -> %d steps, error %.3e -> %.3e (u_max 1), order %.3f\n",
           steps[i - 1], steps[i], e[i - 1], e[i], order);
    SF_CHECK(t, order >= 0.9 && order <= 1.1);
  }
  /* first order with a known constant: at lambda_1 T = 0.99 the first mode dominates,
   * e ~ dt (lambda_1^2 T / 2) exp(-lambda_1 T) b_1 sin(pi y) with b_1 = 4 G / (nu pi^3) */
  const double l1 = NU * PI * PI, b1 = 4.0 * G / (NU * PI * PI * PI);
  const double lead = (T_END / 80) * 0.5 * l1 * l1 * T_END * exp(-l1 * T_END) * b1;
  printf("  leading-term estimate %.3e, measured %.3e\n", lead, e[3]);
  SF_CHECK(t, e[3] >= 0.8 * lead && e[3] <= 1.25 * lead);
}

/* The same channel in 3D (periodic z): the same numbers as in 2D to the solver tolerance. */
static void poiseuille_startup_3d_matches_2d(sf_test *t) {
  double d2 = 0.0, d3 = 0.0;
  const double e2 = startup_error(t, 2, 20, &d2), e3 = startup_error(t, 3, 20, &d3);
  printf("  Poiseuille start-up, 20 steps: error 2D %.6e, 3D %.6e\n", e2, e3);
  SF_CHECK_CLOSE(t, e3, e2, 1e-9);
}

/* ---- a Taylor–Green vortex carried by a uniform stream ------------------------------------
 * Periodic [0, 2 pi]^2, nu = 0.05, stream (U, V) = (1, 0.5): with xi = x - U t, zeta = y - V t,
 *   u = U + sin xi cos zeta F,  v = V - cos xi sin zeta F,  F = exp(-2 nu t)
 * (Galilean invariance of the decaying vortex). Without advection the vortex would stay put.
 * dt follows the grid (CFL 0.5), so the upwind and backward-Euler errors are both O(h): the
 * observed order is 1 - O(h) (C h + D h^2), checked within 0.85 – 1.15 from 32 cells across
 * (16 to 32 gives 0.81, still pre-asymptotic with 2.5 cells per radian). */
static const double TG_U = 1.0, TG_V = 0.5, TG_NU = 0.05, TG_T = 1.0;

static double tg_exact(void *ctx, int dir, const double x[3]) {
  const double t = *(const double *)ctx, F = exp(-2.0 * TG_NU * t);
  const double xi = x[0] - TG_U * t, zeta = x[1] - TG_V * t;
  return dir == 0 ? TG_U + sin(xi) * cos(zeta) * F : TG_V - cos(xi) * sin(zeta) * F;
}

static double tg_error(sf_test *t, int n, double *div_ratio) {
  sf_stag_def def = {.dim = 2, .n = {n, n, 1}, .lo = {0, 0, 0}, .hi = {2 * PI, 2 * PI, 1}};
  def.periodic[0] = def.periodic[1] = true;
  flow f = {0};
  const sf_stag_step_def sd = fluid(1.0, TG_NU);
  flow_open(t, &f, &def, &sd);
  double time = 0.0;
  sf_stag_field_set(f.u, tg_exact, &time);
  const double dt_cfl = sf_stag_step_dt(f.S, f.u, INFINITY);
  const int steps = (int)ceil(TG_T / dt_cfl);
  flow_run(t, &f, steps, TG_T / steps, sd.rho);
  time = TG_T;
  const double e = sf_stag_field_max_error(f.u, -1, tg_exact, &time);
  printf("  Taylor-Green %d^2: %d steps, max error %.3e, max |D u| / bound %.3g\n", n, steps, e,
         f.max_div_ratio);
  *div_ratio = f.max_div_ratio;
  flow_close(&f);
  return e;
}

static void taylor_green_stream_first_order(sf_test *t) {
  const int n[3] = {32, 64, 128};
  double e[3], div = 0.0;
  for (int i = 0; i < 3; i++) e[i] = tg_error(t, n[i], &div);
  for (int i = 1; i < 3; i++) {
    const double order = log(e[i - 1] / e[i]) / log(2.0);
    printf("  Taylor-Green: n = %d -> %d, order %.3f\n", n[i - 1], n[i], order);
    SF_CHECK(t, order >= 0.85 && order <= 1.15);
  }
}

/* Divergence after every step of a flow with advection and pressure: the projection's bound. */
static void divergence_at_tolerance_every_step(sf_test *t) {
  double div = 0.0;
  tg_error(t, 32, &div);
  printf("  max over the steps of max |D u| / bound: %.3g\n", div);
  SF_CHECK(t, div <= 1.0);
}

/* ---- lid-driven cavity at Re = 100 against Ghia, Ghia & Shin (1982) -----------------------
 * Unit box, lid y = 1 sliding at u = 1, nu = 0.01, from rest to t = T; u on the vertical centre
 * line x = 1/2 and v on the horizontal one y = 1/2 against the tables of Ghia et al. (J. Comput.
 * Phys. 48 (1982) 387, tests/data). Profiles between the cell centres by linear interpolation,
 * the wall (or lid) value at the ends. */

/* value of the field of faces normal to dir on the centre line through 1/2 in direction dir, at
 * position pos along direction 1 - dir; lo and hi the values on the walls */
static double centre_line(const sf_stag_field *u, int dir, int n, double pos, double lo,
                          double hi) {
  const double x = pos * n - 0.5; /* in cell-centre units */
  double at[3] = {0.5, 0.5, 0.0};
  if (x < 0.0) {
    at[1 - dir] = 0.5 / n;
    return lo + (sf_stag_field_probe(u, dir, at) - lo) * (pos * n / 0.5);
  }
  if (x > n - 1) {
    at[1 - dir] = 1.0 - 0.5 / n;
    return hi + (sf_stag_field_probe(u, dir, at) - hi) * ((1.0 - pos) * n / 0.5);
  }
  const int k = (int)floor(x);
  const double w = x - k;
  at[1 - dir] = (k + 0.5) / n;
  const double a = sf_stag_field_probe(u, dir, at);
  at[1 - dir] = (k + 1.5) / n;
  return (1.0 - w) * a + w * sf_stag_field_probe(u, dir, at);
}

static double cavity_deviation(sf_test *t, int n, double t_end) {
  sf_stag_def def = {.dim = 2, .n = {n, n, 1}, .lo = {0, 0, 0}, .hi = {1, 1, 1}};
  sf_stag_step_def sd = fluid(1.0, 0.01);
  sd.wall_velocity[1][1][0] = 1.0;
  flow f = {0};
  flow_open(t, &f, &def, &sd);
  /* |u|, |v| <= 1 (the lid's speed bounds the flow's): dt (|u| + |v|) / h <= 0.9 */
  const double dt0 = 0.9 / (2.0 * n);
  const int steps = (int)ceil(t_end / dt0);
  flow_run(t, &f, steps, t_end / steps, sd.rho);
  ghia_row rows[64];
  double dev = 0.0;
  int m = read_ghia("ghia1982_u_vertical_centreline.csv", rows, 64);
  SF_CHECK(t, m > 10);
  for (int k = 0; k < m; k++)
    dev = fmax(dev, fabs(centre_line(f.u, 0, n, rows[k].pos, 0.0, 1.0) - rows[k].re100));
  m = read_ghia("ghia1982_v_horizontal_centreline.csv", rows, 64);
  SF_CHECK(t, m > 10);
  for (int k = 0; k < m; k++)
    dev = fmax(dev, fabs(centre_line(f.u, 1, n, rows[k].pos, 0.0, 0.0) - rows[k].re100));
  printf(
      "  cavity Re 100, %d^2, t = %g (%d steps): max deviation from Ghia et al. %.4f, max "
      "|D u| / bound %.3g\n",
      n, t_end, steps, dev, f.max_div_ratio);
  flow_close(&f);
  return dev;
}

/* The upwind advection's numerical viscosity |u| h / 2 makes the step first order in h here:
 * the deviation halves from 32^2 to 64^2 (ratio within 1.6 – 2.4: Ghia's own error, ~1e-3, and
 * the O(h^2) interpolation are ~10 % of it at 64^2), and is at most 0.03 and 0.015 (measured
 * 0.021 and 0.011 at t = 10; 0.0210 and 0.0106 at t = 15: steady to 2e-4). The collocated
 * solver (second-order Bell–Colella–Glaz advection) is held to 0.02 at 64^2 (test_continuum). */
static void cavity_re100_ghia(sf_test *t) {
  const double d32 = cavity_deviation(t, 32, 10.0), d64 = cavity_deviation(t, 64, 10.0);
  printf("  deviation ratio 32^2 / 64^2: %.2f\n", d32 / d64);
  SF_CHECK(t, d32 <= 0.03);
  SF_CHECK(t, d64 <= 0.015);
  SF_CHECK(t, d32 / d64 >= 1.6 && d32 / d64 <= 2.4);
}

static double stream(void *ctx, int dir, const double x[3]) {
  return dir == 0 ? 3.0 : -1.0;
}
static double not_a_number(void *ctx, int dir, const double x[3]) {
  (void)ctx, (void)dir, (void)x;
  return NAN;
}

static void dt_is_the_cfl_limit(sf_test *t) {
  sf_stag_def def = {.dim = 2, .n = {16, 8, 1}, .lo = {0, 0, 0}, .hi = {2, 1, 1}};
  flow f = {0};
  flow_open(t, &f, &def, &(sf_stag_step_def){.rho = 1, .eta = 1, .cfl = 0.5});
  SF_CHECK_CLOSE(t, sf_stag_step_dt(f.S, f.u, 7.0), 7.0, 0.0); /* at rest: dt_max */
  sf_stag_field_set(f.u, stream, NULL); /* (3, -1): rate 3 / h_0 + 1 / h_1 = 32 per time */
  SF_CHECK_REL(t, sf_stag_step_dt(f.S, f.u, 7.0), 0.5 / 32.0, 1e-15);
  SF_CHECK_CLOSE(t, sf_stag_step_dt(f.S, f.u, 1e-3), 1e-3, 0.0); /* dt_max when smaller */
  sf_stag_field_set(f.u, not_a_number, NULL); /* a blow-up: no stable step, not dt_max */
  SF_CHECK(t, isnan(sf_stag_step_dt(f.S, f.u, 7.0)));
  flow_close(&f);
}

static void bad_definitions_are_refused(sf_test *t) {
  sf_stag_def def = {.dim = 2, .n = {8, 8, 1}, .lo = {0, 0, 0}, .hi = {1, 1, 1}};
  sf_error err = {0};
  sf_stag *g = NULL;
  SF_CHECK(t, sf_stag_create(&def, &g, &err) == SF_OK);
  const sf_stag_step_def bad[3] = {{.rho = 0, .eta = 1, .cfl = 0.5},
                                   {.rho = 1, .eta = -1, .cfl = 0.5},
                                   {.rho = 1, .eta = 1, .cfl = 1.5}};
  const char *key[3] = {"rho", "eta", "cfl"};
  for (int i = 0; i < 3; i++) {
    sf_stag_step *S = NULL;
    SF_CHECK(t, sf_stag_step_create(g, &bad[i], &S, &err) == SF_ERR_INPUT);
    SF_CHECK(t, S == NULL);
    SF_CHECK(t, strstr(err.message, key[i]) != NULL);
    printf("  %s\n", err.message);
  }
  sf_stag_destroy(&g);
}

int main(int argc, char **argv) {
  sf_error err = {0};
  if (sf_parallel_init(NULL, &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    return 1;
  }
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(poiseuille_startup_first_order_in_time),
      SF_TEST_ENTRY(poiseuille_startup_3d_matches_2d),
      SF_TEST_ENTRY(taylor_green_stream_first_order),
      SF_TEST_ENTRY(divergence_at_tolerance_every_step),
      SF_TEST_ENTRY(cavity_re100_ghia),
      SF_TEST_ENTRY(dt_is_the_cfl_limit),
      SF_TEST_ENTRY(bad_definitions_are_refused),
  };
  const int code = sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
  sf_parallel_finalize();
  return code;
}
