/* stag_flow.c — the state and the time step of the two-phase mu(I) granular flow on the
 * staggered grid (stag_flow.h; docs/continuum-staggered.md, "The granular flow step"): VOF
 * advection of f (stag_flow_vof.c), properties and the momentum right-hand side
 * (stag_flow_props.c), the implicit viscous solve and the exact projection of stag.h. */
#include "siloflow/stag_flow.h"

#include <math.h>
#include <stdlib.h>

#include "continuum/stag_flow_internal.h"
#include "siloflow/assert.h"
#include "siloflow/stag_step.h"

sf_stag_flow_def sf_stag_flow_default_def(const sf_continuum_params *params) {
  return (sf_stag_flow_def){
      .prm = *params,
      .dim = 2,
      .nz = 4,
      .poisson = {.rtol = 1e-10, .atol = 1e-50, .max_iterations = 500},
      .viscous = {.rtol = 1e-8, .atol = 1e-50, .max_iterations = 500},
  };
}

static bool top_open(const sf_continuum_params *p) {
  return p->setup == SF_SETUP_SILO || (p->setup == SF_SETUP_CHANNEL && p->top_open);
}

static bool is_open(void *ctx, int dir, int side, const double x[3]) {
  const sf_continuum_params *p = ctx;
  if (side != 1) return false;
  if (dir == 0)
    return p->setup == SF_SETUP_SILO && sf_geometry_is_open(&p->silo, SF_WALL_RIGHT, x[1]);
  return dir == 1 && top_open(p);
}

static sf_status check_def(const sf_stag_flow_def *def, sf_error *err) {
  const sf_continuum_params *p = &def->prm;
  if (def->dim != 2 && def->dim != 3)
    return sf_error_set(err, SF_ERR_INPUT, "stag flow: dim = %d, accepted: 2 or 3", def->dim);
  if (def->dim == 3 && def->nz < 4)
    return sf_error_set(err, SF_ERR_INPUT, "stag flow: nz = %d, accepted: >= 4", def->nz);
  if (p->setup != SF_SETUP_SILO && p->setup != SF_SETUP_CHANNEL)
    return sf_error_set(err, SF_ERR_INPUT, "stag flow: setup %d, accepted: silo or channel",
                        (int)p->setup);
  if (p->nx < 4 || !(p->L > 0) || !(p->H > 0))
    return sf_error_set(err, SF_ERR_INPUT,
                        "stag flow: grid nx = %d, L = %g, H = %g, accepted: nx >= 4, L, H > 0",
                        p->nx, p->L, p->H);
  if (!(p->cfl > 0 && p->cfl <= 1) || !(p->dt_max > 0))
    return sf_error_set(err, SF_ERR_INPUT,
                        "stag flow: cfl = %g, dt_max = %g, accepted: cfl in (0, 1], dt_max > 0",
                        p->cfl, p->dt_max);
  if (p->rheology == SF_RHEOLOGY_MU_I && (!(p->d > 0) || !(p->eta_max > 0) || !(p->I0 > 0)))
    return sf_error_set(err, SF_ERR_INPUT,
                        "stag flow: mu(I) d = %g, I0 = %g, eta_max = %g, accepted: > 0", p->d,
                        p->I0, p->eta_max);
  if (!(p->light_density > 0) || !(p->light_viscosity > 0))
    return sf_error_set(err, SF_ERR_INPUT,
                        "stag flow: light_density = %g, light_viscosity = %g, accepted: > 0",
                        p->light_density, p->light_viscosity);
  if (p->W < 0 || p->mu_w < 0 || (p->W > 0 && p->mu_w > 0 && !(p->u_eps > 0)))
    return sf_error_set(err, SF_ERR_INPUT,
                        "stag flow: W = %g, mu_w = %g, u_eps = %g, accepted: >= 0 (u_eps > 0)",
                        p->W, p->mu_w, p->u_eps);
  const sf_orifice *o = &p->silo.orifice;
  if (p->setup == SF_SETUP_SILO &&
      (o->wall != SF_WALL_RIGHT || o->y0 < 0 || o->D < 0 || o->y0 + o->D > p->H))
    return sf_error_set(err, SF_ERR_INPUT,
                        "stag flow: orifice [%g, %g], accepted: in the wall x = L, within [0, %g]",
                        o->y0, o->y0 + o->D, p->H);
  return SF_OK;
}

/* The discrete hydrostatic pressure of the column of fractions f (rho set): on every vertical
 * face (p_lo - p_hi) / h = g rho_f, rho_f the mean of the two cells (the face density of the
 * momentum and Poisson operators, so the column is in discrete balance), and g rho h / 2 in
 * the top cell (p = 0 on the open top half a cell above). A pseudo-3D silo starts in the
 * Janssen state of the collocated solver (solver.c, hydrostatic), its trapezoidal rule
 * p_lo (1 + h k_lo / 2) = p_hi (1 - h k_hi / 2) + g h rho_f, k = f 2 mu_w / W. */
static sf_status hydrostatic(sf_stag_flow *F, sf_error *err) {
  const sf_stag *g = F->g;
  const double gy = -F->prm->gy, h = F->h;
  const bool janssen = F->friction && F->prm->setup == SF_SETUP_SILO;
  const double kw = janssen ? 2.0 * F->prm->mu_w / F->prm->W : 0.0;
  /* the columns cross the ranks: integrated on rank 0 over the gathered fields (natural order
   * i + n0 (j + n1 k)) and scattered back */
  const bool root = sf_parallel_rank() == 0;
  const size_t nc = (size_t)sf_stag_count(g, SF_STAG_CELL);
  double *ra = root ? malloc(3 * nc * sizeof *ra) : NULL;
  sf_status st = root && !ra ? sf_error_set(err, SF_ERR_NOMEM, "stag flow: %zu cells", nc) : SF_OK;
  st = sf_parallel_share_status(st, err);
  if (st == SF_OK) st = sf_stag_field_gather(F->rho, ra, err);
  if (st == SF_OK) st = sf_stag_field_gather(F->f, root ? ra + nc : NULL, err);
  const int nx = g->n[0], ny = g->n[1];
  for (int k = 0; root && st == SF_OK && k < (g->dim == 3 ? g->n[2] : 1); k++)
    for (int i = 0; i < nx; i++) {
      double *fa = ra + nc, *pa = ra + 2 * nc;
      const size_t col = (size_t)i + (size_t)nx * (size_t)ny * (size_t)k;
      const size_t top = col + (size_t)nx * (size_t)(ny - 1);
      pa[top] = gy * ra[top] * 0.5 * h;
      for (int j = ny - 2; j >= 0; j--) {
        const size_t ca = col + (size_t)nx * (size_t)j, cb = ca + (size_t)nx;
        const double w = gy * h * 0.5 * (ra[ca] + ra[cb]);
        if (janssen) {
          const double ka = 0.5 * h * kw * fmin(fmax(fa[ca], 0.0), 1.0);
          const double kb = fmax(1.0 - 0.5 * h * kw * fmin(fmax(fa[cb], 0.0), 1.0), 0.0);
          pa[ca] = (pa[cb] * kb + w) / (1.0 + ka);
        } else {
          pa[ca] = pa[cb] + w;
        }
      }
    }
  if (st == SF_OK) st = sf_stag_field_scatter(F->p, root ? ra + 2 * nc : NULL, err);
  free(ra);
  return st;
}

static sf_status make_fields(sf_stag_flow *F, sf_error *err) {
  sf_stag_field **cells[] = {&F->p, &F->phi, &F->f, &F->rho, &F->eta, &F->force};
  sf_stag_field **faces[] = {&F->u, &F->adv, &F->rhs, &F->drag};
  for (size_t q = 0; q < sizeof cells / sizeof cells[0]; q++) {
    const sf_status st = sf_stag_field_create(F->g, SF_STAG_CELL, cells[q], err);
    if (st != SF_OK) return st;
  }
  for (size_t q = 0; q < sizeof faces / sizeof faces[0]; q++) {
    const sf_status st = sf_stag_field_create(F->g, SF_STAG_FACE, faces[q], err);
    if (st != SF_OK) return st;
  }
  return SF_OK;
}

sf_status sf_stag_flow_create(const sf_stag_flow_def *def, sf_stag_flow **out, sf_error *err) {
  *out = NULL;
  sf_status st = check_def(def, err);
  if (st != SF_OK) return st;
  sf_stag_flow *F = calloc(1, sizeof *F);
  if (!F) return sf_error_set(err, SF_ERR_NOMEM, "stag flow");
  *out = F;
  F->def = *def;
  F->prm = &F->def.prm;
  const sf_continuum_params *p = F->prm;
  F->h = p->L / p->nx;
  F->floor_eta = p->eta_min * pow(p->d, 1.5);
  F->friction = p->W > 0 && p->mu_w > 0;
  F->t_stop = INFINITY;
  const int ny = (int)lround(p->H / F->h);
  sf_stag_def gd = {.dim = def->dim,
                    .n = {p->nx, ny, def->dim == 3 ? def->nz : 1},
                    .lo = {0, 0, 0},
                    .hi = {p->L, ny * F->h, def->dim == 3 ? def->nz * F->h : 1},
                    .is_open = is_open,
                    .open_ctx = &F->def.prm};
  gd.periodic[0] = p->setup == SF_SETUP_CHANNEL;
  gd.slip[2][0] = gd.slip[2][1] = true;
  st = sf_stag_create(&gd, &F->g, err);
  if (st == SF_OK) st = make_fields(F, err);
  if (st == SF_OK) st = sf_stag_poisson_create(F->g, &def->poisson, &F->P, err);
  if (st == SF_OK) st = sf_stag_viscous_create(F->g, &def->viscous, &F->V, err);
  if (st == SF_OK) st = sf_stag_flow_vof_create(F, err);
  if (st != SF_OK) {
    sf_stag_flow_destroy(out); /* what was made so far; *out = NULL */
    return st;
  }
  sf_stag_flow_vof_init(F, p->setup == SF_SETUP_SILO ? p->fill_height : p->H);
  sf_stag_flow_vof_store(F);
  sf_stag_flow_properties(F);
  st = hydrostatic(F, err);
  if (st != SF_OK) {
    sf_stag_flow_destroy(out);
    return st;
  }
  sf_stag_flow_properties(F);
  return SF_OK;
}

void sf_stag_flow_destroy(sf_stag_flow **pF) {
  sf_stag_flow *F = *pF;
  if (!F) return;
  sf_stag_flow_vof_destroy(F);
  sf_stag_poisson_destroy(&F->P);
  sf_stag_viscous_destroy(&F->V);
  sf_stag_field **all[] = {&F->p,     &F->phi, &F->f,   &F->rho, &F->eta,
                           &F->force, &F->u,   &F->adv, &F->rhs, &F->drag};
  for (size_t q = 0; q < sizeof all / sizeof all[0]; q++) sf_stag_field_destroy(all[q]);
  sf_stag_destroy(&F->g);
  free(F);
  *pF = NULL;
}

static double max_rate(const sf_stag_flow *F) {
  double rate = 0.0; /* sum_d max |u_d| / h */
  for (int d = 0; d < F->g->dim; d++)
    rate += sf_stag_field_max_error(F->u, d, NULL, NULL) / F->g->h[d];
  return rate;
}

static double choose_dt(const sf_stag_flow *F) {
  const sf_continuum_params *p = F->prm;
  const double rate = max_rate(F);
  double dt = p->dt_max;
  /* without momentum advection and VOF nothing is advected: no CFL limit (implicit steps) */
  if (rate > 0.0 && (p->advect_momentum || p->two_phase)) dt = fmin(dt, p->cfl / rate);
  const double vof_dt = p->two_phase ? sf_stag_flow_vof_max_dt(F) : INFINITY;
  if (isfinite(vof_dt)) dt = fmin(dt, 0.999 * vof_dt);
  if (F->dt_prev > 0 && p->dt_growth > 0) dt = fmin(dt, p->dt_growth * F->dt_prev);
  if (F->t + dt > F->t_stop) dt = F->t_stop - F->t;
  return dt;
}

sf_status sf_stag_flow_step(sf_stag_flow *F, sf_stag_flow_info *info, sf_error *err) {
  sf_stag_flow_info mine = {0};
  sf_stag_flow_vof_velocity(F);
  const double dt = choose_dt(F);
  if (!(dt > 0.0))
    return sf_error_set(err, SF_ERR_NUMERIC, "stag flow: no step (dt = %g at t = %g)", dt, F->t);
  /* 1. VOF with u^n */
  sf_status st = F->prm->two_phase ? sf_stag_flow_vof_advect(F, dt, &mine, err) : SF_OK;
  if (st != SF_OK) return st;
  /* 2. properties: rho(f^{n+1}), eta(f^{n+1}, u^n, p^n), the wall force */
  sf_stag_flow_properties(F);
  st = sf_stag_poisson_set_density(F->P, F->rho, err);
  if (st != SF_OK) return st;
  /* 3. momentum, with the pressure of the step's start */
  if (F->prm->advect_momentum)
    sf_stag_step_advection(F->g, F->u, F->adv);
  else
    sf_stag_field_axpby(F->adv, 0.0, 0.0, F->u);
  sf_stag_flow_momentum_rhs(F, dt);
  sf_stag_flow_open_keep(F);
  st = sf_stag_viscous_set(F->V, F->eta, F->rho, F->friction ? F->drag : NULL, dt, err);
  if (st == SF_OK) st = sf_stag_viscous_solve(F->V, F->rhs, F->u, &mine.viscous, err);
  if (st == SF_OK) sf_stag_flow_open_faces(F, dt);
  /* 4. the exact projection of the pressure increment (0 on the open faces) */
  if (st == SF_OK) st = sf_stag_project(F->P, F->u, dt, 0.0, F->phi, &mine.projection, err);
  if (st != SF_OK) return st;
  sf_stag_field_axpby(F->p, 1.0, 1.0, F->phi);
  F->t += dt;
  F->step++;
  F->dt_prev = dt;
  mine.step = F->step;
  mine.t = F->t;
  mine.dt = dt;
  mine.u_max = sf_stag_field_max_error(F->u, -1, NULL, NULL);
  if (info) *info = mine;
  if (!isfinite(mine.u_max))
    return sf_error_set(err, SF_ERR_NUMERIC, "stag flow: velocity not finite at t = %g (step %ld)",
                        F->t, F->step);
  return SF_OK;
}

void sf_stag_flow_set_stop_time(sf_stag_flow *F, double t_stop) {
  F->t_stop = t_stop;
}
double sf_stag_flow_time(const sf_stag_flow *F) {
  return F->t;
}
double sf_stag_flow_volume(const sf_stag_flow *F) {
  return sf_stag_flow_vof_volume(F);
}
double sf_stag_flow_volume_out(const sf_stag_flow *F) {
  return F->out.sum;
}
double sf_stag_flow_boundary_out(const sf_stag_flow *F) {
  return F->boundary.sum;
}
double sf_stag_flow_dilation(const sf_stag_flow *F) {
  return F->dilation.sum;
}
sf_stag *sf_stag_flow_grid(sf_stag_flow *F) {
  return F->g;
}
sf_stag_field *sf_stag_flow_velocity(sf_stag_flow *F) {
  return F->u;
}
sf_stag_field *sf_stag_flow_pressure(sf_stag_flow *F) {
  return F->p;
}
sf_stag_field *sf_stag_flow_fraction(sf_stag_flow *F) {
  return F->f;
}
sf_stag_field *sf_stag_flow_viscosity(sf_stag_flow *F) {
  return F->eta;
}
sf_stag_field *sf_stag_flow_increment(sf_stag_flow *F) {
  return F->phi;
}
sf_stag_flow_clock sf_stag_flow_get_clock(const sf_stag_flow *F) {
  return (sf_stag_flow_clock){.step = F->step,
                              .t = F->t,
                              .dt_prev = F->dt_prev,
                              .out = {F->out.sum, F->out.c},
                              .boundary = {F->boundary.sum, F->boundary.c},
                              .dilation = {F->dilation.sum, F->dilation.c}};
}
void sf_stag_flow_set_clock(sf_stag_flow *F, const sf_stag_flow_clock *clock) {
  F->step = clock->step;
  F->t = clock->t;
  F->dt_prev = clock->dt_prev;
  F->out = (sf_kahan){clock->out[0], clock->out[1]};
  F->boundary = (sf_kahan){clock->boundary[0], clock->boundary[1]};
  F->dilation = (sf_kahan){clock->dilation[0], clock->dilation[1]};
}
void sf_stag_flow_fields_changed(sf_stag_flow *F) {
  sf_stag_flow_vof_load(F);
  sf_stag_flow_properties(F);
}
