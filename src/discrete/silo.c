/* silo.c — the 2D lateral-orifice silo of disks: walls, deposition, the packing cache, the
 * opening, the outlet crossings, re-insertion, and the outlet and field samples (geometry
 * and rules in include/siloflow/silo_discrete.h; docs/model.md §3).
 *
 * Deposition: the disks start on a square lattice of pitch 1.05 d_M (a loose packing of
 * solid fraction ~0.7) with a small random jitter and fall into the closed silo; the world
 * is stepped until the kinetic energy per disk drops below settle_energy * m g d, with m the
 * mean disk mass (the default 1e-4 means a mean speed of about 0.014 sqrt(g d)), after at
 * least the free-fall time of the lattice's height. The packing (full world state and RNG
 * state) is cached, so that a run from the cache is bit-identical to one that deposited. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "siloflow/assert.h"
#include "siloflow/checkpoint.h"
#include "siloflow/silo_discrete.h"

static const double sf_pi = 3.14159265358979323846;

struct sf_silo {
  sf_silo_params p;
  sf_silo_layout geo;
  sf_dem *world;
  sf_rng *rng;
  int door;
  sf_silo_counters counters;
  double total_mass;
  double *xprev;
  int *root; /* re-insertion: union-find over the loaded contacts, particles + 1 (last: walls) */
  /* the state before the step in progress (sf_silo_step puts it back when the step fails):
   * disks (particles each), warm-start list (contact capacity each), RNG (saved before the
   * step's first re-insertion draws from it) */
  sf_real *keep_x, *keep_y, *keep_vx, *keep_vy, *keep_w, *keep_rn, *keep_rt;
  int *keep_i, *keep_j;
  unsigned char *keep_rng;
};

sf_silo_params sf_silo_params_from_case(const sf_case *c) {
  sf_silo_params p;
  memset(&p, 0, sizeof p);
  sf_error ignored; /* a validated case always has a geometry; create() checks it again */
  if (sf_geometry_from_case(c, &p.geometry, &ignored) != SF_OK) p.geometry.orifice.D = NAN;
  p.d = c->material.d;
  p.dispersion = c->material.dispersion;
  p.rho_p = c->material.rho_p;
  p.friction_particle = c->material.friction_particle;
  p.friction_wall = c->material.friction_wall;
  p.restitution = c->material.restitution;
  p.g = c->geometry.g;
  p.dt = sf_case_discrete_dt(c);
  p.theta = c->numerics.theta;
  p.nlgs_tolerance = c->numerics.nlgs_tolerance;
  p.nlgs_max_iterations = c->numerics.nlgs_max_iterations;
  p.nlgs_relaxation = 1.0;
  p.nlgs_residual = c->numerics.nlgs_residual;
  p.nlgs_residual_interval = c->numerics.nlgs_residual_interval;
  p.nlgs_skip_zero = c->numerics.nlgs_skip_zero;
  p.threads = c->numerics.threads > 0 ? c->numerics.threads : omp_get_max_threads();
  p.particles = c->numerics.particles;
  p.seed = c->numerics.seed;
  p.settle_energy = 1e-4;
  p.settle_max_steps = 60000;
  p.order = SF_ORDER_BANDS;
  return p;
}

sf_dem *sf_silo_world(sf_silo *s) {
  return s->world;
}
sf_rng *sf_silo_rng(sf_silo *s) {
  return s->rng;
}
const sf_silo_layout *sf_silo_get_layout(const sf_silo *s) {
  return &s->geo;
}
const sf_silo_params *sf_silo_get_params(const sf_silo *s) {
  return &s->p;
}
sf_silo_counters *sf_silo_get_counters(sf_silo *s) {
  return &s->counters;
}
double sf_silo_total_mass(const sf_silo *s) {
  return s->total_mass;
}
bool sf_silo_is_open(const sf_silo *s) {
  return s->counters.open != 0;
}

static int lattice_columns(const sf_silo *s) {
  int cols = (int)floor(s->p.geometry.L / (1.05 * s->geo.d_M));
  return cols < 1 ? 1 : cols;
}

sf_status sf_silo_create(const sf_silo_params *p, sf_silo **out, sf_error *err) {
  *out = NULL;
  if (!(p->d > 0.0) || !(p->dispersion >= 0.0 && p->dispersion < 1.0) || !(p->geometry.L > p->d) ||
      !(p->geometry.orifice.D > 0.0) || !(p->geometry.orifice.y0 >= 0.0) || p->particles < 1 ||
      !(p->g > 0.0))
    return sf_error_set(err, SF_ERR_INPUT,
                        "discrete silo: need d > 0, dispersion in [0, 1), L > d, D > 0, y0 >= 0, "
                        "particles >= 1 and g > 0");
  sf_silo *s = calloc(1, sizeof *s);
  if (!s) return sf_error_set(err, SF_ERR_NOMEM, "discrete silo: out of memory");
  s->p = *p;
  s->geo.silo = &s->p.geometry;
  s->geo.r_min = 0.5 * p->d * (1.0 - 0.5 * p->dispersion);
  s->geo.r_max = 0.5 * p->d * (1.0 + 0.5 * p->dispersion);
  const double dM = 2.0 * s->geo.r_max;
  s->geo.d_M = dM;
  s->geo.x_out = p->geometry.L + 0.5 * dM;
  if (p->geometry.orifice.y0 < 0.5 * dM) {
    free(s);
    return sf_error_set(err, SF_ERR_INPUT,
                        "discrete silo: orifice.y0 = %g m must be at least half "
                        "the largest diameter (%g m) for the rounded wall end",
                        p->geometry.orifice.y0, 0.5 * dM);
  }
  int cols = lattice_columns(s);
  int rows = (p->particles + cols - 1) / cols;
  double lattice_top = (rows + 0.5) * 1.05 * dM;
  s->geo.wall_top =
      fmax(lattice_top + 2.0 * dM, p->geometry.orifice.y0 + p->geometry.orifice.D + 4.0 * dM);

  sf_dem_params dp = sf_dem_default_params();
  dp.dt = p->dt;
  dp.theta = p->theta;
  dp.gx = 0.0;
  dp.gy = -p->g;
  dp.rho = p->rho_p;
  dp.friction = p->friction_particle;
  dp.restitution = p->restitution;
  dp.nlgs_tolerance = p->nlgs_tolerance;
  dp.nlgs_max_iterations = p->nlgs_max_iterations;
  dp.nlgs_relaxation = p->nlgs_relaxation > 0.0 ? p->nlgs_relaxation : 1.0;
  dp.nlgs_residual = p->nlgs_residual;
  dp.nlgs_residual_interval = p->nlgs_residual_interval > 0 ? p->nlgs_residual_interval : 10;
  dp.nlgs_skip_zero = p->nlgs_skip_zero;
  dp.threads = p->threads;
  dp.max_radius = s->geo.r_max;
  dp.capacity = p->particles;
  dp.xmin = -3.0 * dM;
  dp.xmax = p->geometry.L + dM + fmax(0.25, 15.0 * p->geometry.orifice.D);
  dp.ymin = -dM - 0.05;
  dp.ymax = s->geo.wall_top + 20.0 * dM;
  dp.order = p->order;
  sf_status st = sf_dem_create(&dp, &s->world, err);
  if (st != SF_OK) {
    free(s);
    return st;
  }
  s->rng = sf_rng_create(p->seed);
  s->xprev = malloc((size_t)p->particles * sizeof(double));
  s->root = malloc(((size_t)p->particles + 1) * sizeof(int));
  const size_t np = (size_t)p->particles, nc = (size_t)sf_dem_contact_capacity(s->world);
  s->keep_x = malloc(np * sizeof(sf_real));
  s->keep_y = malloc(np * sizeof(sf_real));
  s->keep_vx = malloc(np * sizeof(sf_real));
  s->keep_vy = malloc(np * sizeof(sf_real));
  s->keep_w = malloc(np * sizeof(sf_real));
  s->keep_rn = malloc(nc * sizeof(sf_real));
  s->keep_rt = malloc(nc * sizeof(sf_real));
  s->keep_i = malloc(nc * sizeof(int));
  s->keep_j = malloc(nc * sizeof(int));
  s->keep_rng = s->rng ? malloc(sf_rng_state_size(s->rng) + 1) : NULL;
  if (!s->rng || !s->xprev || !s->root || !s->keep_x || !s->keep_y || !s->keep_vx || !s->keep_vy ||
      !s->keep_w || !s->keep_rn || !s->keep_rt || !s->keep_i || !s->keep_j || !s->keep_rng) {
    sf_silo_destroy(&s);
    return sf_error_set(err, SF_ERR_NOMEM, "discrete silo: out of memory");
  }
  const double L = p->geometry.L, y0 = p->geometry.orifice.y0, D = p->geometry.orifice.D,
               H = s->geo.wall_top, mw = p->friction_wall;
  sf_dem *w = s->world;
  sf_dem_add_segment(w, 0.0, 0.0, L, 0.0, mw);         /* floor */
  sf_dem_add_segment(w, 0.0, 0.0, 0.0, H, mw);         /* left wall */
  sf_dem_add_segment(w, L, 0.0, L, y0 - 0.5 * dM, mw); /* lower right */
  sf_dem_add_arc(w, L + 0.5 * dM, y0 - 0.5 * dM, 0.5 * dM, 0.0, sf_pi, mw);
  sf_dem_add_segment(w, L + dM, y0 - 0.5 * dM, L + dM, -dM, mw);
  sf_dem_add_segment(w, L, y0 + D + 0.5 * dM, L, H, mw); /* upper right */
  sf_dem_add_arc(w, L + 0.5 * dM, y0 + D + 0.5 * dM, 0.5 * dM, sf_pi, 2.0 * sf_pi, mw);
  sf_dem_add_segment(w, L + dM, y0 + D + 0.5 * dM, L + dM, H, mw);
  sf_dem_add_segment(w, L, H, L + dM, H, mw);
  s->door = sf_dem_add_segment(w, L, y0 - 0.5 * dM, L, y0 + D + 0.5 * dM, mw); /* door */
  SF_ASSERT(s->door >= 0);
  *out = s;
  return SF_OK;
}

void sf_silo_destroy(sf_silo **silo) {
  if (!silo || !*silo) return;
  sf_dem_destroy(&(*silo)->world);
  sf_rng_destroy(&(*silo)->rng);
  free((*silo)->xprev);
  free((*silo)->root);
  sf_silo *s = *silo;
  free(s->keep_x);
  free(s->keep_y);
  free(s->keep_vx);
  free(s->keep_vy);
  free(s->keep_w);
  free(s->keep_rn);
  free(s->keep_rt);
  free(s->keep_i);
  free(s->keep_j);
  free(s->keep_rng);
  free(*silo);
  *silo = NULL;
}

void sf_silo_open(sf_silo *s) {
  sf_dem_wall_set_active(s->world, s->door, false);
  s->counters.open = 1;
}

static double mean_disk_mass(const sf_silo *s) {
  double r = 0.5 * s->p.d;
  return s->p.rho_p * sf_pi * r * r;
}

double sf_silo_phi_b(sf_silo *s, double *column_height) {
  sf_dem_bodies b = sf_dem_get_bodies(s->world);
  double top = 0.0;
  for (int k = 0; k < b.n; k++)
    if (b.x[k] < s->p.geometry.L) top = fmax(top, b.y[k] + b.r[k]);
  if (column_height) *column_height = top;
  double x0 = 2.0 * s->geo.d_M, x1 = s->p.geometry.L - 2.0 * s->geo.d_M;
  double y0 = 0.25 * top, y1 = 0.75 * top;
  if (!(x1 > x0) || !(y1 > y0)) return NAN;
  double area = 0.0;
  for (int k = 0; k < b.n; k++)
    if (b.x[k] >= x0 && b.x[k] < x1 && b.y[k] >= y0 && b.y[k] < y1) area += sf_pi * b.r[k] * b.r[k];
  return area / ((x1 - x0) * (y1 - y0));
}

static uint64_t packing_key(const sf_silo *s) {
  char text[1024];
  const sf_silo_params *p = &s->p;
  snprintf(text, sizeof text,
           "siloflow-packing-4|L=%.17g|D=%.17g|y0=%.17g|d=%.17g|disp=%.17g|rho=%.17g|mup=%.17g|"
           "muw=%.17g|e=%.17g|g=%.17g|dt=%.17g|theta=%.17g|tol=%.17g|it=%d|N=%d|seed=%llu|"
           "settle=%.17g|cap=%d|order=%d",
           p->geometry.L, p->geometry.orifice.D, p->geometry.orifice.y0, p->d, p->dispersion,
           p->rho_p, p->friction_particle, p->friction_wall, p->restitution, p->g, p->dt, p->theta,
           p->nlgs_tolerance, p->nlgs_max_iterations, p->particles, (unsigned long long)p->seed,
           p->settle_energy, p->settle_max_steps, (int)p->order);
  /* the relaxation enters the key only when it is not plain NLGS, so that the packings cached
   * before it existed keep their keys */
  const double omega = p->nlgs_relaxation > 0.0 ? p->nlgs_relaxation : 1.0;
  if (omega != 1.0) {
    size_t len = strlen(text);
    snprintf(text + len, sizeof text - len, "|relax=%.17g", omega);
  }
  /* likewise the true-residual rule, only when it is on */
  if (p->nlgs_residual > 0.0) {
    size_t len = strlen(text);
    snprintf(text + len, sizeof text - len, "|res=%.17g|every=%d%s", p->nlgs_residual,
             p->nlgs_residual_interval, p->nlgs_skip_zero ? "|skip0" : "");
  }
  uint64_t h = 1469598103934665603ULL;
  for (const char *c = text; *c; c++) {
    h ^= (unsigned char)*c;
    h *= 1099511628211ULL;
  }
  return h;
}

/* Writes the world + RNG state as the packing cache. */
static sf_status write_packing(sf_silo *s, const char *path, const sf_deposit_info *info,
                               sf_error *err) {
  sf_checkpoint_writer *cw = NULL;
  sf_status st = sf_checkpoint_create(&cw, path, err);
  if (st != SF_OK) return st;
  if ((st = sf_silo_write_state(s, cw, err)) ||
      (st = sf_checkpoint_set_int64(cw, "settle_steps", info->steps, err)) ||
      (st = sf_checkpoint_set_double(cw, "settle_energy", info->energy, err)) ||
      (st = sf_checkpoint_set_int64(cw, "settled", info->settled, err))) {
    sf_checkpoint_abort(&cw);
    return st;
  }
  return sf_checkpoint_commit(&cw, err);
}

/* A state read from a checkpoint or the packing cache is checked against the case before it
 * is used: counts, the RNG state, finite positions and velocities, the disks' radii and the
 * contacts' bodies (sf_dem_restore). A bad one is SF_ERR_IO naming the file. */
static bool all_finite(const sf_real *v, size_t n) {
  for (size_t k = 0; k < n; k++)
    if (!isfinite(v[k])) return false;
  return true;
}

sf_status sf_silo_read_state(sf_silo *s, sf_checkpoint_reader *r, sf_error *err) {
  const char *file = sf_checkpoint_file(r);
  size_t n = 0, nc = 0, rs = sf_rng_state_size(s->rng), rs_stored = 0;
  sf_status st;
  if ((st = sf_checkpoint_length(r, "disks/x", &n, err))) return st;
  if ((st = sf_checkpoint_length(r, "contacts/i", &nc, err))) return st;
  if ((st = sf_checkpoint_length(r, "rng", &rs_stored, err))) return st;
  if (n != (size_t)s->p.particles)
    return sf_error_set(err, SF_ERR_IO, "%s: the state has %zu disks, the case %d", file, n,
                        s->p.particles);
  sf_dem_state_view v = sf_dem_state(s->world);
  if (nc > (size_t)6 * s->p.particles + 64)
    return sf_error_set(err, SF_ERR_IO, "%s: the state has %zu contacts: too many for %d disks",
                        file, nc, s->p.particles);
  if (rs_stored != rs)
    return sf_error_set(err, SF_ERR_IO, "%s: the RNG state has %zu bytes, expected %zu", file,
                        rs_stored, rs);
  unsigned char *rbuf = malloc(rs ? rs : 1);
  if (!rbuf) return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  double t = 0.0;
  int64_t step = 0;
  if ((st = sf_checkpoint_read_double(r, "disks/x", v.x, n, err)) ||
      (st = sf_checkpoint_read_double(r, "disks/y", v.y, n, err)) ||
      (st = sf_checkpoint_read_double(r, "disks/vx", v.vx, n, err)) ||
      (st = sf_checkpoint_read_double(r, "disks/vy", v.vy, n, err)) ||
      (st = sf_checkpoint_read_double(r, "disks/w", v.w, n, err)) ||
      (st = sf_checkpoint_read_double(r, "disks/r", v.r, n, err)) ||
      (st = sf_checkpoint_read_int32(r, "contacts/i", v.body_i, nc, err)) ||
      (st = sf_checkpoint_read_int32(r, "contacts/j", v.body_j, nc, err)) ||
      (st = sf_checkpoint_read_double(r, "contacts/rn", v.rn, nc, err)) ||
      (st = sf_checkpoint_read_double(r, "contacts/rt", v.rt, nc, err)) ||
      (st = sf_checkpoint_read_bytes(r, "rng", rbuf, rs, err)) ||
      (st = sf_checkpoint_get_double(r, "t", &t, err)) ||
      (st = sf_checkpoint_get_int64(r, "step", &step, err))) {
    free(rbuf);
    return st;
  }
  sf_error e2;
  if (!all_finite(v.x, n) || !all_finite(v.y, n) || !all_finite(v.vx, n) || !all_finite(v.vy, n) ||
      !all_finite(v.w, n) || !all_finite(v.rn, nc) || !all_finite(v.rt, nc))
    st = sf_error_set(err, SF_ERR_IO,
                      "%s: the state holds a non-finite position, velocity or impulse", file);
  else if (!(isfinite(t) && t >= 0.0) || step < 0)
    st = sf_error_set(err, SF_ERR_IO, "%s: the state's time t = %g s, step %lld: out of range",
                      file, t, (long long)step);
  else if (sf_rng_state_load(s->rng, rbuf, rs, &e2) != SF_OK)
    st = sf_error_set(err, SF_ERR_IO, "%s: %s", file, e2.message);
  free(rbuf);
  if (st != SF_OK) return st;
  if (sf_dem_restore(s->world, (int)n, (int)nc, t, step, &e2) != SF_OK)
    return sf_error_set(err, SF_ERR_IO, "%s: %s", file, e2.message);
  sf_dem_bodies b = sf_dem_get_bodies(s->world);
  s->total_mass = 0.0;
  for (int k = 0; k < b.n; k++) s->total_mass += b.m[k];
  return SF_OK;
}

sf_status sf_silo_write_state(sf_silo *s, sf_checkpoint_writer *cw, sf_error *err) {
  sf_dem_state_view v = sf_dem_state(s->world);
  size_t n = (size_t)v.n, nc = (size_t)v.ncontacts;
  size_t rs = sf_rng_state_size(s->rng);
  unsigned char *rbuf = malloc(rs ? rs : 1);
  if (!rbuf) return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  sf_rng_state_save(s->rng, rbuf);
  sf_status st;
  if ((st = sf_checkpoint_write_double(cw, "disks/x", v.x, n, err)) ||
      (st = sf_checkpoint_write_double(cw, "disks/y", v.y, n, err)) ||
      (st = sf_checkpoint_write_double(cw, "disks/vx", v.vx, n, err)) ||
      (st = sf_checkpoint_write_double(cw, "disks/vy", v.vy, n, err)) ||
      (st = sf_checkpoint_write_double(cw, "disks/w", v.w, n, err)) ||
      (st = sf_checkpoint_write_double(cw, "disks/r", v.r, n, err)) ||
      (st = sf_checkpoint_write_int32(cw, "contacts/i", v.body_i, nc, err)) ||
      (st = sf_checkpoint_write_int32(cw, "contacts/j", v.body_j, nc, err)) ||
      (st = sf_checkpoint_write_double(cw, "contacts/rn", v.rn, nc, err)) ||
      (st = sf_checkpoint_write_double(cw, "contacts/rt", v.rt, nc, err)) ||
      (st = sf_checkpoint_write_bytes(cw, "rng", rbuf, rs, err)) ||
      (st = sf_checkpoint_set_double(cw, "t", v.t, err)) ||
      (st = sf_checkpoint_set_int64(cw, "step", v.step, err))) {
    free(rbuf);
    return st;
  }
  free(rbuf);
  return SF_OK;
}

static sf_status read_packing(sf_silo *s, const char *path, sf_deposit_info *info, sf_error *err) {
  sf_checkpoint_reader *r = NULL;
  sf_status st = sf_checkpoint_open(&r, path, err);
  if (st != SF_OK) return st;
  st = sf_silo_read_state(s, r, err);
  int64_t steps = 0, settled = 0;
  double energy = 0.0;
  if (st == SF_OK && ((st = sf_checkpoint_get_int64(r, "settle_steps", &steps, err)) ||
                      (st = sf_checkpoint_get_double(r, "settle_energy", &energy, err)) ||
                      (st = sf_checkpoint_get_int64(r, "settled", &settled, err)))) {
  }
  sf_checkpoint_close(&r);
  info->steps = (int)steps;
  info->energy = energy;
  info->settled = settled != 0;
  return st;
}

sf_status sf_silo_deposit(sf_silo *s, const char *cache_dir, sf_logger *log, sf_deposit_info *info,
                          sf_error *err) {
  return sf_silo_deposit_until(s, cache_dir, log, NULL, info, err);
}

sf_status sf_silo_deposit_until(sf_silo *s, const char *cache_dir, sf_logger *log,
                                volatile sig_atomic_t *stop, sf_deposit_info *info, sf_error *err) {
  memset(info, 0, sizeof *info);
  char path[4200] = "";
  if (cache_dir) {
    snprintf(path, sizeof path, "%s/packing-%016llx.h5", cache_dir,
             (unsigned long long)packing_key(s));
    struct stat stt;
    if (stat(path, &stt) == 0) {
      sf_error e2;
      if (read_packing(s, path, info, &e2) == SF_OK) {
        info->from_cache = true;
        info->phi_b = sf_silo_phi_b(s, &info->column_height);
        sf_log_info(log, "packing read from the cache %s (phi_b = %.4f)", path, info->phi_b);
        return SF_OK;
      }
      sf_log_warn(log, "packing cache %s unusable (%s): depositing again", path, e2.message);
      /* a partly read state is overwritten below */
    }
  }
  sf_dem *w = s->world;
  const double dM = s->geo.d_M, L = s->p.geometry.L;
  const int cols = lattice_columns(s);
  const double pitch = 1.05 * dM;
  sf_dem_state_view v0 = sf_dem_state(w);
  if (v0.n != 0) {
    /* restart the deposition from scratch on a world that was partly restored */
    sf_status st = sf_dem_restore(w, 0, 0, 0.0, 0, err);
    if (st != SF_OK) return st;
    sf_rng_destroy(&s->rng);
    s->rng = sf_rng_create(s->p.seed);
    if (!s->rng) return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  }
  for (int k = 0; k < s->p.particles; k++) {
    int row = k / cols, col = k % cols;
    double x = (col + 0.5) * L / cols + sf_rng_uniform_range(s->rng, -0.02, 0.02) * s->p.d;
    double y = 0.5 * dM + 0.05 * dM + row * pitch;
    double r = sf_rng_uniform_range(s->rng, s->geo.r_min, s->geo.r_max);
    sf_status st = sf_dem_add_disk(w, x, y, r, NULL, err);
    if (st != SF_OK) return st;
  }
  sf_dem_bodies b = sf_dem_get_bodies(w);
  s->total_mass = 0.0;
  for (int k = 0; k < b.n; k++) s->total_mass += b.m[k];
  const double m_mean = mean_disk_mass(s);
  const double e_ref = m_mean * s->p.g * s->p.d;
  const double lattice_h = (s->p.particles / cols + 1) * pitch;
  const int min_steps = (int)ceil(sqrt(2.0 * lattice_h / s->p.g) / s->p.dt);
  sf_dem_step_stats st;
  double energy = 0.0;
  int step = 0;
  /* Deposition numerics: theta = 1 (the end-of-step gap condition is then exact, so the
   * impacts of the collapsing lattice, up to ~1 m/s, do not interpenetrate by v dt/2) with
   * the case's tolerance and cap; the case's theta is restored for the discharge. */
  sf_dem_set_numerics(w, 1.0, s->p.nlgs_tolerance, s->p.nlgs_max_iterations);
  int unconverged = 0;
  for (; step < s->p.settle_max_steps; step++) {
    if (stop && *stop)
      return sf_error_set(err, SF_ERR_INTERRUPTED,
                          "interrupted during the deposition (step %d); "
                          "nothing to resume: the next run deposits again",
                          step);
    sf_status ss = sf_dem_step(w, &st, err);
    if (ss != SF_OK) return ss;
    unconverged += !st.nlgs.converged;
    energy = sf_dem_kinetic_energy(w) / b.n / e_ref;
    if (step >= min_steps && energy < s->p.settle_energy) {
      step++;
      info->settled = true;
      break;
    }
    if (step % 2000 == 0)
      sf_log_debug(log, "deposition: step %d, KE per disk %.3g m g d, %d NLGS iterations", step,
                   energy, st.nlgs.iterations);
  }
  sf_dem_set_numerics(w, s->p.theta, s->p.nlgs_tolerance, s->p.nlgs_max_iterations);
  if (unconverged)
    sf_log_warn(log, "deposition: %d of %d steps hit the NLGS cap", unconverged, step);
  info->steps = step;
  info->energy = energy;
  if (!info->settled)
    sf_log_warn(log,
                "deposition: KE per disk still %.3g m g d after %d steps (threshold %.3g): "
                "going on with this packing",
                energy, step, s->p.settle_energy);
  info->phi_b = sf_silo_phi_b(s, &info->column_height);
  sf_log_info(log,
              "deposition: %d disks settled in %d steps (KE per disk %.3g m g d), phi_b = %.4f, "
              "column top %.4g m",
              b.n, step, energy, info->phi_b, info->column_height);
  if (cache_dir) {
    sf_error e2;
    if (write_packing(s, path, info, &e2) != SF_OK)
      sf_log_warn(log, "could not cache the packing: %s", e2.message);
    else
      sf_log_info(log, "packing cached in %s", path);
  }
  return SF_OK;
}

double sf_silo_mass_inside(sf_silo *s, int *count, double phi_b, double *column_height) {
  sf_dem_bodies b = sf_dem_get_bodies(s->world);
  double m = 0.0, area = 0.0;
  int c = 0;
  for (int k = 0; k < b.n; k++)
    if (b.x[k] < s->geo.x_out) {
      m += b.m[k];
      area += sf_pi * b.r[k] * b.r[k];
      c++;
    }
  if (count) *count = c;
  if (column_height) *column_height = phi_b > 0.0 ? area / (phi_b * s->p.geometry.L) : NAN;
  return m;
}

/* Re-insertion (rule in docs/discrete.md, "Re-insertion").
 *
 * The disks that carry a re-inserted disk are those of the *column*: the disks connected
 * to the walls (floor included) through contacts with a positive normal impulse in the step
 * just taken. A disk re-inserted earlier and still falling has no such contact, and must
 * not be stacked on: at a high re-insertion rate every new disk would otherwise be put
 * above the previous one, still in the air, and the rain of re-inserted disks would climb
 * (by ~0.8 d per placement in a 5100-disk, D = 10 d silo) until it reached the top of the
 * walls. */
static int find_root(int *root, int k) {
  while (root[k] != k) {
    root[k] = root[root[k]];
    k = root[k];
  }
  return k;
}

/* Union of the sets of a and b; the walls (id n) stay a root. */
static void join(int *root, int n, int a, int b) {
  a = find_root(root, a);
  b = find_root(root, b);
  if (a == b) return;
  if (b == n || (a != n && a > b))
    root[a] = b;
  else
    root[b] = a;
}

/* s->root[k] == n (the number of disks) exactly for the disks of the column. */
static void mark_column(sf_silo *s) {
  sf_dem_bodies b = sf_dem_get_bodies(s->world);
  sf_dem_contacts c = sf_dem_get_contacts(s->world);
  for (int k = 0; k <= b.n; k++) s->root[k] = k;
  for (int q = 0; q < c.n; q++) {
    if (!(c.rn[q] > 0.0)) continue;
    join(s->root, b.n, c.body_i[q], c.body_j[q] >= 0 ? c.body_j[q] : b.n);
  }
  for (int k = 0; k < b.n; k++) s->root[k] = find_root(s->root, k);
}

/* Height at which disk k (radius r), lowered from above at x, first touches a disk of the
 * column (only_column) or any disk; r on an empty floor. */
static double landing_height(sf_silo *s, int k, double x, double r, bool only_column) {
  sf_dem_bodies b = sf_dem_get_bodies(s->world);
  double y = r;
  for (int q = 0; q < b.n; q++) {
    if (q == k) continue;
    double dx = fabs(b.x[q] - x), rr = r + b.r[q];
    if (dx >= rr) continue;
    if (only_column && s->root[q] != b.n) continue;
    double top = b.y[q] + sqrt(rr * rr - dx * dx);
    if (top > y) y = top;
  }
  return y;
}

/* Whether disk k at (x, y) stays at least `gap` away from every disk outside the column (those
 * of the column under it are below its landing height, the others do not reach x). */
static bool clear_of_loose_disks(sf_silo *s, int k, double x, double y, double r, double gap) {
  sf_dem_bodies b = sf_dem_get_bodies(s->world);
  for (int q = 0; q < b.n; q++) {
    if (q == k || s->root[q] == b.n) continue;
    double dx = b.x[q] - x, dy = b.y[q] - y, rr = r + b.r[q] + gap;
    if (dx * dx + dy * dy < rr * rr) return false;
  }
  return true;
}

enum { REINSERT_DRAWS = 64 };

static sf_status reinsert(sf_silo *s, int k, sf_error *err) {
  sf_dem_bodies b = sf_dem_get_bodies(s->world);
  const double r = b.r[k], clearance = 0.05 * s->p.d;
  double x = 0.0, y = INFINITY;
  /* on the column, at an x where no loose (falling) disk is in the way */
  for (int draw = 0; draw < REINSERT_DRAWS; draw++) {
    double xd = sf_rng_uniform_range(s->rng, r, s->p.geometry.L - r);
    double yd = landing_height(s, k, xd, r, true) + clearance;
    if (clear_of_loose_disks(s, k, xd, yd, r, clearance)) {
      x = xd;
      y = yd;
      break;
    }
    /* fall-back: the draw where the disk, lowered onto every disk, stops lowest */
    yd = landing_height(s, k, xd, r, false) + clearance;
    if (yd < y) {
      x = xd;
      y = yd;
    }
  }
  if (y > s->geo.wall_top - r)
    return sf_error_set(err, SF_ERR_NUMERIC,
                        "re-insertion of disk %d at height %.4g m is above the "
                        "walls (%.4g m): the column has dilated unexpectedly",
                        k, y, s->geo.wall_top);
  sf_dem_place_disk(s->world, k, x, y, 0.0, 0.0, 0.0);
  s->root[k] = k; /* at rest above the column, not part of it yet */
  return SF_OK;
}

/* The state before a step (disks, warm-start list; the RNG when a re-insertion draws), and its
 * restoration when the step fails. */
typedef struct silo_kept {
  int n, ncontacts;
  double t;
  int64_t step;
  bool rng;
} silo_kept;

static silo_kept keep_state(sf_silo *s) {
  sf_dem_state_view v = sf_dem_state(s->world);
  const size_t n = (size_t)v.n * sizeof(sf_real), nc = (size_t)v.ncontacts;
  memcpy(s->keep_x, v.x, n);
  memcpy(s->keep_y, v.y, n);
  memcpy(s->keep_vx, v.vx, n);
  memcpy(s->keep_vy, v.vy, n);
  memcpy(s->keep_w, v.w, n);
  memcpy(s->keep_i, v.body_i, nc * sizeof(int));
  memcpy(s->keep_j, v.body_j, nc * sizeof(int));
  memcpy(s->keep_rn, v.rn, nc * sizeof(sf_real));
  memcpy(s->keep_rt, v.rt, nc * sizeof(sf_real));
  silo_kept k = {v.n, v.ncontacts, v.t, v.step, false};
  return k;
}

static void restore_state(sf_silo *s, const silo_kept *k) {
  sf_dem_state_view v = sf_dem_state(s->world);
  const size_t n = (size_t)k->n * sizeof(sf_real), nc = (size_t)k->ncontacts;
  memcpy(v.x, s->keep_x, n);
  memcpy(v.y, s->keep_y, n);
  memcpy(v.vx, s->keep_vx, n);
  memcpy(v.vy, s->keep_vy, n);
  memcpy(v.w, s->keep_w, n);
  memcpy(v.body_i, s->keep_i, nc * sizeof(int));
  memcpy(v.body_j, s->keep_j, nc * sizeof(int));
  memcpy(v.rn, s->keep_rn, nc * sizeof(sf_real));
  memcpy(v.rt, s->keep_rt, nc * sizeof(sf_real));
  sf_error ignored; /* the sizes and contacts are those the world had before the step */
  sf_status st = sf_dem_restore(s->world, k->n, k->ncontacts, k->t, k->step, &ignored);
  SF_ASSERT(st == SF_OK);
  if (k->rng) {
    st = sf_rng_state_load(s->rng, s->keep_rng, sf_rng_state_size(s->rng), &ignored);
    SF_ASSERT(st == SF_OK);
  }
  (void)st;
}

static sf_status step_or_fail(sf_silo *s, sf_silo_step_info *info, silo_kept *kept, sf_error *err);

sf_status sf_silo_step(sf_silo *s, sf_silo_step_info *info, sf_error *err) {
  memset(info, 0, sizeof *info);
  silo_kept kept = keep_state(s);
  sf_status st = step_or_fail(s, info, &kept, err);
  if (st != SF_OK) {
    restore_state(s, &kept);
    memset(info, 0, sizeof *info);
  }
  return st;
}

static sf_status step_or_fail(sf_silo *s, sf_silo_step_info *info, silo_kept *kept, sf_error *err) {
  sf_dem_bodies b = sf_dem_get_bodies(s->world);
  memcpy(s->xprev, b.x, (size_t)b.n * sizeof(double));
  sf_status st = sf_dem_step(s->world, &info->dem, err);
  if (st != SF_OK) return st;
  const double xo = s->geo.x_out, xclear = s->p.geometry.L + s->geo.d_M;
  double total = 0.0;
  for (int k = 0; k < b.n; k++) {
    total += b.m[k];
    if (s->xprev[k] < xo && b.x[k] >= xo) {
      info->mass_crossed += b.m[k];
      info->disks_crossed++;
    } else if (s->xprev[k] >= xo && b.x[k] < xo) {
      info->mass_crossed -= b.m[k];
      info->disks_crossed--;
    }
  }
  bool marked = false;
  for (int k = 0; k < b.n; k++) {
    if (b.x[k] > xclear && b.y[k] < 0.0) {
      if (!marked) {
        mark_column(s);
        sf_rng_state_save(s->rng, s->keep_rng);
        kept->rng = true;
      }
      marked = true;
      st = reinsert(s, k, err);
      if (st != SF_OK) return st;
      info->reinserted++;
    }
  }
  if (b.n != s->p.particles || !(fabs(total - s->total_mass) <= 1e-12 * s->total_mass))
    return sf_error_set(err, SF_ERR_NUMERIC,
                        "disk count %d (expected %d) or total mass %.17g kg/m "
                        "(expected %.17g) changed at t = %.6g s: a disk was lost",
                        b.n, s->p.particles, total, s->total_mass, sf_dem_time(s->world));
  /* the check the next step would begin with: a state this step damaged fails this step */
  if ((st = sf_dem_check_state(s->world, err)) != SF_OK) return st;
  s->counters.mass_out += info->mass_crossed;
  s->counters.disks_out += info->disks_crossed;
  s->counters.reinserted += info->reinserted;
  return SF_OK;
}

void sf_silo_outlet_sample(sf_silo *s, int nbins, double *out) {
  sf_dem_bodies b = sf_dem_get_bodies(s->world);
  const double xo = s->geo.x_out, ya = s->p.geometry.orifice.y0, D = s->p.geometry.orifice.D,
               h = D / nbins;
  memset(out, 0, 4 * (size_t)nbins * sizeof(double));
  for (int k = 0; k < b.n; k++) {
    double dx = b.x[k] - xo;
    if (fabs(dx) >= b.r[k]) continue;
    double c = sqrt(b.r[k] * b.r[k] - dx * dx);
    double lo = b.y[k] - c, hi = b.y[k] + c;
    if (hi <= ya || lo >= ya + D) continue;
    int i0 = (int)floor((lo - ya) / h), i1 = (int)floor((hi - ya) / h);
    i0 = i0 < 0 ? 0 : i0;
    i1 = i1 >= nbins ? nbins - 1 : i1;
    double sp = sqrt(b.vx[k] * b.vx[k] + b.vy[k] * b.vy[k]);
    for (int i = i0; i <= i1; i++) {
      double a = fmax(lo, ya + i * h), e = fmin(hi, ya + (i + 1) * h);
      if (e <= a) continue;
      double cov = (e - a) / h;
      out[4 * i] += cov;
      out[4 * i + 1] += cov * b.vx[k];
      out[4 * i + 2] += cov * b.vy[k];
      out[4 * i + 3] += cov * sp;
    }
  }
}
