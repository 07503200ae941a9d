/* stag_flow.h — the two-phase mu(I) granular flow with a VOF free surface on the staggered grid
 * of stag.h, dim = 2 or 3 (docs/continuum-staggered.md, "The granular flow step"): the model of
 * Zhou, Lagrée, Popinet, Ruyer & Aussillous, J. Fluid Mech. 829 (2017) 459–485 (docs/model.md
 * §2) with the formulas of the collocated solver (docs/continuum.md §1), on face velocities
 * with the exact projection.
 *
 * State: face velocities u, cell pressure p, cell grain fraction f (1 = grains, 0 = the light
 * fluid). Dimensionless as continuum.h (rho_grains = g = L = 1). One step of length dt from
 * (u^n, p^n, f^n):
 *
 *   1. VOF: f advected by the face velocities u^n (vof.h: PLIC, direction-split, conservative
 *      to round-off); the volume through every boundary face is the outflow of the step;
 *   2. properties: rho = f + (1 - f) rho_light, eta = f eta_g + (1 - f) eta_light with the
 *      regularised mu(I) viscosity eta_g(D2(u^n), p^n+) of the collocated solver; the pseudo-3D
 *      side-wall Coulomb friction as the implicit drag k_f = F_f / max(|u_pred| - dt F_f /
 *      rho_f, u_eps), F = f 2 mu_w p^n+ / W, on every face;
 *   3. momentum, implicit viscous (backward Euler, incremental pressure):
 *        rho_f u* / dt + k_f u* - div(2 eta D(u*)) = rho_f (u^n / dt - A(u^n) + g) - G p^n,
 *      A the donor-cell advection of stag_step.h, on the interior faces; an open face (not an
 *      unknown of the viscous solve) follows its own balance u*_b = u^n_b + dt (g - G p^n /
 *      rho), p = 0 on the face, whose steady state does not depend on dt;
 *   4. exact projection of the increment phi (phi = 0 on the open faces, where p = 0):
 *      u^{n+1} = u* - dt G phi / rho_f, p^{n+1} = p^n + phi.
 *
 * Boundaries (setup of the parameters): SF_SETUP_SILO — no-slip walls left, floor and right,
 * except the orifice faces of the right wall (sf_geometry_is_open of params.silo: p = 0, zero
 * normal gradient), the open top (p = 0); SF_SETUP_CHANNEL — periodic in x, no-slip floor, open
 * top when params.top_open (else a no-slip lid at rest). In 3D (z across the thickness) the
 * walls z = 0 and z = nz h are free-slip, so a z-independent flow is the 2D flow.
 *
 * Material that leaves through the orifice (or the top) is gone: it is counted in the outflow
 * volume and never re-enters (only light fluid flows in through an open face), as in the
 * collocated solver, whose domain also ends at the orifice wall x = L.
 *
 * Runs on any number of MPI ranks (every call is collective): the VOF sweeps read two ghost
 * layers of f, which PETSc's halo exchange of a cell DM of stencil width 2 gives them before
 * every sweep (the grid's own halo holds one). Volumes and outflows are sums over the ranks.
 * Results are reproducible bit for bit at a given rank count, except on several ranks for a
 * step whose viscous solve falls back to the parallel LU of stag.h (MUMPS; see
 * docs/continuum-staggered.md §11); across rank counts they agree to the solvers' tolerance. */
#ifndef SILOFLOW_STAG_FLOW_H
#define SILOFLOW_STAG_FLOW_H

#include "siloflow/continuum.h"
#include "siloflow/stag.h"
#include "siloflow/status.h"

typedef struct sf_stag_flow_def {
  /* The model, the silo and the time-step controls (continuum.h, dimensionless): setup (SILO or
   * CHANNEL), nx (cells across L; n_y = round(H / h)), L, H, gx, gy, silo (its orifice), fill
   * height, rheology, d, mu_s, dmu, I0, eta_max, eta_min, light phase, W and mu_w (pseudo-3D
   * friction), u_eps, cfl (dt = cfl / sum_d max|u_d| / h, in (0, 1]), dt_max, dt_growth;
   * two_phase false keeps f as initialised and advect_momentum false drops A(u) (then nothing
   * is advected and dt is dt_max: uniform channel flows). Its multigrid entries are not used. */
  sf_continuum_params prm;
  int dim; /* 2 or 3 */
  int nz;  /* 3D: cells across the thickness (>= 4; extent nz h, free-slip walls) */
  sf_stag_solver_def poisson; /* the projection's solve */
  sf_stag_solver_def viscous; /* the implicit viscous solve */
} sf_stag_flow_def;

/* The definition of params (a case's sf_continuum_params_from_case, or the defaults) in 2D
 * with the solver tolerances rtol 1e-10 (projection) and 1e-8 (viscous). */
sf_stag_flow_def sf_stag_flow_default_def(const sf_continuum_params *params);

typedef struct sf_stag_flow_info {
  long step;       /* steps taken */
  double t, dt;    /* time after the step, the step taken */
  double outflow;  /* grain volume through the orifice faces in the step (area in 2D) */
  double boundary; /* through every boundary face (the orifice and the open top) */
  double dilation; /* the VOF's c div(u) dt h^dim term of the step: the projection's residual */
  double u_max;    /* max |u_d| over the faces after the step */
  sf_stag_solve_info viscous, projection;
} sf_stag_flow_info;

typedef struct sf_stag_flow sf_stag_flow;

/* The flow at rest: f the exact fraction below fill_height (the silo; H in a channel), p the
 * discrete hydrostatic pressure of that column (zero pressure on the open top; in a pseudo-3D
 * silo the Janssen state of the collocated solver), u = 0. Errors: SF_ERR_INPUT (bad
 * parameters: the message names them and their range), SF_ERR_NOMEM, SF_ERR_NUMERIC (PETSc);
 * *out is NULL then. Caller owns the flow. */
sf_status sf_stag_flow_create(const sf_stag_flow_def *def, sf_stag_flow **out, sf_error *err);
void sf_stag_flow_destroy(sf_stag_flow **F);

/* The next step: dt = min(cfl / sum_d max|u_d| / h, 0.999 of the VOF's limit |u| dt / h <= 1/2,
 * dt_growth times the last step, dt_max, t_stop - t). SF_ERR_NOT_CONVERGED when a solve fails,
 * SF_ERR_NUMERIC when a velocity is not finite; info may be NULL. */
sf_status sf_stag_flow_step(sf_stag_flow *F, sf_stag_flow_info *info, sf_error *err);
/* Steps end exactly at t_stop (default: none). */
void sf_stag_flow_set_stop_time(sf_stag_flow *F, double t_stop);

double sf_stag_flow_time(const sf_stag_flow *F);
/* Grain volume inside the domain, sum f h^dim (area in 2D). */
double sf_stag_flow_volume(const sf_stag_flow *F);
/* Totals since the start (compensated sums): the volume through the orifice faces, through
 * every boundary face, and the VOF dilation. Exactly (to round-off): initial volume = volume
 * + boundary outflow - dilation. */
double sf_stag_flow_volume_out(const sf_stag_flow *F);
double sf_stag_flow_boundary_out(const sf_stag_flow *F);
double sf_stag_flow_dilation(const sf_stag_flow *F);

/* The flow's clock and running totals, for a checkpoint: with the fields u, p, f and the
 * last pressure increment (the projection's initial guess) they are the whole state, so a
 * flow that is given them back (sf_stag_flow_set_clock, then sf_stag_flow_fields_changed)
 * continues bit for bit. */
typedef struct sf_stag_flow_clock {
  long step;
  double t, dt_prev;
  double out[2], boundary[2], dilation[2]; /* compensated sums: the sum, its compensation */
} sf_stag_flow_clock;
sf_stag_flow_clock sf_stag_flow_get_clock(const sf_stag_flow *F);
void sf_stag_flow_set_clock(sf_stag_flow *F, const sf_stag_flow_clock *clock);

/* The grid and the state (owned by the flow; read them, or change them and call
 * sf_stag_flow_fields_changed). */
sf_stag *sf_stag_flow_grid(sf_stag_flow *F);
sf_stag_field *sf_stag_flow_velocity(sf_stag_flow *F);  /* faces */
sf_stag_field *sf_stag_flow_pressure(sf_stag_flow *F);  /* cells */
sf_stag_field *sf_stag_flow_fraction(sf_stag_flow *F);  /* cells, f */
sf_stag_field *sf_stag_flow_viscosity(sf_stag_flow *F); /* cells, eta of the last step */
sf_stag_field *sf_stag_flow_increment(sf_stag_flow *F); /* cells, the last step's phi */
/* After the caller changed f (or u): copies f into the VOF field and updates the properties. */
void sf_stag_flow_fields_changed(sf_stag_flow *F);

#endif
