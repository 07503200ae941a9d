/* test_stag_flow.c — the two-phase mu(I) granular flow on the staggered grid (stag_flow.h):
 * a closed silo at rest (the discrete hydrostatic column to round-off, no motion), the volume
 * balance of a discharging silo (round-off), a 3D silo of a few free-slip cells across against
 * the 2D one, and the Bagnold profile of mu(I) on an inclined plane (exact). One rank. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sf_test.h"
#include "siloflow/stag_flow.h"

static const sf_stag_solver_def TIGHT = {.rtol = 1e-12, .atol = 1e-50, .max_iterations = 500};

/* A small silo: 16 cells across L = 1, H = 2, filled to 1.5 (a cell face), the orifice
 * [0.125, 0.5] in the right wall (D = 0 closes it); light phase 1e-3, 1e-4 as continuum-2d. */
static sf_stag_flow_def small_silo(double D, int dim) {
  sf_continuum_params p = sf_continuum_default_params();
  p.nx = 16;
  p.H = 2.0;
  p.silo.H = 2.0;
  p.fill_height = 1.5;
  p.silo.orifice.y0 = 0.125;
  p.silo.orifice.D = D;
  p.light_density = 1e-3;
  p.light_viscosity = 1e-4;
  p.cfl = 0.5;
  sf_stag_flow_def def = sf_stag_flow_default_def(&p);
  def.dim = dim;
  def.nz = 4;
  def.poisson = TIGHT;
  def.viscous = TIGHT;
  return def;
}

static sf_stag_flow *open_flow(sf_test *t, const sf_stag_flow_def *def) {
  sf_error err = {0};
  sf_stag_flow *F = NULL;
  const sf_status st = sf_stag_flow_create(def, &F, &err);
  SF_CHECK(t, st == SF_OK);
  if (st != SF_OK) {
    fprintf(stderr, "  %s\n", err.message);
    sf_stag_flow_destroy(&F);
  }
  return F;
}

/* steps until t_end; false (and a failed check) on an error */
static bool run_to(sf_test *t, sf_stag_flow *F, double t_end) {
  sf_error err = {0};
  sf_stag_flow_set_stop_time(F, t_end);
  while (sf_stag_flow_time(F) < t_end) {
    sf_stag_flow_info info;
    const sf_status st = sf_stag_flow_step(F, &info, &err);
    SF_CHECK(t, st == SF_OK);
    if (st != SF_OK) {
      fprintf(stderr, "  %s\n", err.message);
      return false;
    }
  }
  return true;
}

/* The exact pressure of the column at rest: rho_l g (H - h_p) + g (h_p - y) in the grains
 * (g = 1), which the discrete hydrostatic state reproduces exactly when the surface is a cell
 * face (the face-mean density then integrates the piecewise-constant density exactly). */
typedef struct {
  double H, hp, rho_l;
} column;
static double column_pressure(void *ctx, int dir, const double x[3]) {
  const column *c = ctx;
  return x[1] < c->hp ? c->rho_l * (c->H - c->hp) + (c->hp - x[1]) : c->rho_l * (c->H - x[1]);
}

/* A closed silo (D = 0) starts at rest in its hydrostatic state and stays there: 20 steps of
 * dt_max. Velocity: round-off of the balance rho_f g = G p, ~1e-16 g dt per step, and the
 * solves' tolerance 1e-12 (bound 1e-12); pressure: the exact column to 1e-13 of its maximum. */
static void closed_silo_stays_at_rest(sf_test *t) {
  sf_stag_flow_def def = small_silo(0.0, 2);
  sf_stag_flow *F = open_flow(t, &def);
  if (!F) return;
  column c = {2.0, 1.5, 1e-3};
  const double pmax = column_pressure(&c, -1, (double[3]){0, 0, 0});
  const double e0 = sf_stag_field_max_error(sf_stag_flow_pressure(F), -1, column_pressure, &c);
  const double V0 = sf_stag_flow_volume(F);
  bool ok = true;
  for (int s = 0; s < 20 && ok; s++) ok = run_to(t, F, (s + 1) * def.prm.dt_max);
  const double umax = sf_stag_field_max_error(sf_stag_flow_velocity(F), -1, NULL, NULL);
  const double e = sf_stag_field_max_error(sf_stag_flow_pressure(F), -1, column_pressure, &c);
  printf(
      "  closed silo, t = %g: max |u| %.2e, pressure error %.2e (start %.2e) of %.3f, "
      "volume change %.1e\n",
      sf_stag_flow_time(F), umax, e, e0, pmax, sf_stag_flow_volume(F) - V0);
  SF_CHECK(t, e0 <= 1e-13 * pmax);
  SF_CHECK(t, e <= 1e-13 * pmax);
  SF_CHECK(t, umax <= 1e-12);
  SF_CHECK(t, fabs(sf_stag_flow_volume(F) - V0) <= 1e-14 * V0);
  sf_stag_flow_destroy(&F);
}

/* A closed pseudo-3D silo (W = 0.2, mu_w = 0.1: 2 L mu_w / W = 1) starts in the Janssen state
 * p(z) = p_l + (rho g / k)(1 - exp(-k z)), k = 2 mu_w / W, z the depth below the surface, p_l
 * the light phase's weight above it (the trapezoidal rule of the set-up is second order: 1e-3
 * of p at 16 cells, |k h|^2 / 12 = 3e-4). There the wall friction carries exactly the weight the
 * pressure gradient does not (the rule's face balance is the drag's face mean F_f), so every
 * face's friction-free prediction stops within the step and the implicit drag F_f / u_eps holds
 * the column: |u| <= u_eps (1e-4) after 50 steps. */
static double janssen(void *ctx, int dir, const double x[3]) {
  const column *c = ctx;
  const double k = 1.0, z = c->hp - x[1];
  return c->rho_l * (c->H - c->hp) + (1.0 - exp(-k * z)) / k;
}
static void pseudo3d_column_held_by_friction(sf_test *t) {
  sf_stag_flow_def def = small_silo(0.0, 2);
  def.prm.W = 0.2;
  def.prm.mu_w = 0.1;
  def.prm.silo.W = 0.2;
  def.prm.silo.dimension = SF_DIM_PSEUDO3D;
  sf_stag_flow *F = open_flow(t, &def);
  if (!F) return;
  column c = {2.0, 1.5, 1e-3};
  const double x0[3] = {0.5, 0.5 / 16, 0}; /* the bottom cell */
  const double p0 = sf_stag_field_probe(sf_stag_flow_pressure(F), -1, x0);
  const double pj = janssen(&c, -1, x0);
  bool ok = true;
  for (int s = 0; s < 50 && ok; s++) ok = run_to(t, F, (s + 1) * def.prm.dt_max);
  const double umax = sf_stag_field_max_error(sf_stag_flow_velocity(F), -1, NULL, NULL);
  printf(
      "  pseudo-3D closed silo: bottom pressure %.6f (Janssen %.6f, lithostatic %.6f), after "
      "50 steps max |u| %.3e (u_eps %.0e)\n",
      p0, pj, column_pressure(&c, -1, x0), umax, def.prm.u_eps);
  SF_CHECK_REL(t, p0, pj, 1e-3);
  SF_CHECK(t, umax <= def.prm.u_eps);
  sf_stag_flow_destroy(&F);
}

/* A discharging silo: the initial volume is the volume inside plus the volume that left through
 * the orifice, to 1e-12 relative (the VOF fluxes are the outflow, and the projection makes the
 * dilation term round-off); no grains leave through the top. */
static void discharge_volume_balance(sf_test *t) {
  sf_stag_flow_def def = small_silo(0.375, 2);
  sf_stag_flow *F = open_flow(t, &def);
  if (!F) return;
  const double V0 = sf_stag_flow_volume(F);
  run_to(t, F, 1.0);
  const double V = sf_stag_flow_volume(F), out = sf_stag_flow_volume_out(F);
  const double bal = V0 - V - out;
  printf(
      "  discharge to t = 1: V0 %.6f, inside %.6f, out %.6f (through the top %.1e), "
      "V0 - V - out %.2e, dilation %.2e\n",
      V0, V, out, sf_stag_flow_boundary_out(F) - out, bal, sf_stag_flow_dilation(F));
  SF_CHECK(t, out > 0.02); /* it discharges: D^1.5 sqrt(g) ~ 0.2 a time unit, after the start */
  SF_CHECK(t, fabs(bal) <= 1e-12 * V0);
  SF_CHECK(t, fabs(sf_stag_flow_boundary_out(F) - out) <= 1e-14 * V0);
  sf_stag_flow_destroy(&F);
}

/* The same silo in 3D, 4 cells across z between free-slip walls: the flow stays independent
 * of z and is the 2D flow, so the outflow per unit thickness and the largest velocity agree with
 * the 2D run to the solver tolerance (1e-12 relative per solve, accumulated over ~40 steps:
 * measured 1e-8 for the outflow, 1e-11 for the velocity; checked at 1e-7). */
static void silo_3d_matches_2d(sf_test *t) {
  double out[2], umax[2];
  for (int q = 0; q < 2; q++) {
    sf_stag_flow_def def = small_silo(0.375, q ? 3 : 2);
    sf_stag_flow *F = open_flow(t, &def);
    if (!F) return;
    run_to(t, F, 0.3);
    const double thickness = q ? def.nz * def.prm.L / def.prm.nx : 1.0;
    out[q] = sf_stag_flow_volume_out(F) / thickness;
    umax[q] = sf_stag_field_max_error(sf_stag_flow_velocity(F), -1, NULL, NULL);
    sf_stag_flow_destroy(&F);
  }
  printf("  outflow per thickness 2D %.12f, 3D %.12f; max |u| 2D %.12f, 3D %.12f\n", out[0], out[1],
         umax[0], umax[1]);
  SF_CHECK(t, out[0] > 0.0);
  SF_CHECK_REL(t, out[1], out[0], 1e-7);
  SF_CHECK_REL(t, umax[1], umax[0], 1e-7);
}

/* The discharge does not depend on the time step: the outflow of the small silo by t = 1 at
 * CFL 0.5 and 0.2. The open faces follow their own balance u_b^{n+1} = u_b^n + dt a_b(p^{n+1}),
 * whose steady state a_b = 0 holds at any dt; with the zero normal gradient u_b = u_in of the
 * viscous solve instead, a steady outflow needs a_b - a_in = (u_b - u_in) / dt, a pressure
 * error of order h^2 / dt at the orifice (measured: 0.029 against ~0.05 out by t = 1, and
 * Q_hb 0.59 / 0.53 at CFL 0.5 / 0.25 on 32 cells). The first-order splitting leaves O(dt):
 * required within 1 %. */
static void discharge_independent_of_dt(sf_test *t) {
  double out[2];
  const double cfl[2] = {0.5, 0.2};
  for (int q = 0; q < 2; q++) {
    sf_stag_flow_def def = small_silo(0.375, 2);
    def.prm.cfl = cfl[q];
    def.prm.dt_max = 0.05; /* the CFL number sets dt once it flows (0.01 would cap both) */
    sf_stag_flow *F = open_flow(t, &def);
    if (!F) return;
    run_to(t, F, 1.0);
    out[q] = -sf_stag_flow_volume_out(F);
    run_to(t, F, 2.0);
    out[q] += sf_stag_flow_volume_out(F);
    sf_stag_flow_destroy(&F);
  }
  printf("  out in 1 < t < 2: CFL 0.5 %.6f, CFL 0.2 %.6f, relative difference %.2e\n", out[0],
         out[1], out[0] / out[1] - 1.0);
  SF_CHECK(t, out[1] > 0.05);
  SF_CHECK_REL(t, out[0], out[1], 0.01);
}

/* ---- Bagnold inclined plane ------------------------------------------------------------
 * A layer of depth 1 on a plane of slope tan th = 0.5, periodic in x, free surface on top
 * (p = 0, no stress), no-slip floor: the mu(I) steady state (docs/matrix.md) is
 *   u(y) = (2/3) (I / d) sqrt(g cos th) (1 - (1 - y)^1.5),
 *   I = I0 (tan th - mu_s) / (mu_s + dmu - tan th).
 * Nothing advects (u = u(y)), so the steps are implicit and of dt = 1, 300 time units (the
 * approach to the steady state with the tangent viscosity ~0.01 takes ~200). The discrete
 * steady state is second order in the bulk; near the surface u'' ~ (1 - y)^(-1/2) is singular
 * and the cells there carry an O(h) error, as in the collocated solver (docs/continuum.md §6:
 * 0.65 % of u_s at 16 cells); required: below 2 % of u_s at 16 and 32 cells and decreasing. */
static double bagnold_exact(void *ctx, int dir, const double x[3]) {
  const double *c = ctx; /* u_s */
  return dir == 0 ? c[0] * (1.0 - pow(1.0 - x[1], 1.5)) : 0.0;
}

static double bagnold_error(sf_test *t, int ny, double *us) {
  const double tt = 0.5, th = atan(tt);
  sf_continuum_params p = sf_continuum_default_params();
  p.setup = SF_SETUP_CHANNEL;
  p.top_open = true;
  p.two_phase = false;
  p.advect_momentum = false;
  p.nx = 4;
  p.H = 1.0;
  p.L = 4.0 / ny;
  p.d = 0.1;
  p.gx = sin(th);
  p.gy = -cos(th);
  p.dt_max = 1.0;
  sf_stag_flow_def def = sf_stag_flow_default_def(&p);
  def.poisson = def.viscous = TIGHT;
  sf_stag_flow *F = open_flow(t, &def);
  if (!F) return INFINITY;
  run_to(t, F, 300.0);
  const double I = p.I0 * (tt - p.mu_s) / (p.mu_s + p.dmu - tt);
  *us = (2.0 / 3.0) * (I / p.d) * sqrt(cos(th));
  const double e = sf_stag_field_max_error(sf_stag_flow_velocity(F), -1, bagnold_exact, us);
  sf_stag_flow_destroy(&F);
  return e / *us;
}

static void bagnold_profile(sf_test *t) {
  double us;
  const double e16 = bagnold_error(t, 16, &us), e32 = bagnold_error(t, 32, &us);
  printf(
      "  Bagnold (tan 0.5, d 0.1): u_s %.4f, max error / u_s: 16 cells %.4f, 32 cells %.4f, "
      "order %.2f\n",
      us, e16, e32, log(e16 / e32) / log(2.0));
  SF_CHECK(t, e16 < 0.02);
  SF_CHECK(t, e32 < 0.02);
  SF_CHECK(t, e32 < e16);
}

static void bad_definitions_are_refused(sf_test *t) {
  const char *key[3] = {"dim", "cfl", "nz"};
  for (int i = 0; i < 3; i++) {
    sf_stag_flow_def def = small_silo(0.375, 2);
    if (i == 0) def.dim = 4;
    if (i == 1) def.prm.cfl = 1.5;
    if (i == 2) def.dim = 3, def.nz = 2;
    sf_error err = {0};
    sf_stag_flow *F = NULL;
    SF_CHECK(t, sf_stag_flow_create(&def, &F, &err) == SF_ERR_INPUT);
    SF_CHECK(t, F == NULL);
    SF_CHECK(t, strstr(err.message, key[i]) != NULL);
    printf("  %s\n", err.message);
  }
}

int main(int argc, char **argv) {
  sf_error err = {0};
  if (sf_parallel_init(NULL, &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    return 1;
  }
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(closed_silo_stays_at_rest),        SF_TEST_ENTRY(discharge_volume_balance),
      SF_TEST_ENTRY(pseudo3d_column_held_by_friction), SF_TEST_ENTRY(silo_3d_matches_2d),
      SF_TEST_ENTRY(discharge_independent_of_dt),      SF_TEST_ENTRY(bagnold_profile),
      SF_TEST_ENTRY(bad_definitions_are_refused),
  };
  const int code = sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
  sf_parallel_finalize();
  return code;
}
