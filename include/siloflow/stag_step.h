/* stag_step.h — the time step of the incompressible Navier–Stokes equations at constant density
 * and viscosity on the staggered grid of stag.h, dim = 2 or 3 (docs/continuum-staggered.md,
 * "The time step"). The first stepper of the successor of the continuum solver; the mu(I)
 * rheology, the VOF coupling and the wall friction of the model of Zhou, Lagrée, Popinet, Ruyer
 * & Aussillous, J. Fluid Mech. 829 (2017) 459–485 are not in it yet.
 *
 * One step from u^n (face velocities) to u^{n+1}, a non-incremental fractional step (Chorin):
 *
 *   1. advection, explicit: A(u^n), the conservative first-order upwind (donor-cell) flux
 *      divergence div(u u) over each face's control volume;
 *   2. viscous, implicit (backward Euler, the viscous solve of stag.h):
 *        rho u* / dt - div(2 eta D(u*)) = rho u^n / dt - rho A(u^n) + rho g;
 *   3. the exact projection of stag.h: u^{n+1} = u* - dt grad(p) / rho with div u^{n+1} = 0 to
 *      the Poisson solver's tolerance on every cell; p is the pressure at t^{n+1}.
 *
 * First order in time (backward Euler and the pressure-free splitting) and, with the upwind
 * advection, first order in space where the flow advects momentum (second order where it does
 * not: the viscous and pressure operators are second order). Stable for
 * dt sum_d max|u_d| / h_d <= 1 (the upwind limit; the implicit viscous term adds none):
 * sf_stag_step_dt gives dt for a CFL number cfl <= 1. Walls may slide (def.wall_velocity: the
 * tangential velocity enters the no-slip closure of the viscous solve). Every call is collective
 * over the grid's ranks; results are reproducible bit for bit at a given number of ranks. */
#ifndef SILOFLOW_STAG_STEP_H
#define SILOFLOW_STAG_STEP_H

#include "siloflow/stag.h"
#include "siloflow/status.h"

typedef struct sf_stag_step_def {
  double rho;    /* density, mass / length^3, > 0 */
  double eta;    /* dynamic viscosity, mass / (length time), > 0 */
  double g[3];   /* body acceleration, length / time^2 (g[2] unused in 2D) */
  double cfl;    /* CFL number of sf_stag_step_dt, in (0, 1] */
  double p_open; /* pressure on the open faces, mass / (length time^2) */
  /* wall_velocity[d][s][a]: velocity component a (a != d) of the no-slip wall of direction d,
   * side s (0 low, 1 high), length / time: a moving wall (the lid of a cavity); 0 = at rest.
   * The wall's normal velocity is always zero. */
  double wall_velocity[3][2][3];
  sf_stag_solver_def poisson; /* the projection's solve */
  sf_stag_solver_def viscous; /* the implicit viscous solve */
} sf_stag_step_def;

typedef struct sf_stag_step_info {
  double dt;                     /* the step taken, time */
  sf_stag_solve_info viscous;    /* the viscous solve's iterations, residual, fallback */
  sf_stag_solve_info projection; /* the pressure solve's */
} sf_stag_step_info;

typedef struct sf_stag_step sf_stag_step;

/* A stepper on the grid g (which must outlive it). Fails with SF_ERR_INPUT when rho, eta or
 * cfl is out of range (the message names it and the accepted range). Caller owns it. */
sf_status sf_stag_step_create(sf_stag *g, const sf_stag_step_def *def, sf_stag_step **out,
                              sf_error *err);
void sf_stag_step_destroy(sf_stag_step **s);

/* The largest stable step for u, min(dt_max, cfl / sum_d (max |u_d| / h_d)) (time); dt_max
 * when u = 0; NaN when a velocity is not finite (a blow-up: the caller stops). The walls'
 * velocities are not in it (start a cavity from rest with dt_max bounded by the lid's speed). */
double sf_stag_step_dt(const sf_stag_step *s, const sf_stag_field *u, double dt_max);

/* Advances u (faces) by dt > 0 (time) and leaves the pressure at the new time in p (cells;
 * the projection's initial guess on entry). The viscous operator is re-assembled only when dt
 * changes. SF_ERR_NOT_CONVERGED when a solve fails; info may be NULL. */
sf_status sf_stag_step_advance(sf_stag_step *s, sf_stag_field *u, sf_stag_field *p, double dt,
                               sf_stag_step_info *info, sf_error *err);

/* adv = div(u u) of the face velocities u by the donor-cell scheme of step 1 (faces; zero on
 * the boundary faces, which are not momentum unknowns). */
void sf_stag_step_advection(const sf_stag *g, const sf_stag_field *u, sf_stag_field *adv);

#endif
