/* stag_step.c — the Chorin fractional step of the constant-density, constant-viscosity
 * Navier–Stokes equations on the staggered grid (stag_step.h; docs/continuum-staggered.md,
 * "The time step"): explicit donor-cell advection, implicit viscous solve, exact projection.
 *
 * Advection of u_d over the control volume of its face f (the cells' halves beside it): in
 * direction d the volume's ends are the centres of the cells below and above f, where the
 * advecting velocity is the mean of the cell's two d-faces; in another direction a they are
 * the shear points beside f (vertex in 2D, edge in 3D), where it is the mean of the two
 * a-faces that touch the point. The advected u_d is the upwind face's; across a boundary point
 * (a wall, where u_a = 0 and the flux vanishes, or an open face) it is the inside face's. */
#include "siloflow/stag_step.h"

#include <math.h>
#include <stdlib.h>

#include "grid/stag_internal.h"
#include "siloflow/assert.h"

struct sf_stag_step {
  sf_stag *g;
  sf_stag_step_def def;
  sf_stag_poisson *P;
  sf_stag_viscous *V;
  sf_stag_field *rho, *eta; /* cells, constant */
  sf_stag_field *adv, *rhs; /* faces */
  double dt_assembled;      /* dt of the viscous operator (0: none yet) */
};

static double const_rho(void *ctx, int dir, const double x[3]) {
  return ((const sf_stag_step_def *)ctx)->rho;
}
static double const_eta(void *ctx, int dir, const double x[3]) {
  return ((const sf_stag_step_def *)ctx)->eta;
}

sf_status sf_stag_step_create(sf_stag *g, const sf_stag_step_def *def, sf_stag_step **out,
                              sf_error *err) {
  *out = NULL;
  if (!(def->rho > 0.0 && isfinite(def->rho)))
    return sf_error_set(err, SF_ERR_INPUT, "stag step: rho = %g, accepted: finite and > 0",
                        def->rho);
  if (!(def->eta > 0.0 && isfinite(def->eta)))
    return sf_error_set(err, SF_ERR_INPUT, "stag step: eta = %g, accepted: finite and > 0",
                        def->eta);
  if (!(def->cfl > 0.0 && def->cfl <= 1.0))
    return sf_error_set(err, SF_ERR_INPUT, "stag step: cfl = %g, accepted: (0, 1]", def->cfl);
  sf_stag_step *S = calloc(1, sizeof *S);
  if (!S) return sf_error_set(err, SF_ERR_NOMEM, "stag step");
  S->g = g;
  S->def = *def;
  *out = S;
  sf_status st = sf_stag_field_create(g, SF_STAG_CELL, &S->rho, err);
  if (st == SF_OK) st = sf_stag_field_create(g, SF_STAG_CELL, &S->eta, err);
  if (st == SF_OK) st = sf_stag_field_create(g, SF_STAG_FACE, &S->adv, err);
  if (st == SF_OK) st = sf_stag_field_create(g, SF_STAG_FACE, &S->rhs, err);
  if (st == SF_OK) st = sf_stag_poisson_create(g, &def->poisson, &S->P, err);
  if (st == SF_OK) st = sf_stag_viscous_create(g, &def->viscous, &S->V, err);
  if (st != SF_OK) return st;
  sf_stag_field_set(S->rho, const_rho, &S->def);
  sf_stag_field_set(S->eta, const_eta, &S->def);
  return sf_stag_poisson_set_density(S->P, S->rho, err);
}

void sf_stag_step_destroy(sf_stag_step **ps) {
  sf_stag_step *S = *ps;
  if (!S) return;
  sf_stag_poisson_destroy(&S->P);
  sf_stag_viscous_destroy(&S->V);
  sf_stag_field_destroy(&S->rho);
  sf_stag_field_destroy(&S->eta);
  sf_stag_field_destroy(&S->adv);
  sf_stag_field_destroy(&S->rhs);
  free(S);
  *ps = NULL;
}

double sf_stag_step_dt(const sf_stag_step *S, const sf_stag_field *u, double dt_max) {
  double rate = 0.0; /* sum_d max |u_d| / h_d */
  for (int d = 0; d < S->g->dim; d++)
    rate += sf_stag_field_max_error(u, d, NULL, NULL) / S->g->h[d];
  if (isnan(rate)) return NAN;      /* a velocity is not finite: no stable step (a blow-up) */
  if (!(rate > 0.0)) return dt_max; /* at rest (no division: it traps in debug builds) */
  const double dt = S->def.cfl / rate;
  return dt < dt_max ? dt : dt_max;
}

/* Whether index v in direction a is a cell of the box or a periodic ghost of one. */
static bool has_cell(const sf_stag *g, int a, int v) {
  return g->periodic[a] || (v >= 0 && v < g->n[a]);
}

/* Value of the face normal to d at element e + s e_a + t e_b (a, b any directions). */
static double face_at(const sf_stag *g, const PetscScalar *u, int d, const int e[3], int a, int s,
                      int b, int t) {
  int f[3] = {e[0], e[1], e[2]};
  f[a] += s;
  f[b] += t;
  return u[sf_stag_face_lidx(g, d, f)];
}

static double upwind_flux(double U, double below, double above) {
  return U * (U > 0.0 ? below : above);
}

/* div(u u_d) over the control volume of the interior face normal to d at element e. */
static double advection_row(const sf_stag *g, const PetscScalar *u, int d, const int e[3]) {
  const double here = face_at(g, u, d, e, d, 0, d, 0);
  double sum = 0.0;
  for (int a = 0; a < g->dim; a++) {
    double lo, hi;
    if (a == d) {
      const double below = face_at(g, u, d, e, d, -1, d, 0);
      const double above = face_at(g, u, d, e, d, 1, d, 0);
      lo = upwind_flux(0.5 * (below + here), below, here);
      hi = upwind_flux(0.5 * (here + above), here, above);
    } else {
      const bool has_lo = has_cell(g, a, e[a] - 1), has_hi = has_cell(g, a, e[a] + 1);
      const double below = has_lo ? face_at(g, u, d, e, a, -1, a, 0) : here;
      const double above = has_hi ? face_at(g, u, d, e, a, 1, a, 0) : here;
      const double U_lo =
          0.5 * (face_at(g, u, a, e, a, 0, d, 0) + face_at(g, u, a, e, d, -1, a, 0));
      const double U_hi =
          0.5 * (face_at(g, u, a, e, a, 1, d, 0) + face_at(g, u, a, e, a, 1, d, -1));
      lo = upwind_flux(U_lo, below, here);
      hi = upwind_flux(U_hi, here, above);
    }
    sum += (hi - lo) / g->h[a];
  }
  return sum;
}

void sf_stag_step_advection(const sf_stag *g, const sf_stag_field *u, sf_stag_field *adv) {
  SF_ASSERT(u->loc == SF_STAG_FACE && adv->loc == SF_STAG_FACE);
  const PetscScalar *ua = sf_stag_field_read(u);
  PetscScalar *out = sf_stag_field_write(adv);
  SF_STAG_FOR_OWNED(g, e, true) {
    for (int d = 0; d < g->dim; d++) {
      if (!sf_stag_is_face(g, d, e)) continue;
      const PetscInt i = sf_stag_face_lidx(g, d, e);
      out[i] = sf_stag_face_kind(g, d, e) == SF_FACE_INTERIOR ? advection_row(g, ua, d, e) : 0.0;
    }
  }
  sf_stag_field_write_end(adv, &out);
  sf_stag_field_read_end(u, &ua);
}

/* The sliding walls' part of the viscous row of the interior face normal to d at e: the
 * no-slip closure at a wall's shear point, d_a u_d = +-(9 u_1 - u_2 - 8 u_wall) / (3 h_a)
 * (stag_viscous.c), leaves 8 eta u_wall / (3 h_a^2) on the right-hand side. */
static double sliding_walls(const sf_stag_step *S, int d, const int e[3]) {
  const sf_stag *g = S->g;
  double sum = 0.0;
  for (int a = 0; a < g->dim; a++) {
    if (a == d || g->periodic[a]) continue;
    for (int s = 0; s < 2; s++) {
      const double uw = S->def.wall_velocity[a][s][d];
      if (uw == 0.0 || g->slip[a][s] || e[a] != (s ? g->n[a] - 1 : 0)) continue;
      int f1[3] = {e[0], e[1], e[2]}; /* the two wall faces beside the shear point */
      f1[a] = s ? g->n[a] : 0;
      int f0[3] = {f1[0], f1[1], f1[2]};
      f0[d] -= 1;
      if (sf_stag_face_kind(g, a, f0) == SF_FACE_WALL &&
          sf_stag_face_kind(g, a, f1) == SF_FACE_WALL)
        sum += 8.0 * S->def.eta * uw / (3.0 * g->h[a] * g->h[a]);
    }
  }
  return sum;
}

/* rhs = rho (u / dt - adv + g) + the sliding walls' term on every face (the viscous solve keeps
 * the interior rows). */
static void momentum_rhs(sf_stag_step *S, const sf_stag_field *u, double dt) {
  const sf_stag *g = S->g;
  const PetscScalar *ua = sf_stag_field_read(u), *aa = sf_stag_field_read(S->adv);
  PetscScalar *r = sf_stag_field_write(S->rhs);
  SF_STAG_FOR_OWNED(g, e, true) {
    for (int d = 0; d < g->dim; d++) {
      if (!sf_stag_is_face(g, d, e)) continue;
      const PetscInt i = sf_stag_face_lidx(g, d, e);
      r[i] = S->def.rho * (ua[i] / dt - aa[i] + S->def.g[d]);
      if (sf_stag_face_kind(g, d, e) == SF_FACE_INTERIOR) r[i] += sliding_walls(S, d, e);
    }
  }
  sf_stag_field_write_end(S->rhs, &r);
  sf_stag_field_read_end(S->adv, &aa);
  sf_stag_field_read_end(u, &ua);
}

sf_status sf_stag_step_advance(sf_stag_step *S, sf_stag_field *u, sf_stag_field *p, double dt,
                               sf_stag_step_info *info, sf_error *err) {
  SF_ASSERT(dt > 0.0);
  sf_stag_step_info mine = {.dt = dt};
  if (dt != S->dt_assembled) {
    const sf_status st = sf_stag_viscous_set(S->V, S->eta, S->rho, NULL, dt, err);
    if (st != SF_OK) return st;
    S->dt_assembled = dt;
  }
  sf_stag_step_advection(S->g, u, S->adv);
  momentum_rhs(S, u, dt);
  sf_status st = sf_stag_viscous_solve(S->V, S->rhs, u, &mine.viscous, err);
  if (st == SF_OK) st = sf_stag_project(S->P, u, dt, S->def.p_open, p, &mine.projection, err);
  if (info) *info = mine;
  return st;
}
