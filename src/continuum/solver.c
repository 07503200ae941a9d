/* solver.c — set-up, time step and state of the continuum mu(I) solver.
 *
 * One step of length dt (the sequence of Basilisk's centered.h with the two-phase and
 * granular modules of Lagrée, Staron & Popinet 2011, JFM 686, 378):
 *   1. VOF: f advected with the projected face velocities (uf, vf) of the last step (vof.h);
 *   2. properties: rho(f), eta(f, u^n, p^n) (mu(I)), friction coefficient beta(p^n, u^n);
 *   3. prediction: u* = u^n - dt div(uf u_f) (BCG face values, advection.c);
 *   4. implicit viscous step with friction, on the velocity including the last acceleration g:
 *        (rho/dt + beta) u** - div(2 eta D(u**)) = rho/dt (u* + dt g)     (viscous.c)
 *      then u*** = u** - dt g;
 *   5. face velocities uf* = face mean of u*** + dt a_f (a_f: gravity on the face);
 *   6. projection: -div(alpha grad p) = -div(uf*)/dt, alpha = 1/rho on faces (face-mean
 *      density), uf = uf* - dt alpha grad_f p (divergence-free to the solver tolerance);
 *   7. cell velocity u^(n+1) = u*** + dt g, g = mean of the face accelerations a_f - alpha
 *      grad_f p of the two faces in each direction (zero on walls).
 * Gravity enters only through face accelerations balanced by face pressure gradients, so a
 * column at rest in hydrostatic pressure stays exactly at rest (balanced force). Pressure
 * conditions: p = 0 on open faces (orifice, open top), half a cell from the centre;
 * homogeneous Neumann (with the consistent a_f - alpha grad p = 0) on walls.
 * Time step: dt = min(cfl h / max|u|, VOF limit, dt_growth dt_prev, dt_max, t_stop - t). */
#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "continuum/continuum_internal.h"
#include "continuum/rheology.h"
#include "siloflow/assert.h"
#include "siloflow/hash.h"

sf_continuum_params sf_continuum_default_params(void) {
  sf_continuum_params p;
  memset(&p, 0, sizeof p);
  p.setup = SF_SETUP_SILO;
  p.nx = 64;
  p.L = 1.0;
  p.H = 4.0;
  p.gx = 0.0;
  p.gy = -1.0;
  p.silo = (sf_geometry){.shape = SF_SILO_RECT,
                         .dimension = SF_DIM_2D,
                         .L = 1.0,
                         .W = 0.0,
                         .H = 4.0,
                         .g = 1.0,
                         .orifice = {.wall = SF_WALL_RIGHT, .y0 = 0.1, .D = 0.5}};
  p.fill_height = 3.9;
  p.rheology = SF_RHEOLOGY_MU_I;
  p.newtonian_viscosity = 1.0;
  p.d = 1.0 / 90.0;
  p.mu_s = 0.4;
  p.dmu = 0.28;
  p.I0 = 0.4;
  p.eta_max = 100.0;
  p.eta_min = 1.0;
  p.light_density = 1e-4;
  p.light_viscosity = 1e-5;
  p.two_phase = true;
  p.advect_momentum = true;
  p.W = 0.0;
  p.mu_w = 0.0;
  p.u_eps = 1e-4;
  p.friction_implicit_p = true;
  p.cfl = 0.45;
  p.dt_max = 0.01;
  p.dt_growth = 1.1;
  p.mg_tolerance = 1e-6;
  p.viscous_tolerance = 1e-4;
  p.mg_max_cycles = 50;
  p.threads = 0;
  return p;
}

sf_status sf_continuum_params_from_case(const sf_case *c, sf_continuum_params *p, sf_error *err) {
  if (c->model.kind != SF_MODEL_CONTINUUM)
    return sf_error_set(err, SF_ERR_INPUT, "not a continuum case (model.type)");
  if (c->model.dimension == SF_DIM_3D)
    return sf_error_set(err, SF_ERR_UNSUPPORTED, "the continuum solver is 2D or pseudo-3D only");
  const double L = c->geometry.L, g = c->geometry.g;
  if (!(L > 0) || !(g > 0))
    return sf_error_set(err, SF_ERR_INPUT, "geometry.L and geometry.g must be positive");
  const double T = sqrt(L / g);
  *p = sf_continuum_default_params();
  p->setup = SF_SETUP_SILO;
  p->nx = c->numerics.cells;
  p->L = 1.0;
  p->H = c->geometry.H / L;
  sf_geometry silo;
  sf_status gs = sf_geometry_from_case(c, &silo, err);
  if (gs != SF_OK) return gs;
  p->silo = sf_geometry_scaled(&silo, L);
  p->silo.g = 1.0;
  p->fill_height = c->geometry.fill_height / L;
  p->d = c->material.d / L;
  p->mu_s = c->material.mu_s;
  p->dmu = c->material.dmu;
  p->I0 = c->material.I0;
  p->eta_max = c->material.eta_max;
  p->eta_min = c->material.eta_min;
  p->light_density = c->material.light_density_ratio;
  p->light_viscosity = c->material.light_viscosity;
  if (c->model.dimension == SF_DIM_PSEUDO3D) {
    if (!(c->geometry.W > 0))
      return sf_error_set(err, SF_ERR_INPUT, "pseudo-3d needs geometry.W > 0");
    p->W = c->geometry.W / L;
    p->mu_w = c->material.mu_w;
  } else {
    p->W = 0;
    p->mu_w = 0;
  }
  p->cfl = c->numerics.cfl;
  p->dt_max = c->numerics.dt_max / T;
  p->mg_tolerance = c->numerics.mg_tolerance;
  p->viscous_tolerance = fmin(100.0 * c->numerics.mg_tolerance, 0.1);
  p->mg_max_cycles = c->numerics.mg_max_cycles;
  p->threads = c->numerics.threads;
  return SF_OK;
}

/* ---- ghosts ---- */

void sf_fill_velocity_ghosts(sf_continuum *s, sf_real *vel) {
  const sf_mg_level *L = sf_mg_get_level(s->visc.mg, 0);
  sf_mg_fill_ghosts(L, 0, vel);
  sf_mg_fill_ghosts(L, 1, vel + s->plane);
  if (s->lid != 0)
    for (int i = -2; i < s->nx + 2; i++) {
      vel[sf_continuum_index(s->nx, i, s->ny)] += 2.0 * s->lid;
      vel[sf_continuum_index(s->nx, i, s->ny + 1)] += 2.0 * s->lid;
    }
}

void sf_fill_scalar_ghosts(const sf_continuum *s, sf_real *x) {
  const int nx = s->nx, ny = s->ny;
  for (int j = 0; j < ny; j++) {
    sf_real *row = x + sf_continuum_index(nx, 0, j);
    if (s->periodic) {
      row[-1] = row[nx - 1];
      row[-2] = row[nx - 2];
      row[nx] = row[0];
      row[nx + 1] = row[1];
    } else {
      row[-1] = row[-2] = row[0];
      row[nx] = row[nx + 1] = row[nx - 1];
    }
  }
  for (int i = -2; i < nx + 2; i++) {
    x[sf_continuum_index(nx, i, -1)] = x[sf_continuum_index(nx, i, -2)] =
        x[sf_continuum_index(nx, i, 0)];
    x[sf_continuum_index(nx, i, ny)] = x[sf_continuum_index(nx, i, ny + 1)] =
        x[sf_continuum_index(nx, i, ny - 1)];
  }
}

/* ---- set-up ---- */

static bool top_open(const sf_continuum_params *p) {
  return p->setup == SF_SETUP_SILO || (p->setup == SF_SETUP_CHANNEL && p->top_open);
}

static sf_status check_params(const sf_continuum_params *p, sf_error *err) {
  if (p->nx < 2 || !(p->L > 0) || !(p->H > 0))
    return sf_error_set(err, SF_ERR_INPUT, "continuum: bad grid (nx %d, L %g, H %g)", p->nx, p->L,
                        p->H);
  if (!(p->cfl > 0 && p->cfl <= 1) || !(p->dt_max > 0) || !(p->mg_tolerance > 0) ||
      !(p->viscous_tolerance > 0) || p->mg_max_cycles < 1)
    return sf_error_set(err, SF_ERR_INPUT, "continuum: bad numerics (cfl %g, dt_max %g)", p->cfl,
                        p->dt_max);
  if (p->rheology == SF_RHEOLOGY_MU_I && (!(p->d > 0) || !(p->eta_max > 0) || !(p->I0 > 0)))
    return sf_error_set(err, SF_ERR_INPUT, "continuum: bad mu(I) parameters (d %g, I0 %g)", p->d,
                        p->I0);
  if (!(p->light_density > 0))
    return sf_error_set(err, SF_ERR_INPUT, "continuum: light_density must be > 0");
  if (p->W < 0 || p->mu_w < 0 || (p->W > 0 && p->mu_w > 0 && !(p->u_eps > 0)))
    return sf_error_set(err, SF_ERR_INPUT, "continuum: bad friction parameters (W %g, mu_w %g)",
                        p->W, p->mu_w);
  const sf_orifice *o = &p->silo.orifice;
  if (p->setup == SF_SETUP_SILO &&
      (o->wall != SF_WALL_RIGHT || o->y0 < 0 || o->D < 0 || o->y0 + o->D > p->H))
    return sf_error_set(err, SF_ERR_INPUT,
                        "continuum: the orifice [%g, %g] is not on the wall x = L of height %g",
                        o->y0, o->y0 + o->D, p->H);
  return SF_OK;
}

#define ALLOC(ptr, n)                                                               \
  do {                                                                              \
    (ptr) = sf_arena_doubles(arena, (n));                                           \
    if (!(ptr)) return sf_error_set(err, SF_ERR_NOMEM, "continuum: out of memory"); \
  } while (0)

sf_status sf_continuum_create(const sf_continuum_params *p, sf_arena *arena, sf_logger *log,
                              sf_continuum **out, sf_error *err) {
  *out = NULL;
  sf_status st = check_params(p, err);
  if (st != SF_OK) return st;
  sf_continuum *s = sf_arena_alloc_zeroed(arena, sizeof *s); /* counters, NULL pointers */
  if (!s) return sf_error_set(err, SF_ERR_NOMEM, "continuum: out of memory");
  s->prm = *p;
  s->log = log;
  s->nx = p->nx;
  s->h = p->L / p->nx;
  s->ny = (int)lround(p->H / s->h);
  if (s->ny < 2) return sf_error_set(err, SF_ERR_INPUT, "continuum: H / h < 2");
  s->stride = s->nx + 2 * SF_CONTINUUM_GHOSTS;
  s->plane = (size_t)s->stride * (size_t)(s->ny + 2 * SF_CONTINUUM_GHOSTS);
  s->periodic = p->setup == SF_SETUP_CHANNEL;
  s->lid = p->setup == SF_SETUP_BOX ? p->lid_velocity : 0.0;
  s->t_stop = INFINITY;
  s->threads = p->threads > 0 ? p->threads : omp_get_max_threads();
  const int nx = s->nx, ny = s->ny;
  const size_t nfx = (size_t)(nx + 1) * ny, nfy = (size_t)nx * (ny + 1);
  ALLOC(s->vel, 2 * s->plane);
  ALLOC(s->rhs, 2 * s->plane);
  ALLOC(s->p, s->plane);
  ALLOC(s->f, s->plane);
  ALLOC(s->eta, s->plane);
  ALLOC(s->inertial, s->plane);
  ALLOC(s->rho, s->plane);
  ALLOC(s->beta, s->plane);
  ALLOC(s->c0, s->plane);
  ALLOC(s->vweight, 2 * s->plane);
  ALLOC(s->gxc, s->plane);
  ALLOC(s->gyc, s->plane);
  ALLOC(s->uf, nfx);
  ALLOC(s->vf, nfy);
  ALLOC(s->alpha_x, nfx);
  ALLOC(s->alpha_y, nfy);
  ALLOC(s->flux_x, nfx);
  ALLOC(s->flux_y, nfy);
  ALLOC(s->gfx, nfx);
  ALLOC(s->gfy, nfy);
  ALLOC(s->kslide, s->plane);
  ALLOC(s->uhat, 2 * s->plane);
  ALLOC(s->fric_work, s->plane);
  ALLOC(s->fcorr, 2 * s->plane);
  ALLOC(s->bk_vel, 2 * s->plane);
  ALLOC(s->bk_p, s->plane);
  ALLOC(s->bk_f, s->plane);
  ALLOC(s->bk_g, 2 * s->plane);
  ALLOC(s->bk_uf, nfx);
  ALLOC(s->bk_vf, nfy);
  s->open_right = sf_arena_alloc(arena, (size_t)ny);
  if (!s->open_right) return sf_error_set(err, SF_ERR_NOMEM, "continuum: out of memory");
  for (int j = 0; j < ny; j++) { /* every row: the box and the channel have no orifice */
    sf_real yc = (j + 0.5) * s->h;
    s->open_right[j] =
        p->setup == SF_SETUP_SILO && sf_geometry_is_open(&p->silo, SF_WALL_RIGHT, yc);
  }

  /* multigrid hierarchies and boundary conditions */
  sf_mg_def dp = sf_mg_default_def(nx, ny, s->h);
  dp.periodic_x = s->periodic;
  dp.threads = s->threads;
  st = sf_mg_create(&dp, arena, &s->mg_p, err);
  if (st != SF_OK) return st;
  sf_mg_def dv = dp;
  dv.ncomp = 2;
  dv.max_coarse_unknowns = 256;
  st = sf_mg_create(&dv, arena, &s->visc.mg, err);
  if (st != SF_OK) return st;
  const bool open_top = top_open(p);
  for (int j = 0; j < ny; j++) {
    bool open = s->open_right[j];
    sf_mg_set_bc(s->mg_p, 0, SF_SIDE_LEFT, j, SF_BC_NEUMANN);
    sf_mg_set_bc(s->mg_p, 0, SF_SIDE_RIGHT, j, open ? SF_BC_DIRICHLET : SF_BC_NEUMANN);
    for (int c = 0; c < 2; c++) {
      sf_mg_set_bc(s->visc.mg, c, SF_SIDE_LEFT, j, SF_BC_DIRICHLET);
      sf_mg_set_bc(s->visc.mg, c, SF_SIDE_RIGHT, j, open ? SF_BC_NEUMANN : SF_BC_DIRICHLET);
    }
  }
  for (int i = 0; i < nx; i++) {
    sf_mg_set_bc(s->mg_p, 0, SF_SIDE_BOTTOM, i, SF_BC_NEUMANN);
    sf_mg_set_bc(s->mg_p, 0, SF_SIDE_TOP, i, open_top ? SF_BC_DIRICHLET : SF_BC_NEUMANN);
    for (int c = 0; c < 2; c++) {
      sf_mg_set_bc(s->visc.mg, c, SF_SIDE_BOTTOM, i, SF_BC_DIRICHLET);
      sf_mg_set_bc(s->visc.mg, c, SF_SIDE_TOP, i, open_top ? SF_BC_NEUMANN : SF_BC_DIRICHLET);
    }
  }
  sf_mg_update_bc(s->mg_p);
  sf_mg_update_bc(s->visc.mg);
  st = sf_diffusion_create(s->mg_p, arena, &s->poisson, err);
  if (st != SF_OK) return st;
  s->cfx = s->cfy = NULL;
  if (p->W > 0 && p->mu_w > 0) {
    st = sf_diffusion_enable_drift(s->poisson, arena, err);
    if (st != SF_OK) return st;
    s->cfx = sf_diffusion_cx(s->poisson);
    s->cfy = sf_diffusion_cy(s->poisson);
  }
  st = sf_viscous_init(&s->visc, s->visc.mg, arena, err);
  if (st != SF_OK) return st;

  if (p->two_phase) {
    sf_vof_def vd = sf_vof_default_def(nx, ny, s->h);
    vd.threads = s->threads;
    if (s->periodic) {
      vd.bc[SF_VOF_LEFT].kind = vd.bc[SF_VOF_RIGHT].kind = SF_VOF_BC_PERIODIC;
    } else if (p->setup == SF_SETUP_SILO) {
      vd.bc[SF_VOF_RIGHT].kind = SF_VOF_BC_OUTFLOW;
      vd.bc[SF_VOF_RIGHT].value = 0.0;
    }
    if (open_top) {
      vd.bc[SF_VOF_TOP].kind = SF_VOF_BC_OUTFLOW;
      vd.bc[SF_VOF_TOP].value = 0.0;
    }
    st = sf_vof_create(&vd, arena, &s->vof, err);
    if (st != SF_OK) return st;
  }
  sf_continuum_init_rest(s, p->setup == SF_SETUP_SILO ? p->fill_height : p->H);
  *out = s;
  return SF_OK;
}

void sf_continuum_destroy(sf_continuum **s) {
  if (s) *s = NULL;
}

/* Discrete hydrostatic pressure for the current rho: a_f - alpha_f grad_f p = 0 on every
 * vertical face, p = 0 on the open top (or p = rho g h/2 in the top cell of a closed domain).
 * A pseudo-3D silo (wall friction) starts instead in the Janssen state, in which the side-wall
 * friction carries the part of the weight that the pressure does not:
 *   dp/dz = rho g - k p,   k = f 2 mu_w / W   (z the depth),
 * discretised by the trapezoidal rule on each vertical face,
 *   p_a (1 + h k_a / 2) = p_b (1 - h k_b / 2) + g h (rho_a + rho_b) / 2,
 * which saturates exactly at p = rho g / k (p = rho g W / (2 mu_w) below a few Janssen lengths
 * W / (2 mu_w)). This is the state of a column poured between walls; the lithostatic pressure
 * instead over-loads the walls (friction 2 L mu_w / W times the weight at depth L) and locks
 * the column, so that the discharge began only after a grid- and dt-dependent creep. The
 * Janssen state is at the Coulomb limit everywhere: the column is held at rest and starts to
 * slide as soon as the orifice lowers the pressure. (The regularised friction has no static
 * part, so a held column drifts back towards lithostatic pressure: docs/continuum.md §12.) */
static void hydrostatic(sf_continuum *s) {
  const int nx = s->nx, ny = s->ny;
  const sf_real g = -s->prm.gy, h = s->h;
  const bool janssen = s->prm.setup == SF_SETUP_SILO && s->prm.W > 0 && s->prm.mu_w > 0;
  const sf_real kw = janssen ? 2.0 * s->prm.mu_w / s->prm.W : 0.0;
  for (int i = 0; i < nx; i++) {
    size_t c = sf_continuum_index(nx, i, ny - 1);
    s->p[c] = g * s->rho[c] * 0.5 * h;
    for (int j = ny - 2; j >= 0; j--) {
      size_t a = sf_continuum_index(nx, i, j), b = sf_continuum_index(nx, i, j + 1);
      if (janssen) {
        sf_real fa = fmin(fmax(s->f[a], 0.0), 1.0), fb = fmin(fmax(s->f[b], 0.0), 1.0);
        sf_real ka = 0.5 * h * kw * fa, kb = fmax(1.0 - 0.5 * h * kw * fb, 0.0);
        s->p[a] = (s->p[b] * kb + g * h * 0.5 * (s->rho[a] + s->rho[b])) / (1.0 + ka);
      } else {
        s->p[a] = s->p[b] + g * h * 0.5 * (s->rho[a] + s->rho[b]);
      }
    }
  }
  sf_fill_scalar_ghosts(s, s->p);
}

void sf_continuum_fields_changed(sf_continuum *s, bool faces_from_cells) {
  const int nx = s->nx, ny = s->ny;
  if (s->vof)
    sf_vof_fill_ghosts(s->vof, s->f);
  else
    sf_fill_scalar_ghosts(s, s->f);
  sf_fill_velocity_ghosts(s, s->vel);
  sf_fill_scalar_ghosts(s, s->p);
  if (faces_from_cells) {
    const sf_real *u = s->vel, *v = s->vel + s->plane;
    for (int j = 0; j < ny; j++)
      for (int i = 0; i <= nx; i++) {
        bool wall = !s->periodic && (i == 0 || (i == nx && !s->open_right[j]));
        size_t c = sf_continuum_index(nx, i, j);
        s->uf[j * (nx + 1) + i] = wall ? 0.0 : 0.5 * (u[c - 1] + u[c]);
      }
    for (int j = 0; j <= ny; j++)
      for (int i = 0; i < nx; i++) {
        bool wall = j == 0 || (j == ny && !top_open(&s->prm));
        size_t c = sf_continuum_index(nx, i, j);
        s->vf[j * nx + i] = wall ? 0.0 : 0.5 * (v[c - s->stride] + v[c]);
      }
  }
  sf_update_properties(s);
}

/* alpha = 1 / (face-mean density) on every face (boundary faces: the cell's density). */
static void face_alpha(sf_continuum *s) {
  const int nx = s->nx, ny = s->ny, st = s->stride;
  for (int j = 0; j < ny; j++)
    for (int i = 0; i <= nx; i++) {
      size_t c = sf_continuum_index(nx, i, j);
      sf_real rw, re;
      if (!s->periodic && (i == 0 || i == nx)) {
        rw = re = s->rho[i == 0 ? c : c - 1];
      } else {
        rw = s->rho[i == 0 ? sf_continuum_index(nx, nx - 1, j) : c - 1];
        re = s->rho[i == nx ? sf_continuum_index(nx, 0, j) : c];
      }
      s->alpha_x[(size_t)j * (nx + 1) + i] = 2.0 / (rw + re);
    }
  for (int j = 0; j <= ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t c = sf_continuum_index(nx, i, j);
      sf_real rb = s->rho[j == 0 ? c : c - st], rt = s->rho[j == ny ? c - st : c];
      s->alpha_y[(size_t)j * nx + i] = 2.0 / (rb + rt);
    }
}

static void correct_faces(sf_continuum *s, sf_real dt);

void sf_continuum_init_rest(sf_continuum *s, sf_real height) {
  const int nx = s->nx, ny = s->ny;
  memset(s->vel, 0, sizeof(sf_real) * 2 * s->plane);
  memset(s->gxc, 0, sizeof(sf_real) * s->plane);
  memset(s->gyc, 0, sizeof(sf_real) * s->plane);
  memset(s->uf, 0, sizeof(sf_real) * (size_t)(nx + 1) * ny);
  memset(s->vf, 0, sizeof(sf_real) * (size_t)nx * (ny + 1));
  memset(s->gfx, 0, sizeof(sf_real) * (size_t)(nx + 1) * ny);
  memset(s->gfy, 0, sizeof(sf_real) * (size_t)nx * (ny + 1));
  if (s->vof) {
    sf_vof_init_half_plane(s->vof, s->f, 0.0, 1.0, height);
  } else {
    for (int j = 0; j < ny; j++) {
      sf_real fr = (height - j * s->h) / s->h;
      fr = fr < 0 ? 0 : (fr > 1 ? 1 : fr);
      for (int i = 0; i < nx; i++) s->f[sf_continuum_index(nx, i, j)] = fr;
    }
    sf_fill_scalar_ghosts(s, s->f);
  }
  memset(s->p, 0, sizeof(sf_real) * s->plane);
  sf_continuum_fields_changed(s, false);
  hydrostatic(s);
  sf_update_properties(s);
  /* the accelerations g of the initial state (gravity not balanced by the hydrostatic
   * pressure, e.g. along a tilted channel), so that the first step's viscous solve sees them */
  face_alpha(s);
  correct_faces(s, 0.0);
  s->t = 0;
  s->dt_prev = 0;
  s->step = 0;
  s->right_flux = NULL;
  s->last_outflow = 0;
}

void sf_continuum_set_stop_time(sf_continuum *s, sf_real t_stop) {
  s->t_stop = t_stop;
}

/* ---- the step ---- */

static sf_real max_abs(const sf_real *x, size_t n) {
  sf_real m = 0;
  for (size_t q = 0; q < n; q++) m = fmax(m, fabs(x[q]));
  return m;
}

static sf_real choose_dt(const sf_continuum *s) {
  const int nx = s->nx, ny = s->ny;
  sf_real umax = fmax(max_abs(s->uf, (size_t)(nx + 1) * ny), max_abs(s->vf, (size_t)nx * (ny + 1)));
  sf_real dt = s->prm.dt_max;
  /* without momentum advection and VOF nothing is advected: no CFL limit (implicit steps) */
  if (umax > 0 && (s->prm.advect_momentum || s->vof)) dt = fmin(dt, s->prm.cfl * s->h / umax);
  if (s->vof) dt = fmin(dt, 0.999 * sf_vof_max_dt(s->vof, s->uf, s->vf));
  if (s->dt_prev > 0 && s->prm.dt_growth > 0) dt = fmin(dt, s->prm.dt_growth * s->dt_prev);
  if (s->t + dt > s->t_stop) dt = s->t_stop - s->t;
  return dt;
}

static void backup(sf_continuum *s, bool restore) {
  const size_t nfx = (size_t)(s->nx + 1) * s->ny, nfy = (size_t)s->nx * (s->ny + 1);
  struct {
    sf_real *a, *b;
    size_t n;
  } m[] = {{s->vel, s->bk_vel, 2 * s->plane},
           {s->p, s->bk_p, s->plane},
           {s->f, s->bk_f, s->plane},
           {s->gxc, s->bk_g, s->plane},
           {s->gyc, s->bk_g + s->plane, s->plane},
           {s->uf, s->bk_uf, nfx},
           {s->vf, s->bk_vf, nfy}};
  for (size_t k = 0; k < sizeof m / sizeof m[0]; k++) {
    if (restore)
      memcpy(m[k].a, m[k].b, sizeof(sf_real) * m[k].n);
    else
      memcpy(m[k].b, m[k].a, sizeof(sf_real) * m[k].n);
  }
}

static sf_status fail(sf_continuum *s, sf_error *err, sf_status code, const char *what) {
  backup(s, true);
  sf_continuum_fields_changed(s, false);
  return sf_error_set(err, code, "continuum solver: %s at t = %.6g (step %ld)", what, s->t,
                      s->step + 1);
}

static sf_mg_options solve_options(const sf_continuum *s) {
  sf_mg_options o = sf_mg_default_options();
  o.tolerance = s->prm.mg_tolerance;
  o.abs_tolerance = 1e-13;
  o.max_cycles = s->prm.mg_max_cycles;
  return o;
}

/* Viscous step: vel <- solution of (rho/dt + beta) u - div(2 eta D u) = rho/dt rhs. */
static sf_status viscous_solve(sf_continuum *s, sf_real dt, sf_mg_stats *stats, sf_error *err) {
  const int nx = s->nx, ny = s->ny;
  sf_real *c0 = s->c0;
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t c = sf_continuum_index(nx, i, j);
      c0[c] = s->rho[c] / dt + s->beta[c];
      s->rhs[c] *= s->rho[c] / dt;
      s->rhs[c + s->plane] *= s->rho[c] / dt;
    }
  if (s->lid != 0) {
    /* inhomogeneous Dirichlet u = lid on the top wall: main term 2 ey U / h^2, and the cross
     * term of the v rows, (ex_e - ex_w) U / h^2 (through the ghosts 2U - u) */
    const sf_real ih2 = 1.0 / (s->h * s->h);
    for (int i = 0; i < nx; i++) {
      size_t c = sf_continuum_index(nx, i, ny - 1);
      sf_real ey = s->eta[c];
      s->rhs[c] += 2.0 * ey * s->lid * ih2;
      sf_real exw = i > 0 ? 0.5 * (s->eta[c] + s->eta[c - 1]) : 0.0;
      sf_real exe = i < nx - 1 ? 0.5 * (s->eta[c] + s->eta[c + 1]) : 0.0;
      s->rhs[c + s->plane] += (exe - exw) * s->lid * ih2;
    }
  }
  sf_viscous_update(&s->visc, s->eta, c0);
  /* convergence measured on r / diagonal (velocity increments): the raw residual is scaled by
   * eta / h^2 up to 1e6 in the quasi-rigid zones, where it would demand needless digits */
  const sf_visc_level *V0 = &s->visc.lev[0];
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t c = sf_continuum_index(nx, i, j);
      s->vweight[c] = 1.0 / V0->diag_u[c];
      s->vweight[c + s->plane] = 1.0 / V0->diag_v[c];
    }
  sf_mg_operator op = sf_viscous_operator(&s->visc);
  sf_mg_options o = solve_options(s);
  o.weight = s->vweight;
  o.tolerance = s->prm.viscous_tolerance;
  sf_status st = sf_mg_solve(s->visc.mg, &op, s->vel, s->rhs, &o, stats, err);
  return st;
}

/* With the pressure p: uf -= dt alpha grad_f p (dt = 0: faces unchanged), the face
 * accelerations a_f - alpha grad_f p (zero on walls) and their cell means g. */
static void correct_faces(sf_continuum *s, sf_real dt) {
  const int nx = s->nx, ny = s->ny, st = s->stride;
  const sf_real h = s->h, gx = s->prm.gx, gy = s->prm.gy;
  const bool open_top = top_open(&s->prm);
  for (int j = 0; j < ny; j++)
    for (int i = 0; i <= nx; i++) {
      size_t c = sf_continuum_index(nx, i, j), q = (size_t)j * (nx + 1) + i;
      sf_real grad;
      if (!s->periodic && (i == 0 || i == nx)) {
        if (i == nx && s->open_right[j])
          grad = (0.0 - s->p[c - 1]) / (0.5 * h);
        else {
          if (dt > 0) s->uf[q] = 0.0;
          s->gfx[q] = 0.0;
          continue;
        }
      } else {
        size_t cw = i == 0 ? sf_continuum_index(nx, nx - 1, j) : c - 1;
        size_t ce = i == nx ? sf_continuum_index(nx, 0, j) : c;
        grad = (s->p[ce] - s->p[cw]) / h;
      }
      s->uf[q] -= dt * s->alpha_x[q] * grad;
      s->gfx[q] = gx - s->alpha_x[q] * grad;
    }
  for (int j = 0; j <= ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t c = sf_continuum_index(nx, i, j), q = (size_t)j * nx + i;
      sf_real grad;
      if (j == 0 || (j == ny && !open_top)) {
        if (dt > 0) s->vf[q] = 0.0;
        s->gfy[q] = 0.0;
        continue;
      }
      grad = j == ny ? (0.0 - s->p[c - st]) / (0.5 * h) : (s->p[c] - s->p[c - st]) / h;
      s->vf[q] -= dt * s->alpha_y[q] * grad;
      s->gfy[q] = gy - s->alpha_y[q] * grad;
    }
  /* cell accelerations: the mean of the two faces, except in the cells next to the open
   * (p = 0) part of the right wall, which take the open face's value. There the cell's
   * correction equals its outlet face's, so the projection keeps u_P = uf (the zero normal
   * gradient of the outflow condition) instead of a mismatch uf - u_P = dt (g_f - g_P) that
   * the outflow would have to buy with an orifice-column pressure of order h^2 / dt
   * (docs/continuum.md section 11). */
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t c = sf_continuum_index(nx, i, j);
      if (!s->periodic && i == nx - 1 && s->open_right[j])
        s->gxc[c] = s->gfx[j * (nx + 1) + i + 1];
      else
        s->gxc[c] = 0.5 * (s->gfx[j * (nx + 1) + i] + s->gfx[j * (nx + 1) + i + 1]);
      s->gyc[c] = 0.5 * (s->gfy[j * nx + i] + s->gfy[(j + 1) * nx + i]);
    }
  sf_fill_scalar_ghosts(s, s->gxc);
  sf_fill_scalar_ghosts(s, s->gyc);
  if (dt > 0 && s->friction_faces) sf_friction_correct(s, s->bk_p, dt);
}

static sf_status projection(sf_continuum *s, sf_real dt, sf_mg_stats *stats, sf_error *err) {
  const int nx = s->nx, ny = s->ny, st = s->stride;
  const sf_real h = s->h, gx = s->prm.gx, gy = s->prm.gy;
  const sf_real *u = s->vel, *v = s->vel + s->plane;
  const bool open_top = top_open(&s->prm);
  sf_real *ax = sf_diffusion_ax(s->poisson), *ay = sf_diffusion_ay(s->poisson);
  /* uf* and alpha on faces */
  for (int j = 0; j < ny; j++)
    for (int i = 0; i <= nx; i++) {
      size_t c = sf_continuum_index(nx, i, j), q = (size_t)j * (nx + 1) + i;
      sf_real al, uf;
      if (!s->periodic && (i == 0 || i == nx)) {
        size_t ci = i == 0 ? c : c - 1;
        al = 1.0 / s->rho[ci];
        uf = (i == nx && s->open_right[j]) ? u[ci] + dt * gx : 0.0;
      } else {
        size_t cw = i == 0 ? sf_continuum_index(nx, nx - 1, j) : c - 1;
        size_t ce = i == nx ? sf_continuum_index(nx, 0, j) : c;
        al = 2.0 / (s->rho[cw] + s->rho[ce]);
        uf = 0.5 * (u[cw] + u[ce]) + dt * gx;
      }
      s->alpha_x[q] = ax[q] = al;
      s->uf[q] = uf;
    }
  for (int j = 0; j <= ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t c = sf_continuum_index(nx, i, j), q = (size_t)j * nx + i;
      sf_real al, vf;
      if (j == 0 || j == ny) {
        size_t ci = j == 0 ? c : c - st;
        al = 1.0 / s->rho[ci];
        vf = (j == ny && open_top) ? v[ci] + dt * gy : 0.0;
      } else {
        al = 2.0 / (s->rho[c - st] + s->rho[c]);
        vf = 0.5 * (v[c - st] + v[c]) + dt * gy;
      }
      s->alpha_y[q] = ay[q] = al;
      s->vf[q] = vf;
    }
  /* right side -div(uf*)/dt, stored in rhs's first plane */
  sf_real *b = s->rhs;
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      sf_real div = (s->uf[j * (nx + 1) + i + 1] - s->uf[j * (nx + 1) + i] +
                     s->vf[(j + 1) * nx + i] - s->vf[j * nx + i]) /
                    h;
      b[sf_continuum_index(nx, i, j)] = -div / dt;
    }
  s->friction_faces = false;
  if (s->cfx && s->prm.friction_implicit_p) {
    sf_friction_faces(s);
    if (s->friction_faces) sf_friction_rhs(s, s->bk_p, b);
  }
  sf_diffusion_update(s->poisson);
  sf_mg_operator op = sf_diffusion_operator(s->poisson);
  sf_mg_options o = solve_options(s);
  sf_status ss = sf_mg_solve(s->mg_p, &op, s->p, b, &o, stats, err);
  if (ss != SF_OK) return ss;
  sf_fill_scalar_ghosts(s, s->p);
  correct_faces(s, dt);
  return SF_OK;
}

/* beta = F / max(|u_pred| - dt F / rho, u_eps), F = f 2 mu_w p+ / W (in beta on entry),
 * u_pred = u* + dt g the friction-free prediction (in rhs). |u_pred| - dt F/rho is the speed
 * after an exact implicit Coulomb step of the cell alone, so beta u^(n+1) reproduces that step
 * where viscous coupling is weak; where friction can stop the cell within the step
 * (|u_pred| <= dt F/rho) beta = F/u_eps, which bounds the speed by u_eps. */
static void friction_coefficient(sf_continuum *s, sf_real dt) {
  const int nx = s->nx, ny = s->ny;
  const sf_real ue = s->prm.u_eps, kw = 2.0 * s->prm.mu_w / s->prm.W;
  const bool implicit_p = s->prm.friction_implicit_p;
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t c = sf_continuum_index(nx, i, j);
      sf_real F = s->beta[c];
      s->kslide[c] = 0;
      if (F <= 0) continue;
      sf_real up = sqrt(s->rhs[c] * s->rhs[c] + s->rhs[c + s->plane] * s->rhs[c + s->plane]);
      bool sliding;
      s->beta[c] = sf_rheology_friction_drag(F, up, dt, s->rho[c], ue, &sliding);
      if (implicit_p && sliding) {
        sf_real f = sf_rheology_clamp01(s->f[c]);
        s->kslide[c] = f * kw;
        s->uhat[c] = s->rhs[c] / up;
        s->uhat[c + s->plane] = s->rhs[c + s->plane] / up;
      }
    }
}

static sf_real rhs_norm(const sf_continuum *s, const sf_real *x, int ncomp) {
  sf_real m = 0;
  for (int c = 0; c < ncomp; c++)
    for (int j = 0; j < s->ny; j++)
      for (int i = 0; i < s->nx; i++)
        m = fmax(m, fabs(x[(size_t)c * s->plane + sf_continuum_index(s->nx, i, j)]));
  return m;
}

sf_status sf_continuum_step(sf_continuum *s, sf_continuum_stats *stats, sf_error *err) {
  const int nx = s->nx, ny = s->ny;
  sf_continuum_stats stt;
  memset(&stt, 0, sizeof stt);
  const sf_real dt = choose_dt(s);
  if (!(dt > 0)) return sf_error_set(err, SF_ERR_NUMERIC, "continuum: no time left (t_stop)");
  backup(s, false);
  /* 1. VOF */
  if (s->vof) {
    sf_vof_fluxes fl;
    sf_status vs = sf_vof_advect(s->vof, s->f, s->uf, s->vf, dt, s->step, &fl, err);
    if (vs != SF_OK) return fail(s, err, vs, "VOF advection failed");
    s->right_flux = fl.right;
    sf_real out = 0;
    for (int j = 0; j < ny; j++)
      if (s->open_right[j]) out += fl.right[j];
    s->last_outflow = out;
    stt.outflow = out;
    stt.outflow_boundary = fl.outflow;
    stt.dilation = fl.dilation;
  }
  /* 2. properties (u^n, p^n, f^(n+1)) */
  sf_fill_velocity_ghosts(s, s->vel);
  sf_update_properties(s);
  /* 3. prediction */
  if (s->prm.advect_momentum) {
    sf_advect_momentum(s, dt, s->rhs);
  } else {
    memcpy(s->rhs, s->vel, sizeof(sf_real) * 2 * s->plane);
  }
  /* 4. viscous step on u* + dt g */
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t c = sf_continuum_index(nx, i, j);
      s->rhs[c] += dt * s->gxc[c];
      s->rhs[c + s->plane] += dt * s->gyc[c];
      /* initial guess: u^n + dt g (the advective increment is rough where eta is large) */
      s->vel[c] += dt * s->gxc[c];
      s->vel[c + s->plane] += dt * s->gyc[c];
    }
  if (s->prm.W > 0 && s->prm.mu_w > 0) friction_coefficient(s, dt);
  sf_status vs = viscous_solve(s, dt, &stt.viscous, err);
  if (vs != SF_OK) return fail(s, err, vs, "viscous solve failed");
  sf_mg_options o = solve_options(s);
  if (!stt.viscous.converged)
    sf_log_warn(s->log, "t = %.5g: viscous solve not converged (%d cycles, residual %.3g -> %.3g)",
                s->t, stt.viscous.cycles, stt.viscous.residual_initial, stt.viscous.residual_final);
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t c = sf_continuum_index(nx, i, j);
      s->vel[c] -= dt * s->gxc[c];
      s->vel[c + s->plane] -= dt * s->gyc[c];
    }
  /* 5-6. projection */
  vs = projection(s, dt, &stt.pressure, err);
  if (vs != SF_OK) return fail(s, err, vs, "pressure solve failed");
  if (!stt.pressure.converged) {
    sf_real bn = rhs_norm(s, s->rhs, 1);
    if (stt.pressure.residual_final > 1e3 * fmax(o.tolerance * bn, o.abs_tolerance))
      return fail(s, err, SF_ERR_NOT_CONVERGED, "pressure solve did not converge");
    sf_log_warn(s->log, "t = %.5g: pressure solve not converged (%d cycles, residual %.3g)", s->t,
                stt.pressure.cycles, stt.pressure.residual_final);
  }
  /* 7. cell velocity */
  sf_real umax = 0;
  int bad_i = -1, bad_j = -1, max_i = 0, max_j = 0;
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t c = sf_continuum_index(nx, i, j);
      if (s->friction_faces) {
        s->vel[c] += dt * s->fcorr[c];
        s->vel[c + s->plane] += dt * s->fcorr[c + s->plane];
      }
      sf_real uu = (s->vel[c] += dt * s->gxc[c]);
      sf_real vv = (s->vel[c + s->plane] += dt * s->gyc[c]);
      sf_real sp = uu * uu + vv * vv;
      if (sp != sp && bad_i < 0) {
        bad_i = i;
        bad_j = j;
      }
      if (sp > umax) {
        umax = sp;
        max_i = i;
        max_j = j;
      }
    }
  umax = sqrt(umax);
  if (bad_i >= 0 || umax > 1e6) {
    char what[160];
    int ci = bad_i >= 0 ? bad_i : max_i, cj = bad_i >= 0 ? bad_j : max_j;
    snprintf(what, sizeof what, "velocity %s in cell (%d, %d) at x = %.4g, y = %.4g",
             bad_i >= 0 ? "is NaN" : "blew up (> 1e6)", ci, cj, (ci + 0.5) * s->h,
             (cj + 0.5) * s->h);
    return fail(s, err, SF_ERR_NUMERIC, what);
  }
  sf_fill_velocity_ghosts(s, s->vel);
  sf_real dmax = 0;
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      sf_real div = (s->uf[j * (nx + 1) + i + 1] - s->uf[j * (nx + 1) + i] +
                     s->vf[(j + 1) * nx + i] - s->vf[j * nx + i]) /
                    s->h;
      dmax = fmax(dmax, fabs(div));
    }
  s->t += dt;
  s->step++;
  s->dt_prev = dt;
  stt.step = s->step;
  stt.t = s->t;
  stt.dt = dt;
  stt.u_max = umax;
  stt.div_max = dmax;
  if (stats) *stats = stt;
  return SF_OK;
}

/* ---- accessors ---- */

const sf_continuum_params *sf_continuum_get_params(const sf_continuum *s) {
  return &s->prm;
}
sf_real sf_continuum_time(const sf_continuum *s) {
  return s->t;
}
long sf_continuum_steps(const sf_continuum *s) {
  return s->step;
}
int sf_continuum_nx(const sf_continuum *s) {
  return s->nx;
}
int sf_continuum_ny(const sf_continuum *s) {
  return s->ny;
}
sf_real sf_continuum_h(const sf_continuum *s) {
  return s->h;
}
size_t sf_continuum_field_size(const sf_continuum *s) {
  return s->plane;
}

sf_real *sf_continuum_field_mut(sf_continuum *s, sf_continuum_field_id which) {
  switch (which) {
    case SF_FIELD_U:
      return s->vel;
    case SF_FIELD_V:
      return s->vel + s->plane;
    case SF_FIELD_P:
      return s->p;
    case SF_FIELD_F:
      return s->f;
    case SF_FIELD_ETA:
      return s->eta;
    case SF_FIELD_I:
      return s->inertial;
    case SF_FIELD_RHO:
      return s->rho;
    default:
      break;
  }
  SF_ASSERT(!"unknown field");
  return NULL;
}

const sf_real *sf_continuum_field(const sf_continuum *s, sf_continuum_field_id which) {
  return sf_continuum_field_mut((sf_continuum *)s, which);
}

const sf_real *sf_continuum_uf(const sf_continuum *s) {
  return s->uf;
}
const sf_real *sf_continuum_vf(const sf_continuum *s) {
  return s->vf;
}

sf_real sf_continuum_grain_volume(const sf_continuum *s) {
  if (s->vof) return sf_vof_volume(s->vof, s->f);
  sf_real v = 0;
  for (int j = 0; j < s->ny; j++)
    for (int i = 0; i < s->nx; i++) v += s->f[sf_continuum_index(s->nx, i, j)];
  return v * s->h * s->h;
}

sf_real sf_continuum_last_outflow(const sf_continuum *s) {
  return s->last_outflow;
}
const sf_real *sf_continuum_last_right_fluxes(const sf_continuum *s) {
  return s->right_flux;
}
bool sf_continuum_is_orifice_face(const sf_continuum *s, int j) {
  return j >= 0 && j < s->ny && s->open_right[j];
}

/* ---- checkpoint ---- */

#define STATE_MAGIC 0x53464331u /* "SFC1" */

typedef struct state_header {
  uint32_t magic;
  int32_t nx, ny, two_phase;
  int64_t step;
  double t, dt_prev;
} state_header;

static size_t state_values(const sf_continuum *s) {
  const size_t nfx = (size_t)(s->nx + 1) * s->ny, nfy = (size_t)s->nx * (s->ny + 1);
  return 2 * s->plane + 2 * s->plane + 2 * s->plane + nfx + nfy; /* vel, p+f, g, faces */
}

size_t sf_continuum_state_size(const sf_continuum *s) {
  return sizeof(state_header) + sizeof(sf_real) * state_values(s);
}

/* The evolving arrays of the state, in checkpoint order; returns their count (7). */
enum { STATE_ARRAYS = 7 };
typedef struct state_array {
  sf_real *a;
  size_t n;
} state_array;
static int state_arrays(const sf_continuum *s, state_array m[STATE_ARRAYS]) {
  const size_t nfx = (size_t)(s->nx + 1) * s->ny, nfy = (size_t)s->nx * (s->ny + 1);
  const state_array all[STATE_ARRAYS] = {
      {s->vel, 2 * s->plane}, {s->p, s->plane}, {s->f, s->plane}, {s->gxc, s->plane},
      {s->gyc, s->plane},     {s->uf, nfx},     {s->vf, nfy}};
  for (int k = 0; k < STATE_ARRAYS; k++) m[k] = all[k];
  return STATE_ARRAYS;
}

void sf_continuum_state_save(const sf_continuum *s, void *buf) {
  state_header hd = {STATE_MAGIC, s->nx, s->ny, s->prm.two_phase, s->step, s->t, s->dt_prev};
  unsigned char *q = buf;
  memcpy(q, &hd, sizeof hd);
  q += sizeof hd;
  state_array m[STATE_ARRAYS];
  for (int k = 0, n = state_arrays(s, m); k < n; k++) {
    memcpy(q, m[k].a, sizeof(sf_real) * m[k].n);
    q += sizeof(sf_real) * m[k].n;
  }
}

uint64_t sf_continuum_state_hash(const sf_continuum *s) {
  int64_t step = s->step;
  uint64_t h = sf_hash_bytes(SF_HASH_SEED, &step, sizeof step);
  h = sf_hash_bytes(h, &s->t, sizeof s->t);
  state_array m[STATE_ARRAYS];
  for (int k = 0, n = state_arrays(s, m); k < n; k++)
    h = sf_hash_bytes(h, m[k].a, sizeof(sf_real) * m[k].n);
  return h;
}

sf_status sf_continuum_state_load(sf_continuum *s, const void *buf, size_t size, sf_error *err) {
  state_header hd;
  if (size != sf_continuum_state_size(s))
    return sf_error_set(err, SF_ERR_INPUT, "checkpoint: %zu bytes, expected %zu (another grid?)",
                        size, sf_continuum_state_size(s));
  const unsigned char *q = buf;
  memcpy(&hd, q, sizeof hd);
  q += sizeof hd;
  if (hd.magic != STATE_MAGIC || hd.nx != s->nx || hd.ny != s->ny)
    return sf_error_set(err, SF_ERR_INPUT, "checkpoint: grid %d x %d does not match %d x %d", hd.nx,
                        hd.ny, s->nx, s->ny);
  if (hd.step < 0 || !(isfinite(hd.t) && hd.t >= 0.0) ||
      !(isfinite(hd.dt_prev) && hd.dt_prev >= 0.0) || hd.two_phase != s->prm.two_phase)
    return sf_error_set(err, SF_ERR_INPUT,
                        "checkpoint: step %lld, t = %g s, dt = %g s, two-phase %d: "
                        "out of range or not this case's",
                        (long long)hd.step, hd.t, hd.dt_prev, (int)hd.two_phase);
  state_array m[STATE_ARRAYS];
  /* every value finite before any is copied: a refused state leaves the solver as it was */
  const size_t nvalues = state_values(s);
  for (size_t k = 0; k < nvalues; k++) {
    sf_real v;
    memcpy(&v, q + k * sizeof v, sizeof v);
    if (!isfinite(v))
      return sf_error_set(err, SF_ERR_INPUT, "checkpoint: value %zu of the state is not finite", k);
  }
  for (int k = 0, n = state_arrays(s, m); k < n; k++) {
    memcpy(m[k].a, q, sizeof(sf_real) * m[k].n);
    q += sizeof(sf_real) * m[k].n;
  }
  s->step = hd.step;
  s->t = hd.t;
  s->dt_prev = hd.dt_prev;
  s->right_flux = NULL;
  s->last_outflow = 0;
  sf_continuum_fields_changed(s, false);
  return SF_OK;
}
