/* sphere_silo.c — the silo of spheres: walls and door, deposition on a loose lattice, the
 * opening, the outlet count and re-insertion on top of the column (include/siloflow/
 * sphere_silo.h, docs/discrete-3d.md "The silo"). The thin rectangular silo is here; the
 * cylinder's walls, lattice, outlet and re-insertion draw are in sphere_silo_cylinder.c. */
#include "siloflow/sphere_silo.h"

#include <math.h>
#include <stdlib.h>

#include "sphere_silo_cylinder.h"

#define SILO_WALLS 5            /* thin silo: floor, left, right, front, back */
#define LATTICE_PITCH 1.1       /* of d_M */
#define LATTICE_JITTER 0.05     /* of d, each way, in x and z */
#define REINSERT_CLEARANCE 0.05 /* of d */

static const double sf_pi = 3.14159265358979323846;

struct sf_sphere_silo {
  sf_sphere_silo_params p;
  sf_spheres *world;
  sf_rng *rng;
  double rho, d_M, x_out;
  int nx, nz;    /* thin silo: lattice columns along x and z */
  int per_layer; /* lattice sites per layer */
  int door;      /* index of the door wall (after the silo's walls) */
  bool cylinder; /* SF_SILO_CYL: the sites, outlet and re-insertion of cyl */
  sf_silo_cylinder cyl;
  bool open;
  sf_sphere_silo_counters counters;
  sf_sphere_silo_exit *exits; /* the last step's spheres out, room for all */
};

sf_sphere_silo_params sf_sphere_silo_default_params(void) {
  sf_sphere_silo_params p = {
      .geometry = {.shape = SF_SILO_RECT,
                   .dimension = SF_DIM_3D,
                   .L = 0.040,
                   .W = 3.5e-3,
                   .H = 0.060,
                   .g = 9.81,
                   .orifice = {SF_WALL_RIGHT, 5e-3, 6e-3}},
      .d = 1.129e-3,
      .dispersion = 0.2,
      .rho_p = 2500.0,
      .friction_particle = 0.4,
      .friction_wall = 0.5,
      .dt = 2e-4,
      .theta = 1.0,
      .tolerance = 1e-3,
      .max_iterations = 200,
      .threads = 1,
      .parallel_min_contacts = 4000,
      .particles = 600,
      .seed = 1,
      .settle_energy = 1e-4,
      .settle_max_steps = 20000,
  };
  return p;
}

sf_sphere_silo_params sf_sphere_silo_cylinder_default_params(void) {
  sf_sphere_silo_params p = sf_sphere_silo_default_params();
  p.geometry.shape = SF_SILO_CYL;
  p.geometry.L = 0.020;
  p.geometry.W = 8e-3;
  p.geometry.H = 0.040;
  p.geometry.orifice.y0 = 3e-3;
  p.geometry.orifice.D = 6e-3;
  return p;
}

static double lattice_pitch(const sf_sphere_silo *s) {
  return LATTICE_PITCH * s->d_M;
}

/* Height of the centres of lattice layer `layer`. */
static double lattice_y(const sf_sphere_silo *s, int layer) {
  return (layer + 0.6) * lattice_pitch(s);
}

sf_status sf_sphere_silo_create(const sf_sphere_silo_params *p, sf_sphere_silo **out,
                                sf_error *err) {
  *out = NULL;
  const sf_geometry *g = &p->geometry;
  if (!(p->d > 0.0) || !(p->dispersion >= 0.0 && p->dispersion <= 1.0))
    return sf_error_set(err, SF_ERR_INPUT,
                        "sphere silo: d = %g m must be > 0 and dispersion = %g in [0, 1]", p->d,
                        p->dispersion);
  if (p->particles < 0 || !(p->settle_energy > 0.0) || p->settle_max_steps < 1 ||
      p->parallel_min_contacts < 0)
    return sf_error_set(err, SF_ERR_INPUT,
                        "sphere silo: particles = %d must be >= 0, settle_energy = %g > 0, "
                        "settle_max_steps = %d >= 1 and parallel_min_contacts = %d >= 0",
                        p->particles, p->settle_energy, p->settle_max_steps,
                        p->parallel_min_contacts);
  sf_sphere_silo *s = calloc(1, sizeof *s);
  if (!s) return sf_error_set(err, SF_ERR_NOMEM, "sphere silo: out of memory");
  s->p = *p;
  s->d_M = p->d * (1.0 + 0.5 * p->dispersion);
  s->rho = 0.5 * s->d_M;
  s->x_out = g->L + 2.0 * s->rho;
  sf_shape3 walls[SILO_WALLS + 1];
  sf_status st;
  s->cylinder = g->shape == SF_SILO_CYL;
  if (s->cylinder) {
    st = sf_silo_cylinder_init(g, s->rho, lattice_pitch(s), LATTICE_JITTER * p->d, &s->cyl, walls,
                               err);
    s->door = SF_SILO_CYLINDER_WALLS;
    s->per_layer = s->cyl.sites;
  } else {
    st = sf_shape3_thin_silo(g, s->rho, walls, SILO_WALLS, err);
    s->door = SILO_WALLS;
    s->nx = (int)floor(g->L / lattice_pitch(s));
    s->nz = (int)floor(g->W / lattice_pitch(s));
    s->per_layer = s->nx * s->nz;
  }
  if (st != SF_OK) {
    free(s);
    return st;
  }
  const int per_layer = s->per_layer;
  const int layers = per_layer > 0 ? (p->particles + per_layer - 1) / per_layer : 0;
  if (per_layer < 1 || (layers > 0 && lattice_y(s, layers - 1) + s->rho > g->H)) {
    const double d_M = s->d_M;
    sf_silo_cylinder_free(&s->cyl);
    free(s);
    return sf_error_set(err, SF_ERR_INPUT,
                        "sphere silo: %d spheres of d_M = %g m do not fit on the deposition "
                        "lattice (pitch %g d_M, %d per layer) of L = %g m, W = %g m below H = "
                        "%g m",
                        p->particles, d_M, LATTICE_PITCH, per_layer, g->L, g->W, g->H);
  }
  const double X[3] = {-1, 0, 0}, Z[3] = {0, 0, 1}, oL[3] = {g->L, 0, 0};
  const double t = 2.0 * s->rho, y0 = g->orifice.y0 - s->rho, y1 = y0 + g->orifice.D + t;
  if (!s->cylinder && g->orifice.D > 0.0 &&
      (st = sf_shape3_plate(oL, X, Z, -t, g->W + t, y0, y1, s->rho, &walls[s->door], err)) !=
          SF_OK) {
    free(s);
    return st;
  }
  sf_spheres_params wp = sf_spheres_default_params();
  wp.dt = p->dt;
  wp.theta = p->theta;
  wp.g[0] = 0.0;
  wp.g[1] = -g->g;
  wp.g[2] = 0.0;
  wp.rho = p->rho_p;
  wp.friction = p->friction_particle;
  wp.tolerance = p->tolerance;
  wp.max_iterations = p->max_iterations;
  wp.threads = p->threads > 0 ? p->threads : 1;
  wp.parallel_min_contacts = p->parallel_min_contacts;
  wp.max_radius = s->rho;
  wp.capacity = p->particles > 0 ? p->particles : 1;
  wp.wall_capacity = SILO_WALLS + 1;
  wp.lo[0] = -2.0 * t;
  wp.lo[1] = -2.0 * t;
  wp.lo[2] = -2.0 * t;
  wp.hi[0] = s->x_out + 2.0 * t;
  wp.hi[1] = g->H + 2.0 * t;
  wp.hi[2] = (s->cylinder ? g->L : g->W) + 2.0 * t;
  if ((st = sf_spheres_create(&wp, &s->world, err)) != SF_OK) {
    sf_silo_cylinder_free(&s->cyl);
    free(s);
    return st;
  }
  for (int k = 0; k < s->door; k++) sf_spheres_add_wall(s->world, &walls[k], p->friction_wall);
  if (g->orifice.D > 0.0) sf_spheres_add_wall(s->world, &walls[s->door], p->friction_wall);
  s->rng = sf_rng_create(p->seed);
  s->exits = malloc(((size_t)p->particles + 1) * sizeof *s->exits);
  if (!s->rng || !s->exits) {
    sf_sphere_silo_destroy(&s);
    return sf_error_set(err, SF_ERR_NOMEM, "sphere silo: out of memory");
  }
  *out = s;
  return SF_OK;
}

void sf_sphere_silo_destroy(sf_sphere_silo **silo) {
  if (!*silo) return;
  sf_spheres_destroy(&(*silo)->world);
  sf_rng_destroy(&(*silo)->rng);
  sf_silo_cylinder_free(&(*silo)->cyl);
  free((*silo)->exits);
  free(*silo);
  *silo = NULL;
}

sf_spheres *sf_sphere_silo_world(sf_sphere_silo *silo) {
  return silo->world;
}
const sf_sphere_silo_params *sf_sphere_silo_get_params(const sf_sphere_silo *silo) {
  return &silo->p;
}
double sf_sphere_silo_rho(const sf_sphere_silo *silo) {
  return silo->rho;
}
double sf_sphere_silo_x_out(const sf_sphere_silo *silo) {
  return silo->x_out;
}

/* The mass of a sphere of diameter d times g d: the energy scale of the settling test. */
static double energy_scale(const sf_sphere_silo *s) {
  const double d = s->p.d;
  return s->p.rho_p * sf_pi / 6.0 * d * d * d * s->p.geometry.g * d;
}

static double column_top(sf_sphere_silo *s) {
  sf_spheres_bodies b = sf_spheres_get_bodies(s->world);
  double top = 0.0;
  for (int k = 0; k < b.n; k++) top = fmax(top, b.x[3 * k + 1] + b.r[k]);
  return top;
}

sf_status sf_sphere_silo_deposit(sf_sphere_silo *s, sf_sphere_deposit_info *info, sf_error *err) {
  return sf_sphere_silo_deposit_until(s, NULL, info, err);
}

sf_status sf_sphere_silo_deposit_until(sf_sphere_silo *s, volatile sig_atomic_t *stop,
                                       sf_sphere_deposit_info *info, sf_error *err) {
  sf_spheres_bodies b = sf_spheres_get_bodies(s->world);
  if (b.n != 0)
    return sf_error_set(err, SF_ERR_INPUT, "sphere silo: deposition into a silo with %d spheres",
                        b.n);
  const double L = s->p.geometry.L, W = s->p.geometry.W, j = LATTICE_JITTER * s->p.d;
  const int per_layer = s->per_layer;
  for (int k = 0; k < s->p.particles; k++) {
    const int layer = k / per_layer, c = k % per_layer;
    const double xs = s->cylinder ? s->cyl.site[2 * c] : (c % s->nx + 0.5) * L / s->nx;
    const double zs = s->cylinder ? s->cyl.site[2 * c + 1] : (c / s->nx + 0.5) * W / s->nz;
    const double x[3] = {xs + sf_rng_uniform_range(s->rng, -j, j), lattice_y(s, layer),
                         zs + sf_rng_uniform_range(s->rng, -j, j)};
    sf_status st = sf_spheres_add(
        s->world, x, sf_spheres_draw_radius(s->rng, s->p.d, s->p.dispersion), NULL, err);
    if (st != SF_OK) return st;
  }
  const double top = column_top(s);
  const int min_steps = (int)ceil(sqrt(2.0 * top / s->p.geometry.g) / s->p.dt);
  const double scale = energy_scale(s) * (s->p.particles > 0 ? s->p.particles : 1);
  sf_sphere_deposit_info di = {0};
  for (;;) {
    di.energy = sf_spheres_kinetic_energy(s->world) / scale;
    di.settled = di.steps >= min_steps && di.energy < s->p.settle_energy;
    if (di.settled || di.steps >= s->p.settle_max_steps) break;
    if (stop && *stop)
      return sf_error_set(err, SF_ERR_INTERRUPTED,
                          "interrupted during the deposition (step %d); nothing to resume: the "
                          "next run deposits again",
                          di.steps);
    sf_spheres_step_stats st;
    sf_status rc = sf_spheres_step(s->world, &st, err);
    if (rc != SF_OK) return rc;
    di.steps++;
  }
  di.column_height = column_top(s);
  if (info) *info = di;
  return SF_OK;
}

void sf_sphere_silo_open(sf_sphere_silo *silo) {
  if (silo->open) return;
  if (silo->p.geometry.orifice.D > 0.0) sf_spheres_wall_set_active(silo->world, silo->door, false);
  silo->open = true;
  silo->counters.t_open = sf_spheres_time(silo->world);
  silo->counters.t_last_out = silo->counters.t_open;
}

bool sf_sphere_silo_is_open(const sf_sphere_silo *silo) {
  return silo->open;
}

/* Whether the centre x has left the silo: beyond the outlet plane (thin) or radius. */
static bool is_out(const sf_sphere_silo *s, const double x[3]) {
  return s->cylinder ? sf_silo_cylinder_is_out(&s->cyl, x) : x[0] > s->x_out;
}

/* Puts sphere k back on top of the column (top of sphere_silo.h); returns its largest
 * overlap with any other sphere (<= 0 when none), or NAN when it does not fit below H. */
static double reinsert(sf_sphere_silo *s, sf_spheres_bodies *b, int k) {
  const double L = s->p.geometry.L, W = s->p.geometry.W, r = b->r[k];
  double x, z;
  if (s->cylinder) {
    sf_silo_cylinder_draw_xz(&s->cyl, r, s->rng, &x, &z);
  } else {
    x = sf_rng_uniform_range(s->rng, r, L - r);
    z = sf_rng_uniform_range(s->rng, r, W - r);
  }
  double y = r;
  for (int q = 0; q < b->n; q++) {
    if (q == k || is_out(s, b->x + 3 * q)) continue; /* itself, or leaving too */
    const double dx = x - b->x[3 * q], dz = z - b->x[3 * q + 2], R = r + b->r[q];
    const double h2 = dx * dx + dz * dz;
    if (h2 < R * R) y = fmax(y, b->x[3 * q + 1] + sqrt(R * R - h2));
  }
  y += REINSERT_CLEARANCE * s->p.d;
  if (y + r > s->p.geometry.H) return NAN;
  b->x[3 * k] = x;
  b->x[3 * k + 1] = y;
  b->x[3 * k + 2] = z;
  for (int a = 0; a < 3; a++) b->v[3 * k + a] = b->w[3 * k + a] = 0.0;
  double overlap = -INFINITY;
  for (int q = 0; q < b->n; q++) {
    if (q == k) continue;
    const double dx = x - b->x[3 * q], dy = y - b->x[3 * q + 1], dz = z - b->x[3 * q + 2];
    overlap = fmax(overlap, r + b->r[q] - sqrt(dx * dx + dy * dy + dz * dz));
  }
  return overlap;
}

sf_status sf_sphere_silo_step(sf_sphere_silo *s, sf_sphere_silo_step_info *info, sf_error *err) {
  sf_sphere_silo_step_info si = {.max_overlap = -INFINITY};
  sf_status st = sf_spheres_step(s->world, &si.world, err);
  if (st != SF_OK) return st;
  sf_spheres_bodies b = sf_spheres_get_bodies(s->world);
  for (int k = 0; k < b.n; k++) {
    if (!is_out(s, b.x + 3 * k)) continue;
    sf_sphere_silo_exit *e = &s->exits[si.spheres_out];
    e->index = k;
    e->m = b.m[k];
    for (int a = 0; a < 3; a++) {
      e->x[a] = b.x[3 * k + a];
      e->v[a] = b.v[3 * k + a];
    }
    si.spheres_out++;
    si.mass_out += b.m[k];
    const double overlap = reinsert(s, &b, k);
    if (isnan(overlap))
      return sf_error_set(err, SF_ERR_NUMERIC,
                          "sphere silo: no room to re-insert sphere %d below the walls' top "
                          "H = %g m at t = %g s",
                          k, s->p.geometry.H, sf_spheres_time(s->world));
    si.max_overlap = fmax(si.max_overlap, overlap);
  }
  s->counters.spheres_out += si.spheres_out;
  s->counters.reinserted += si.spheres_out;
  s->counters.mass_out += si.mass_out;
  if (si.spheres_out > 0) s->counters.t_last_out = sf_spheres_time(s->world);
  si.exits = s->exits;
  if (info) *info = si;
  return SF_OK;
}

const sf_sphere_silo_counters *sf_sphere_silo_get_counters(const sf_sphere_silo *silo) {
  return &silo->counters;
}

void sf_sphere_silo_set_counters(sf_sphere_silo *silo, const sf_sphere_silo_counters *counters,
                                 bool open) {
  if (open) sf_sphere_silo_open(silo);
  silo->counters = *counters;
}

sf_rng *sf_sphere_silo_rng(sf_sphere_silo *silo) {
  return silo->rng;
}

bool sf_sphere_silo_clogged(const sf_sphere_silo *silo, double window) {
  return silo->open && sf_spheres_time(silo->world) - silo->counters.t_last_out > window;
}

double sf_sphere_silo_flow_rate(double mass1, double t1, double mass2, double t2) {
  return t2 > t1 ? (mass2 - mass1) / (t2 - t1) : NAN;
}

double sf_sphere_silo_total_mass(sf_sphere_silo *silo) {
  sf_spheres_bodies b = sf_spheres_get_bodies(silo->world);
  double m = 0.0;
  for (int k = 0; k < b.n; k++) m += b.m[k];
  return m;
}
