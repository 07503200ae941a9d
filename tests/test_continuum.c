/* test_continuum.c — validation of the continuum solver against exact and published answers.
 *
 *  * plane Poiseuille (periodic channel, body force): exact parabola, second order;
 *  * lid-driven cavity Re = 100 against Ghia, Ghia & Shin (1982) centre lines (Re = 1000 slow);
 *  * Bagnold profile of mu(I) on an inclined plane (docs/matrix.md, exact) and rest below mu_s;
 *  * Hele-Shaw side-wall friction on a sliding layer (analytic acceleration, held at rest);
 *  * a closed silo stays at rest with a flat surface (balanced force, VOF);
 *  * volume balance of a discharging silo (VOF face fluxes), checkpoint bit-identity,
 *    independence of the OpenMP thread count, a NaN reported as a numerical error;
 *  * the implicit full-stress operator alone: second order on a manufactured solution, and
 *    convergence of its solve for the silo's contrasts (viscosity 1e7, density 1e4).
 * Tolerances are justified next to each check. */
#define _GNU_SOURCE /* fegetexcept / fedisableexcept: debug builds trap FP exceptions */
#include <fenv.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "continuum/continuum_internal.h"
#include "ghia_data.h"
#include "sf_test.h"
#include "siloflow/arena.h"
#include "siloflow/continuum.h"

static sf_continuum *make(const sf_continuum_params *p, sf_arena **arena) {
  *arena = sf_arena_create(1 << 22);
  sf_continuum *s = NULL;
  sf_error err;
  if (sf_continuum_create(p, *arena, NULL, &s, &err) != SF_OK) {
    fprintf(stderr, "create: %s\n", err.message);
    abort();
  }
  return s;
}

static bool run_until(sf_test *t, sf_continuum *s, sf_real t_end, sf_continuum_stats *last) {
  sf_error err;
  sf_continuum_set_stop_time(s, t_end);
  while (sf_continuum_time(s) < t_end * (1 - 1e-12)) {
    if (sf_continuum_step(s, last, &err) != SF_OK) {
      fprintf(stderr, "step: %s\n", err.message);
      SF_CHECK(t, !"step failed");
      return false;
    }
  }
  return true;
}

static sf_real cell(const sf_continuum *s, sf_continuum_field_id f, int i, int j) {
  return sf_continuum_field(s, f)[sf_continuum_index(sf_continuum_nx(s), i, j)];
}

/* ---- Poiseuille ---- */

static sf_real poiseuille_error(int ny) {
  sf_continuum_params p = sf_continuum_default_params();
  p.setup = SF_SETUP_CHANNEL;
  p.top_open = false;
  p.two_phase = false;
  p.rheology = SF_RHEOLOGY_NEWTONIAN;
  p.newtonian_viscosity = 1.0;
  p.nx = 4;
  p.L = 4.0 / ny;
  p.H = 1.0;
  p.gx = 1.0;
  p.gy = -1.0;
  p.dt_max = 0.2;
  p.cfl = 0.8;
  sf_arena *a;
  sf_continuum *s = make(&p, &a);
  sf_test dummy = {"poiseuille", 0};
  run_until(&dummy, s, 20.0, NULL);
  sf_real e = 0, h = sf_continuum_h(s);
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < p.nx; i++) {
      sf_real y = (j + 0.5) * h, ex = 0.5 * y * (1.0 - y);
      e = fmax(e, fabs(cell(s, SF_FIELD_U, i, j) - ex));
      e = fmax(e, fabs(cell(s, SF_FIELD_V, i, j)));
    }
  sf_arena_destroy(&a);
  return dummy.failures ? INFINITY : e;
}

/* The exact profile u = G y (H - y) / (2 nu) (G = 1, nu = 1, H = 1, umax = 0.125). The
 * three-point interior stencil is exact for a parabola; the wall closure (ghost = -u) is not,
 * which leaves an O(h^2) error: the error ratio per refinement must be close to 4 (order > 1.8)
 * and the error at 32 cells below 0.13 h^2 (the closure leaves a nearly uniform offset of
 * G h^2 / (8 nu) = 0.125 h^2). */
static void poiseuille_second_order(sf_test *t) {
  sf_real e1 = poiseuille_error(16), e2 = poiseuille_error(32);
  printf("    Poiseuille max error: 16 cells %.3e, 32 cells %.3e, order %.2f\n", e1, e2,
         log2(e1 / e2));
  SF_CHECK(t, log2(e1 / e2) > 1.8);
  SF_CHECK(t, e2 < 0.13 / (32.0 * 32.0));
}

/* ---- lid-driven cavity ---- */

/* linear interpolation of the cell-centred profile along a line */
static sf_real interp(const sf_real *vals, int n, sf_real pos) {
  sf_real x = pos * n - 0.5;
  if (x <= 0) return vals[0] * (pos * n) / 0.5 * (pos > 0);
  if (x >= n - 1) return vals[n - 1];
  int k = (int)floor(x);
  sf_real w = x - k;
  return (1 - w) * vals[k] + w * vals[k + 1];
}

static void cavity(sf_test *t, int n, double re, int column, sf_real tol, sf_real t_end) {
  sf_continuum_params p = sf_continuum_default_params();
  p.setup = SF_SETUP_BOX;
  p.lid_velocity = 1.0;
  p.two_phase = false;
  p.rheology = SF_RHEOLOGY_NEWTONIAN;
  p.newtonian_viscosity = 1.0 / re;
  p.nx = n;
  p.L = 1.0;
  p.H = 1.0;
  p.gy = 0.0;
  p.cfl = 0.8;
  p.dt_max = 0.05;
  p.threads = 1; /* small grid: threads only add overhead */
  sf_arena *a;
  sf_continuum *s = make(&p, &a);
  if (!run_until(t, s, t_end, NULL)) return;
  /* u on x = 0.5 (mean of columns n/2 - 1 and n/2), v on y = 0.5 */
  sf_real ucol[4096], vrow[4096];
  for (int k = 0; k < n; k++) {
    ucol[k] = 0.5 * (cell(s, SF_FIELD_U, n / 2 - 1, k) + cell(s, SF_FIELD_U, n / 2, k));
    vrow[k] = 0.5 * (cell(s, SF_FIELD_V, k, n / 2 - 1) + cell(s, SF_FIELD_V, k, n / 2));
  }
  ghia_row rows[64];
  sf_real dev = 0;
  int m = read_ghia("ghia1982_u_vertical_centreline.csv", rows, 64);
  SF_CHECK(t, m > 10);
  for (int k = 0; k < m; k++) {
    sf_real ref = column == 0 ? rows[k].re100 : rows[k].re1000;
    sf_real ours = rows[k].pos >= 1.0 ? 1.0 : interp(ucol, n, rows[k].pos);
    dev = fmax(dev, fabs(ours - ref));
  }
  m = read_ghia("ghia1982_v_horizontal_centreline.csv", rows, 64);
  SF_CHECK(t, m > 10);
  for (int k = 0; k < m; k++) {
    sf_real ref = column == 0 ? rows[k].re100 : rows[k].re1000;
    sf_real ours = rows[k].pos >= 1.0 ? 0.0 : interp(vrow, n, rows[k].pos);
    dev = fmax(dev, fabs(ours - ref));
  }
  printf("    cavity Re %.0f, %dx%d: max deviation from Ghia et al. %.4f (%ld steps)\n", re, n, n,
         dev, sf_continuum_steps(s));
  SF_CHECK(t, dev < tol);
  sf_arena_destroy(&a);
}

/* Ghia's 129x129 multigrid solution is itself second-order accurate (its own error ~1e-3 at
 * Re 100); ours at 64x64 has O(h^2) errors of about (1/64)^2 times the velocity curvature
 * scale (~30 near the lid), i.e. ~0.01, plus the interpolation of the cell-centred profile
 * (linear, O(h^2)). We require a maximum deviation below 0.02 (the figure). */
static void cavity_re100_ghia(sf_test *t) {
  cavity(t, 64, 100.0, 0, 0.02, 15.0);
}

/* Re = 1000 (slow tier): boundary layers ~3 times thinner than at Re 100, so at 128 x 128 (half
 * Ghia's spacing) the O(h^2) error is of the same size as Re 100 at 64 x 64: the same bound,
 * max deviation < 0.02, after t = 60 (measured 0.012, 9000 steps, about 3 minutes on one core).
 * Not run by default: only `test_continuum cavity_re1000_ghia` (CTest with SF_SLOW_TESTS). */
static void cavity_re1000_ghia(sf_test *t) {
  cavity(t, 128, 1000.0, 1, 0.02, 60.0);
}

/* ---- Bagnold inclined plane ---- */

static sf_continuum *incline(sf_real tan_theta, int ny, sf_arena **a) {
  sf_continuum_params p = sf_continuum_default_params();
  p.setup = SF_SETUP_CHANNEL;
  p.top_open = true;
  p.two_phase = false;
  p.nx = 4;
  p.H = 1.0;
  p.L = 4.0 / ny;
  p.d = 0.1;
  sf_real th = atan(tan_theta);
  p.gx = sin(th);
  p.gy = -cos(th);
  p.advect_momentum = false; /* u = u(z), v = 0: advection vanishes; no CFL limit then */
  p.dt_max = 1.0;            /* implicit steps: the slow approach to the steady state (the
                              * mu(I) tangent viscosity is ~0.01) takes ~200 time units */
  p.cfl = 0.9;
  p.viscous_tolerance = 1e-8;
  p.mg_tolerance = 1e-8;
  return make(&p, a);
}

/* Exact (docs/matrix.md): u(z) = (2/3) (I/d) sqrt(g cos th) (h^1.5 - (h - z)^1.5),
 * I = I0 (tan th - mu_s) / (mu_s + dmu - tan th). The discrete steady state has O(h^2) errors
 * in the bulk; near the free surface u'' ~ (h - z)^-1/2 is singular and the zero-gradient
 * closure of D2 in the top cell adds an O(h) error to the stress there, and the wall closure
 * of D2 in the bottom cell another O(h) one (I there is 3% high at 16 cells). Measured: 0.65%
 * of u_s at 16 cells; we require < 2% of u_s at 16 and 32 cells and that the error decreases
 * with refinement. */
static sf_real bagnold_error(sf_test *t, int ny, sf_real *u_s_out) {
  const sf_real tt = 0.5, mu_s = 0.4, dmu = 0.28, I0 = 0.4, d = 0.1;
  sf_arena *a;
  sf_continuum *s = incline(tt, ny, &a);
  run_until(t, s, 300.0, NULL);
  sf_real I = I0 * (tt - mu_s) / (mu_s + dmu - tt), cth = cos(atan(tt));
  sf_real us = (2.0 / 3.0) * (I / d) * sqrt(cth);
  sf_real e = 0, h = sf_continuum_h(s);
  for (int j = 0; j < ny; j++) {
    sf_real z = (j + 0.5) * h;
    sf_real ex = (2.0 / 3.0) * (I / d) * sqrt(cth) * (1.0 - pow(1.0 - z, 1.5));
    for (int i = 0; i < 4; i++) e = fmax(e, fabs(cell(s, SF_FIELD_U, i, j) - ex));
  }
  sf_arena_destroy(&a);
  *u_s_out = us;
  return e / us;
}

static void bagnold_profile(sf_test *t) {
  sf_real us, e16 = bagnold_error(t, 16, &us), e32 = bagnold_error(t, 32, &us);
  printf(
      "    Bagnold (tan 0.5, d 0.1 h): u_s %.4f, max error / u_s: 16 cells %.4f, 32 cells %.4f\n",
      us, e16, e32);
  SF_CHECK(t, e16 < 0.02);
  SF_CHECK(t, e32 < 0.02);
  SF_CHECK(t, e32 < e16);
}

/* Below mu_s (tan th = 0.3) the yield criterion is never met: eta stays at the cap eta_max,
 * so the regularised layer creeps as a Newtonian film of viscosity eta_max, whose exact surface
 * speed is g sin th h^2 / (2 eta_max) = 1.4e-3 for eta_max = 100. We require max|u| below
 * 1.1 times that bound (the regularisation's creep) and v below 1e-10. */
static void bagnold_rest_below_mu_s(sf_test *t) {
  sf_arena *a;
  sf_continuum *s = incline(0.3, 16, &a);
  run_until(t, s, 5.0, NULL);
  sf_real umax = 0, vmax = 0;
  for (int j = 0; j < 16; j++)
    for (int i = 0; i < 4; i++) {
      umax = fmax(umax, fabs(cell(s, SF_FIELD_U, i, j)));
      vmax = fmax(vmax, fabs(cell(s, SF_FIELD_V, i, j)));
    }
  sf_real bound = sin(atan(0.3)) / (2.0 * 100.0);
  printf("    slope 0.3 < mu_s: max u %.3e (creep bound %.3e), max v %.1e\n", umax, bound, vmax);
  SF_CHECK(t, umax < 1.1 * bound);
  SF_CHECK(t, vmax < 1e-10);
  sf_arena_destroy(&a);
}

/* ---- Hele-Shaw side-wall friction ---- */

/* A layer of depth 1 on a slope with tan th = 0.5, nearly inviscid (eta = 1e-4), in a cell of
 * thickness W with wall friction mu_w: at depth h - y the friction is 2 mu_w p / W with
 * p = g cos th (1 - y), so each horizontal slice moves on its own:
 *   du/dt = g sin th - 2 mu_w g cos th (1 - y) / W   where this is > 0 (sliding),
 *   u = 0 where it is < 0 (held by friction).
 * With 2 L mu_w / W = 4 the transition depth is 1 - y = sin / (4 cos) = 0.125. At t = 1:
 * sliding cells (rate > 0.25 g sin th) must match rate * t within 2% (the viscous coupling
 * between slices, eta t / h^2 ~ 0.1 of a cell, and the first step), held cells (friction
 * capacity > 1.25 times the drive) must stay below 3 u_eps. Then 2 L mu_w / W = 50 (the
 * thin-silo range), with the drive gx = 1 and gy = -0.2 so that the transition is at
 * 1 - y = 0.1: the same checks. */
static void hele_shaw(sf_test *t, sf_real W, sf_real gx, sf_real gy, sf_real *rate_err,
                      sf_real *held_max, int *n_slide, int *n_held) {
  sf_continuum_params p = sf_continuum_default_params();
  p.setup = SF_SETUP_CHANNEL;
  p.top_open = true;
  p.two_phase = false;
  p.rheology = SF_RHEOLOGY_NEWTONIAN;
  p.newtonian_viscosity = 1e-4;
  p.nx = 4;
  p.H = 1.0;
  p.L = 4.0 / 32;
  p.gx = gx;
  p.gy = gy;
  p.W = W;
  p.mu_w = 0.1;
  p.u_eps = 1e-4;
  p.dt_max = 0.01;
  p.cfl = 0.9;
  sf_arena *a;
  sf_continuum *s = make(&p, &a);
  run_until(t, s, 1.0, NULL);
  sf_real h = sf_continuum_h(s);
  *rate_err = 0;
  *held_max = 0;
  *n_slide = *n_held = 0;
  for (int j = 2; j < 32; j++) {
    sf_real y = (j + 0.5) * h;
    sf_real drive = gx, fric = 2 * p.mu_w * (-gy) * (1 - y) / W;
    sf_real u = cell(s, SF_FIELD_U, 1, j);
    if (drive - fric > 0.25 * drive) {
      *rate_err = fmax(*rate_err, fabs(u - (drive - fric)) / (drive - fric));
      ++*n_slide;
    } else if (fric > 1.25 * drive) {
      *held_max = fmax(*held_max, fabs(u));
      ++*n_held;
    }
  }
  sf_arena_destroy(&a);
}

static void hele_shaw_sliding_layer(sf_test *t) {
  const sf_real th = atan(0.5);
  const sf_real Ws[2] = {0.05, 0.004}, gxs[2] = {sin(th), 1.0}, gys[2] = {-cos(th), -0.2};
  for (int k = 0; k < 2; k++) {
    sf_real re, hm;
    int ns, nh;
    hele_shaw(t, Ws[k], gxs[k], gys[k], &re, &hm, &ns, &nh);
    printf(
        "    Hele-Shaw 2 L mu_w / W = %.0f: sliding rate error %.4f (%d cells), held max |u| "
        "%.2e (%d cells)\n",
        0.2 / Ws[k], re, ns, hm, nh);
    SF_CHECK(t, ns >= 2 && nh >= 20);
    SF_CHECK(t, re < 0.02);
    SF_CHECK(t, hm < 3e-4);
  }
}

/* ---- silo ---- */

static sf_continuum_params small_silo(int nx) {
  sf_continuum_params p = sf_continuum_default_params();
  p.nx = nx;
  p.H = 2.0;
  p.fill_height = 1.8;
  p.silo.orifice.y0 = 0.125;
  p.silo.orifice.D = 0.5;
  p.d = 1.0 / 30.0;
  return p;
}

/* Closed silo (D = 0) from the discrete hydrostatic state: gravity is balanced face by face,
 * so the velocity stays at the level of the solver tolerance (div ~ 1e-6 relative); we require
 * max|u| < 1e-6 after 100 steps and a surface height equal to h_p within 1e-9 everywhere. */
static void closed_silo_at_rest(sf_test *t) {
  sf_continuum_params p = small_silo(32);
  p.silo.orifice.D = 0.0;
  p.dt_max = 0.01;
  sf_arena *a;
  sf_continuum *s = make(&p, &a);
  sf_continuum_stats st;
  run_until(t, s, 1.0, &st);
  printf("    closed silo after t = 1 (%ld steps): max speed %.2e\n", sf_continuum_steps(s),
         st.u_max);
  SF_CHECK(t, st.u_max < 1e-6);
  const sf_real *f = sf_continuum_field(s, SF_FIELD_F);
  sf_real hmax = 0, h = sf_continuum_h(s);
  for (int i = 0; i < 32; i++) {
    sf_real col = 0;
    for (int j = 0; j < sf_continuum_ny(s); j++) col += f[sf_continuum_index(32, i, j)] * h;
    hmax = fmax(hmax, fabs(col - p.fill_height));
  }
  SF_CHECK(t, hmax < 1e-9);
  sf_arena_destroy(&a);
}

/* Pseudo-3D silo, closed (D = 0), 2 L mu_w / W = 2: the initial state is Janssen's (solver.c),
 *   p(z) = rho g lambda (1 - exp(-z / lambda)),  lambda = W / (2 mu_w) = 0.5 L,  z the depth,
 * in which the side walls carry the weight that the pressure gradient does not. Checks: the
 * initial pressure at the bottom against the formula (trapezoidal rule, error (h^2/12) |p''| z
 * ~ 3e-4 plus the interface cell, O(h) times exp(-z/lambda) ~ 1e-3 relative: we require 1 %,
 * the lithostatic value being 3.6 times larger); then the column must stay held by friction:
 * after t = 1 max|u| < 3 u_eps (friction stops a cell within a step to speed u_eps, as in
 * hele_shaw_sliding_layer). The pressure of the held column is not checked after t = 0: the
 * regularised friction (beta u, no static friction at u = 0) lets it creep at up to u_eps and
 * incompressibility turns that creep into pressure, back towards lithostatic (measured: +155 %
 * at t = 1; docs/continuum.md §12). */
static void janssen_silo_at_rest(sf_test *t) {
  sf_continuum_params p = small_silo(32);
  p.silo.orifice.D = 0.0;
  p.dt_max = 0.01;
  p.W = 0.1;
  p.mu_w = 0.1;
  sf_arena *a;
  sf_continuum *s = make(&p, &a);
  const sf_real lam = p.W / (2.0 * p.mu_w), h = sf_continuum_h(s);
  const sf_real z = p.fill_height - 0.5 * h, pj = lam * (1.0 - exp(-z / lam));
  const size_t c0 = sf_continuum_index(32, 16, 0);
  sf_real e0 = fabs(sf_continuum_field(s, SF_FIELD_P)[c0] / pj - 1.0);
  sf_continuum_stats st;
  run_until(t, s, 1.0, &st);
  sf_real e1 = fabs(sf_continuum_field(s, SF_FIELD_P)[c0] / pj - 1.0);
  printf(
      "    Janssen silo: bottom pressure deviation %.2e at t = 0, %.2e at t = 1 (%ld steps), "
      "max speed %.2e (u_eps %.0e)\n",
      e0, e1, sf_continuum_steps(s), st.u_max, p.u_eps);
  SF_CHECK(t, e0 < 0.01);
  SF_CHECK(t, st.u_max < 3.0 * p.u_eps);
  sf_arena_destroy(&a);
}

/* Pseudo-3D silo discharging through D = 0.25 L at 2 L mu_w / W = 5 (W = 0.04 L, mu_w = 0.1),
 * 32 cells, steps of 0.016 sqrt(L/g) (5 ms for L = 1 m). Above the orifice the column slides
 * down at the Coulomb limit, so its pressure must be Janssen's saturated value
 * p_J = rho g W / (2 mu_w) = 0.2 (the walls carry the weight, the pressure gradient almost
 * none; 1.9 L below the surface the profile is within e^(-9.5) of saturation), whatever the
 * step. With the friction lagging the pressure by a step the pressure of the sliding column
 * oscillates from step to step by several times p_J (docs/continuum.md §12: -15 to +21 kPa
 * against 2.9 kPa); with the friction of the sliding faces implicit in the pressure
 * (friction.c) it is smooth. Checks on the axis cell at y = 2 L, every step of t in [0.5, 1.5]:
 * |p / p_J - 1| < 0.3 and a step-to-step change below 5 % of p_J. Measured: p / p_J falls
 * smoothly from 0.99 to 0.78 while the discharge starts (t = 0.5 - 0.9: the column accelerates,
 * so less friction, less pressure) and recovers to 0.85, at most 2.1 % of p_J per step; the
 * lagged variant (run and printed for the record, not checked) stays near 1.25 p_J and then
 * jumps to 4.7 p_J, 3.7 p_J in one step. */
static sf_real sliding_column_pressure(bool implicit_p, sf_real *max_jump, long *steps) {
  sf_continuum_params p = small_silo(32);
  p.H = 4.0;
  p.fill_height = 3.9;
  p.silo.orifice.y0 = 0.1;
  p.silo.orifice.D = 0.25;
  p.d = 1.0 / 90.0;
  p.W = 0.04;
  p.mu_w = 0.1;
  p.dt_max = 0.016;
  p.friction_implicit_p = implicit_p;
  sf_arena *a;
  sf_continuum *s = make(&p, &a);
  const sf_real pj = p.W / (2.0 * p.mu_w);
  sf_real dev = 0, prev = NAN;
  *max_jump = 0;
  sf_continuum_set_stop_time(s, 1.5);
  sf_error err;
  sf_continuum_stats st;
  while (sf_continuum_time(s) < 1.5 * (1 - 1e-12)) {
    if (sf_continuum_step(s, &st, &err) != SF_OK) {
      fprintf(stderr, "step: %s\n", err.message);
      dev = INFINITY;
      break;
    }
    if (sf_continuum_time(s) < 0.5) continue;
    sf_real pc = cell(s, SF_FIELD_P, 16, 64);
    dev = fmax(dev, fabs(pc / pj - 1.0));
    if (prev == prev) *max_jump = fmax(*max_jump, fabs(pc - prev) / pj);
    prev = pc;
  }
  *steps = sf_continuum_steps(s);
  sf_arena_destroy(&a);
  return dev;
}

static void sliding_column_keeps_janssen_pressure(sf_test *t) {
  sf_real jump_i, jump_l;
  long n_i, n_l;
  sf_real dev_i = sliding_column_pressure(true, &jump_i, &n_i);
  sf_real dev_l = sliding_column_pressure(false, &jump_l, &n_l);
  printf(
      "    sliding column, axis at y = 2 L, t in [0.5, 1.5]: max |p/p_J - 1| %.3g, largest "
      "step-to-step change %.3g p_J (%ld steps); friction lagging the pressure: %.3g, "
      "%.3g p_J\n",
      dev_i, jump_i, n_i, dev_l, jump_l);
  SF_CHECK(t, dev_i < 0.3);
  SF_CHECK(t, jump_i < 0.05);
}

/* Discharging silo: grain area inside + cumulative outflow through the orifice - cumulative
 * dilation (VOF's c div u term, from the projection tolerance) must equal the initial area to
 * round-off (1e-12 relative: a few hundred steps of sums of O(1) areas); outflow must be
 * positive. Then the checkpoint: save at step 50, run 20 more, restore, rerun 20: bit-identical
 * fields. */
static void silo_volume_balance_and_restart(sf_test *t) {
  sf_continuum_params p = small_silo(32);
  sf_arena *a;
  sf_continuum *s = make(&p, &a);
  sf_real v0 = sf_continuum_grain_volume(s), out = 0, dil = 0;
  sf_error err;
  sf_continuum_stats st;
  for (int k = 0; k < 50; k++) {
    if (sf_continuum_step(s, &st, &err) != SF_OK) {
      SF_CHECK(t, !"step failed");
      return;
    }
    out += st.outflow_boundary;
    dil += st.dilation;
  }
  sf_real bal = sf_continuum_grain_volume(s) + out - dil - v0;
  printf("    silo: t %.3f, outflow %.5f, balance %.2e, dilation %.2e\n", sf_continuum_time(s), out,
         bal, dil);
  SF_CHECK(t, out > 0);
  SF_CHECK(t, fabs(bal) < 1e-12 * v0);
  size_t n = sf_continuum_state_size(s);
  void *buf = malloc(n);
  sf_continuum_state_save(s, buf);
  for (int k = 0; k < 20; k++) sf_continuum_step(s, &st, &err);
  size_t fs = sf_continuum_field_size(s);
  sf_real *u1 = malloc(sizeof(sf_real) * fs), *f1 = malloc(sizeof(sf_real) * fs);
  memcpy(u1, sf_continuum_field(s, SF_FIELD_U), sizeof(sf_real) * fs);
  memcpy(f1, sf_continuum_field(s, SF_FIELD_F), sizeof(sf_real) * fs);
  sf_real t1 = sf_continuum_time(s);
  SF_CHECK(t, sf_continuum_state_load(s, buf, n, &err) == SF_OK);
  for (int k = 0; k < 20; k++) sf_continuum_step(s, &st, &err);
  SF_CHECK(t, sf_continuum_time(s) == t1);
  SF_CHECK(t, memcmp(u1, sf_continuum_field(s, SF_FIELD_U), sizeof(sf_real) * fs) == 0);
  SF_CHECK(t, memcmp(f1, sf_continuum_field(s, SF_FIELD_F), sizeof(sf_real) * fs) == 0);
  free(buf);
  free(u1);
  free(f1);
  sf_arena_destroy(&a);
}

/* A NaN in the state stops the step with SF_ERR_NUMERIC (exit status 3), a message naming the
 * time, and the state (time, step count) left as it was. */
static void silo_nan_is_a_numeric_error(sf_test *t) {
  sf_continuum_params p = small_silo(32);
  sf_arena *a;
  sf_continuum *s = make(&p, &a);
  sf_error err;
  for (int k = 0; k < 5; k++) SF_CHECK(t, sf_continuum_step(s, NULL, &err) == SF_OK);
  sf_real t0 = sf_continuum_time(s);
  int traps = fegetexcept(); /* debug builds trap FP exceptions: this test makes them */
  fedisableexcept(FE_ALL_EXCEPT);
  sf_continuum_field_mut(s, SF_FIELD_U)[sf_continuum_index(32, 10, 20)] = NAN;
  sf_status st = sf_continuum_step(s, NULL, &err);
  feclearexcept(FE_ALL_EXCEPT);
  if (traps > 0) feenableexcept(traps);
  SF_CHECK_INT(t, st, SF_ERR_NUMERIC);
  SF_CHECK_INT(t, sf_status_exit_code(st), 3);
  SF_CHECK(t, strstr(err.message, "t = ") != NULL);
  SF_CHECK(t, sf_continuum_time(s) == t0 && sf_continuum_steps(s) == 5);
  sf_arena_destroy(&a);
}

/* ---- the implicit viscous operator alone (full stress, multigrid + BiCGStab) ---- */

typedef struct visc_problem {
  sf_arena *arena;
  sf_mg *mg;
  sf_viscous v;
  sf_real *eta, *c0, *x, *b, *w;
  int n;
} visc_problem;

static void visc_setup(visc_problem *vp, int n) {
  vp->n = n;
  vp->arena = sf_arena_create(1 << 22);
  sf_mg_def d = sf_mg_default_def(n, n, 1.0 / n);
  d.ncomp = 2;
  d.max_coarse_unknowns = 256;
  sf_error err;
  if (sf_mg_create(&d, vp->arena, &vp->mg, &err) != SF_OK) abort();
  for (int k = 0; k < n; k++)
    for (int c = 0; c < 2; c++)
      for (int side = 0; side < SF_SIDE_COUNT; side++)
        sf_mg_set_bc(vp->mg, c, (sf_side)side, k, SF_BC_DIRICHLET);
  sf_mg_update_bc(vp->mg);
  if (sf_viscous_init(&vp->v, vp->mg, vp->arena, &err) != SF_OK) abort();
  size_t pl = sf_mg_get_level(vp->mg, 0)->plane;
  /* zeroed: x is the initial guess, and the tests fill the interior cells only */
  vp->eta = sf_arena_doubles_zeroed(vp->arena, pl);
  vp->c0 = sf_arena_doubles_zeroed(vp->arena, pl);
  vp->x = sf_arena_doubles_zeroed(vp->arena, 2 * pl);
  vp->b = sf_arena_doubles_zeroed(vp->arena, 2 * pl);
  vp->w = sf_arena_doubles_zeroed(vp->arena, 2 * pl);
}

/* Constant eta = 1, c0 = 1, u = sin(pi x) sin(pi y), v = sin(2 pi x) sin(pi y) (zero on the
 * walls): A(u) = c0 u - eta (lap u + grad div u) evaluated analytically. Every term of the
 * discrete operator, the cross terms included, is a centred second-order difference, and the
 * dropped boundary cross terms vanish exactly for no-slip walls, so the error ratio between 32
 * and 64 cells must be close to 4 (order > 1.8). */
static sf_real visc_manufactured_error(int n) {
  visc_problem vp;
  visc_setup(&vp, n);
  const sf_real pi = 3.14159265358979323846, h = 1.0 / n;
  const sf_mg_level *L = sf_mg_get_level(vp.mg, 0);
  for (int j = 0; j < n; j++)
    for (int i = 0; i < n; i++) {
      size_t c = sf_mg_index(L->stride, i, j);
      sf_real X = (i + 0.5) * h, Y = (j + 0.5) * h;
      sf_real u = sin(pi * X) * sin(pi * Y), v = sin(2 * pi * X) * sin(pi * Y);
      sf_real ddx =
          -pi * pi * sin(pi * X) * sin(pi * Y) + 2 * pi * pi * cos(2 * pi * X) * cos(pi * Y);
      sf_real ddy = pi * pi * cos(pi * X) * cos(pi * Y) - pi * pi * sin(2 * pi * X) * sin(pi * Y);
      vp.eta[c] = 1.0;
      vp.c0[c] = 1.0;
      vp.b[c] = u - (-2 * pi * pi * u + ddx);
      vp.b[c + L->plane] = v - (-5 * pi * pi * v + ddy);
    }
  sf_viscous_update(&vp.v, vp.eta, vp.c0);
  sf_mg_operator op = sf_viscous_operator(&vp.v);
  sf_mg_options o = sf_mg_default_options();
  o.tolerance = 1e-11;
  sf_mg_stats st;
  sf_error err;
  sf_mg_solve(vp.mg, &op, vp.x, vp.b, &o, &st, &err);
  sf_real e = 0;
  for (int j = 0; j < n; j++)
    for (int i = 0; i < n; i++) {
      size_t c = sf_mg_index(L->stride, i, j);
      sf_real X = (i + 0.5) * h, Y = (j + 0.5) * h;
      e = fmax(e, fabs(vp.x[c] - sin(pi * X) * sin(pi * Y)));
      e = fmax(e, fabs(vp.x[c + L->plane] - sin(2 * pi * X) * sin(pi * Y)));
    }
  sf_arena_destroy(&vp.arena);
  return e;
}

static void viscous_operator_second_order(sf_test *t) {
  sf_real e1 = visc_manufactured_error(32), e2 = visc_manufactured_error(64);
  printf("    full-stress operator: error 32 cells %.3e, 64 cells %.3e, order %.2f\n", e1, e2,
         log2(e1 / e2));
  SF_CHECK(t, log2(e1 / e2) > 1.8);
}

/* The silo's contrasts: eta = 100 (grains at the cap) below an oblique interface and 1e-5
 * (light fluid) above, a 1e7 ratio; c0 = rho/dt with rho = 1 and 1e-4 (dt = 0.005); a smooth
 * right side. The solve (BiCGStab + V-cycle, residual weighted by 1/diagonal as in the solver)
 * must reach 1e-8 within 40 V-cycles at 64, 128 and 256 cells, and the mean reduction per
 * V-cycle must stay below 0.3 (measured 0.16, 0.18, 0.21), independent of resolution within 0.1. */
static void viscous_solver_contrast_1e7(sf_test *t) {
  sf_real first = 0;
  for (int n = 64; n <= 256; n *= 2) {
    visc_problem vp;
    visc_setup(&vp, n);
    const sf_real h = 1.0 / n;
    const sf_mg_level *L = sf_mg_get_level(vp.mg, 0);
    for (int j = 0; j < n; j++)
      for (int i = 0; i < n; i++) {
        size_t c = sf_mg_index(L->stride, i, j);
        sf_real X = (i + 0.5) * h, Y = (j + 0.5) * h;
        bool grains = Y < 0.5 + 0.2 * X;
        vp.eta[c] = grains ? 100.0 : 1e-5;
        vp.c0[c] = (grains ? 1.0 : 1e-4) / 0.005;
        vp.b[c] = vp.c0[c] * cos(3 * X) * sin(2 * Y);
        vp.b[c + L->plane] = vp.c0[c] * sin(X + Y);
      }
    sf_viscous_update(&vp.v, vp.eta, vp.c0);
    for (int j = 0; j < n; j++)
      for (int i = 0; i < n; i++) {
        size_t c = sf_mg_index(L->stride, i, j);
        vp.w[c] = 1.0 / vp.v.lev[0].diag_u[c];
        vp.w[c + L->plane] = 1.0 / vp.v.lev[0].diag_v[c];
      }
    sf_mg_operator op = sf_viscous_operator(&vp.v);
    sf_mg_options o = sf_mg_default_options();
    o.tolerance = 1e-8;
    o.max_cycles = 40;
    o.weight = vp.w;
    sf_mg_stats st;
    sf_error err;
    SF_CHECK(t, sf_mg_solve(vp.mg, &op, vp.x, vp.b, &o, &st, &err) == SF_OK);
    sf_real factor = pow(st.residual_final / st.residual_initial, 1.0 / st.cycles);
    printf("    viscous, contrast 1e7 / 1e4, n = %d: %d V-cycles, factor %.3f, converged %d\n", n,
           st.cycles, factor, st.converged);
    SF_CHECK(t, st.converged);
    SF_CHECK(t, factor < 0.3);
    if (n == 64) first = factor;
    SF_CHECK(t, factor < first + 0.1);
    sf_arena_destroy(&vp.arena);
  }
}

/* Results must not depend on the number of OpenMP threads (static schedules, red-black
 * colours updated independently, inner products summed row by row in a fixed order):
 * 12 steps of the discharging silo with 1 and with 2 threads give bit-identical fields. */
static void silo_thread_independent(sf_test *t) {
  sf_real *u[2] = {NULL, NULL};
  size_t fs = 0;
  for (int k = 0; k < 2; k++) {
    sf_continuum_params p = small_silo(64); /* 64 x 128: above the loops' parallel threshold */
    p.threads = k + 1;
    sf_arena *a;
    sf_continuum *s = make(&p, &a);
    sf_error err;
    for (int n = 0; n < 12; n++) SF_CHECK(t, sf_continuum_step(s, NULL, &err) == SF_OK);
    fs = sf_continuum_field_size(s);
    u[k] = malloc(sizeof(sf_real) * 2 * fs);
    memcpy(u[k], sf_continuum_field(s, SF_FIELD_U), sizeof(sf_real) * fs);
    memcpy(u[k] + fs, sf_continuum_field(s, SF_FIELD_P), sizeof(sf_real) * fs);
    sf_arena_destroy(&a);
  }
  SF_CHECK(t, memcmp(u[0], u[1], sizeof(sf_real) * 2 * fs) == 0);
  free(u[0]);
  free(u[1]);
  omp_set_num_threads(1);
}

/* Without an argument every test runs except the slow cavity_re1000_ghia (see
 * tests/continuum.cmake, which registers one CTest entry per test). */
int main(int argc, char **argv) {
  /* One thread unless a test asks for more: CTest runs tests in parallel on 2 cores, where
   * spinning OpenMP barriers of oversubscribed threads cost far more than they gain. */
  omp_set_num_threads(1);
  static const sf_test_entry tests[] = {SF_TEST_ENTRY(poiseuille_second_order),
                                        SF_TEST_ENTRY(cavity_re100_ghia),
                                        SF_TEST_ENTRY(cavity_re1000_ghia),
                                        SF_TEST_ENTRY(bagnold_profile),
                                        SF_TEST_ENTRY(bagnold_rest_below_mu_s),
                                        SF_TEST_ENTRY(hele_shaw_sliding_layer),
                                        SF_TEST_ENTRY(closed_silo_at_rest),
                                        SF_TEST_ENTRY(janssen_silo_at_rest),
                                        SF_TEST_ENTRY(sliding_column_keeps_janssen_pressure),
                                        SF_TEST_ENTRY(silo_volume_balance_and_restart),
                                        SF_TEST_ENTRY(silo_thread_independent),
                                        SF_TEST_ENTRY(viscous_operator_second_order),
                                        SF_TEST_ENTRY(viscous_solver_contrast_1e7),
                                        SF_TEST_ENTRY(silo_nan_is_a_numeric_error)};
  if (argc < 2) {
    /* all fast tests: the list without the slow entry */
    static const sf_test_entry fast[] = {SF_TEST_ENTRY(poiseuille_second_order),
                                         SF_TEST_ENTRY(cavity_re100_ghia),
                                         SF_TEST_ENTRY(bagnold_profile),
                                         SF_TEST_ENTRY(bagnold_rest_below_mu_s),
                                         SF_TEST_ENTRY(hele_shaw_sliding_layer),
                                         SF_TEST_ENTRY(closed_silo_at_rest),
                                         SF_TEST_ENTRY(janssen_silo_at_rest),
                                         SF_TEST_ENTRY(sliding_column_keeps_janssen_pressure),
                                         SF_TEST_ENTRY(silo_volume_balance_and_restart),
                                         SF_TEST_ENTRY(silo_thread_independent),
                                         SF_TEST_ENTRY(viscous_operator_second_order),
                                         SF_TEST_ENTRY(viscous_solver_contrast_1e7),
                                         SF_TEST_ENTRY(silo_nan_is_a_numeric_error)};
    return sf_test_run(argc, argv, fast, sizeof fast / sizeof fast[0]);
  }
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
