/* spheres.c — the sphere world: bodies (interleaved vectors), walls, the Moreau–Jean time step
 * (equations at the top of include/siloflow/spheres.h; detection in cell_list3d.c, the contact
 * problem and its solver in contact3d.h / sphere_contact.c, the Gauss–Seidel loop and the band
 * layout in gauss_seidel.c).
 *
 * Alert distance, contact filter and sweep layout are the disks' (dem.c, docs/discrete.md):
 * cells sized with max(alert_min, 2.2 dt (v_max + |g| dt)) (at most two largest diameters:
 * beyond, the run has blown up), contacts kept when they may close within the step,
 * g < alert_min + dt (1.5 max(0, -u_n) + 2 |g| dt); bands of contacts binned by the height of
 * their contact point in rows of the cell size, 8 bands, even bands then odd bands.
 *
 * Warm start: a new contact (i, j) takes the normal impulse of the old contact (i, j) and its
 * tangential impulse vector projected on the new tangent plane (t1, t2). Sphere pairs are
 * stored with i < j, so the orientation is the same at every step. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "discrete/gauss_seidel.h"
#include "discrete/sphere_world.h"
#include "siloflow/assert.h"
#include "siloflow/hash.h"

static const double sf_pi = 3.14159265358979323846;

enum { SPHERE_BANDS = 8 };

sf_spheres_params sf_spheres_default_params(void) {
  sf_spheres_params p = {.dt = 5e-4,
                         .theta = 0.5,
                         .g = {0.0, -9.81, 0.0},
                         .rho = 2500.0,
                         .inertia_factor = 0.4,
                         .friction = 0.4,
                         .restitution = 0.0,
                         .tolerance = 1e-4,
                         .max_iterations = 1000,
                         .residual_interval = 8,
                         .threads = 1,
                         .parallel_min_contacts = 4000,
                         .alert = 0.0,
                         .max_radius = 1e-3,
                         .lo = {-1.0, -1.0, -1.0},
                         .hi = {1.0, 1.0, 1.0},
                         .capacity = 1000,
                         .wall_capacity = 32,
                         .detect = SF_DETECT_CELLS};
  return p;
}

#define ALLOC(ptr, count)                                                   \
  do {                                                                      \
    (ptr) = sf_arena_alloc(w->arena, (size_t)(count) * sizeof *(ptr) + 64); \
    if (!(ptr)) goto nomem;                                                 \
  } while (0)

static bool alloc_raw(sf_spheres *w, sphere_raw *r, size_t nc) {
  r->i = sf_arena_alloc(w->arena, nc * sizeof(int));
  r->j = sf_arena_alloc(w->arena, nc * sizeof(int));
  r->n = sf_arena_alloc(w->arena, 3 * nc * sizeof(sf_real));
  r->gap = sf_arena_alloc(w->arena, nc * sizeof(sf_real));
  return r->i && r->j && r->n && r->gap;
}

sf_status sf_spheres_create(const sf_spheres_params *p, sf_spheres **out, sf_error *err) {
  *out = NULL;
  bool domain = true;
  for (int a = 0; a < 3; a++) domain = domain && p->hi[a] > p->lo[a];
  if (!(p->dt > 0.0) || !(p->theta >= 0.5 && p->theta <= 1.0) || !(p->rho > 0.0) ||
      !(p->inertia_factor > 0.0 && p->inertia_factor <= 1.0) || !(p->max_radius > 0.0) ||
      p->capacity < 1 || !domain || !(p->friction >= 0.0) ||
      !(p->restitution >= 0.0 && p->restitution <= 1.0) || !(p->tolerance > 0.0) ||
      p->max_iterations < 1 || p->residual_interval < 1 || p->wall_capacity < 1 || p->threads < 0)
    return sf_error_set(
        err, SF_ERR_INPUT,
        "sphere world: invalid parameters (dt > 0, theta in [0.5, 1], rho > 0, "
        "inertia factor in (0, 1], max_radius > 0, capacity >= 1, a non-empty "
        "domain, friction >= 0, restitution in [0, 1], tolerance > 0, "
        "max_iterations >= 1, residual_interval >= 1, wall_capacity >= 1, threads >= 0)");
  const double hmin = 2.0 * p->max_radius + (p->alert > 0.0 ? p->alert : 0.2 * p->max_radius);
  double cells = 1.0;
  for (int a = 0; a < 3; a++) cells *= floor((p->hi[a] - p->lo[a]) / hmin) + 1.0;
  if (cells > 5e7)
    return sf_error_set(err, SF_ERR_INPUT,
                        "sphere world: the domain holds %.3g cells of %.3g m (at most 5e7); "
                        "shrink the domain or enlarge the spheres",
                        cells, hmin);
  sf_spheres *w = calloc(1, sizeof *w);
  if (!w) return sf_error_set(err, SF_ERR_NOMEM, "sphere world: out of memory");
  w->p = *p;
  w->threads = p->threads > 1 ? p->threads : 1;
  w->alert_min = p->alert > 0.0 ? p->alert : 0.2 * p->max_radius;
  w->alert_cap = 4.0 * p->max_radius;
  if (w->alert_min > w->alert_cap) w->alert_min = w->alert_cap;
  w->g_norm = sqrt(p->g[0] * p->g[0] + p->g[1] * p->g[1] + p->g[2] * p->g[2]);
  w->g_dt2 = 2.0 * w->g_norm * p->dt;
  w->cap = p->capacity;
  w->cells_cap = (long)cells;
  /* A sphere of dispersion <= 0.2 has at most ~14 neighbours within the alert distance;
   * pairs counted once, plus walls: 10 per sphere is ample and checked at every step. */
  w->ccap = 10 * p->capacity + 64;
  const size_t nb = (size_t)w->cap, nc = (size_t)w->ccap;
  w->arena = sf_arena_create(nb * 36 * sizeof(sf_real) +
                             nc * (64 + 8 * (size_t)w->threads) * sizeof(sf_real) +
                             (size_t)cells * sizeof(int) + (1u << 20));
  if (!w->arena) goto nomem;
  ALLOC(w->x, 3 * nb);
  ALLOC(w->v, 3 * nb);
  ALLOC(w->w, 3 * nb);
  ALLOC(w->v0, 3 * nb);
  ALLOC(w->r, nb);
  ALLOC(w->m, nb);
  ALLOC(w->inv_m, nb);
  ALLOC(w->inv_I, nb);
  ALLOC(w->walls, p->wall_capacity);
  ALLOC(w->cell_start, (size_t)cells + 2);
  ALLOC(w->cell_of, nb);
  ALLOC(w->sorted, nb);
  if (!alloc_raw(w, &w->raw, nc)) goto nomem;
  ALLOC(w->tbuf, w->threads);
  ALLOC(w->tcount, w->threads);
  for (int t = 0; t < w->threads; t++)
    if (!alloc_raw(w, &w->tbuf[t], nc)) goto nomem;
  ALLOC(w->bin, nc);
  ALLOC(w->dest, nc);
  ALLOC(w->key, nc);
  ALLOC(w->ci, nc);
  ALLOC(w->cj, nc);
  ALLOC(w->frame, 9 * nc);
  ALLOC(w->gap, nc);
  ALLOC(w->bias, nc);
  ALLOC(w->cmu, nc);
  ALLOC(w->imp, 3 * nc);
  ALLOC(w->work, SF_CONTACT3_CONTACT_WORK * nc);
  ALLOC(w->body_work, SF_CONTACT3_BODY_WORK * nb);
  ALLOC(w->pi, nc);
  ALLOC(w->pj, nc);
  ALLOC(w->prn, nc);
  ALLOC(w->prt, 3 * nc);
  ALLOC(w->prev_start, nb + 1);
  ALLOC(w->prev_order, nc);
  /* rows of the band layout: at most one per smallest cell along y */
  ALLOC(w->bin_count, (size_t)(floor((p->hi[1] - p->lo[1]) / hmin) + 3));
  *out = w;
  return SF_OK;
nomem:
  sf_arena_destroy(&w->arena);
  free(w);
  return sf_error_set(err, SF_ERR_NOMEM, "sphere world: out of memory for %d spheres", p->capacity);
}
#undef ALLOC

void sf_spheres_destroy(sf_spheres **world) {
  if (!world || !*world) return;
  sf_arena_destroy(&(*world)->arena);
  free(*world);
  *world = NULL;
}

const sf_spheres_params *sf_spheres_get_params(const sf_spheres *w) {
  return &w->p;
}

static void set_mass(sf_spheres *w, int k) {
  const double r = w->r[k];
  const double m = w->p.rho * 4.0 / 3.0 * sf_pi * r * r * r;
  w->m[k] = m;
  w->inv_m[k] = 1.0 / m;
  w->inv_I[k] = 1.0 / (w->p.inertia_factor * m * r * r);
}

static bool inside(const sf_spheres *w, const sf_real *x) {
  for (int a = 0; a < 3; a++)
    if (!(x[a] >= w->p.lo[a] && x[a] <= w->p.hi[a])) return false;
  return true;
}

sf_status sf_spheres_add(sf_spheres *w, const double x[3], double r, int *index, sf_error *err) {
  if (w->n >= w->cap)
    return sf_error_set(err, SF_ERR_INPUT, "sphere world: capacity of %d spheres reached", w->cap);
  if (!(r > 0.0 && r <= w->p.max_radius * (1.0 + 1e-12)))
    return sf_error_set(err, SF_ERR_INPUT,
                        "sphere world: radius %g m not in (0, max_radius = %g m]", r,
                        w->p.max_radius);
  const sf_real xr[3] = {x[0], x[1], x[2]};
  if (!inside(w, xr))
    return sf_error_set(err, SF_ERR_INPUT,
                        "sphere world: sphere at (%g, %g, %g) m outside the domain", x[0], x[1],
                        x[2]);
  const int k = w->n++;
  for (int a = 0; a < 3; a++) {
    w->x[3 * k + a] = x[a];
    w->v[3 * k + a] = 0.0;
    w->w[3 * k + a] = 0.0;
  }
  w->r[k] = r;
  set_mass(w, k);
  if (index) *index = k;
  return SF_OK;
}

int sf_spheres_add_wall(sf_spheres *w, const sf_shape3 *shape, double mu) {
  if (w->nwalls >= w->p.wall_capacity || !(mu >= 0.0)) return -1;
  sphere_wall *s = &w->walls[w->nwalls];
  memset(s, 0, sizeof *s);
  s->shape = *shape;
  sf_shape3_bounds(shape, s->lo, s->hi);
  s->mu = mu;
  s->active = true;
  return w->nwalls++;
}

void sf_spheres_wall_set_active(sf_spheres *w, int wall, bool active) {
  SF_ASSERT(wall >= 0 && wall < w->nwalls);
  w->walls[wall].active = active;
}

void sf_spheres_set_numerics(sf_spheres *w, double theta, double tolerance, int max_iterations) {
  SF_ASSERT(theta >= 0.5 && theta <= 1.0 && tolerance > 0.0 && max_iterations >= 1);
  w->p.theta = theta;
  w->p.tolerance = tolerance;
  w->p.max_iterations = max_iterations;
}

void sf_spheres_set_threads(sf_spheres *w, int threads) {
  const int created = w->p.threads > 1 ? w->p.threads : 1;
  SF_ASSERT(threads >= 1 && threads <= created);
  w->threads = threads;
}

/* The state check that begins a step; *alert: the step's alert distance. */
static sf_status check_state(const sf_spheres *w, double *alert_out, sf_error *err) {
  double v2max = 0.0;
  for (int k = 0; k < w->n; k++) {
    const sf_real *x = w->x + 3 * k, *v = w->v + 3 * k, *s = w->w + 3 * k;
    const double v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    if (!inside(w, x) || !isfinite(v2) || !isfinite(s[0] + s[1] + s[2]))
      return sf_error_set(err, SF_ERR_NUMERIC,
                          "sphere %d at (%g, %g, %g) m with velocity (%g, %g, %g) m/s has left "
                          "the domain [%g, %g] x [%g, %g] x [%g, %g] m or is not finite, at "
                          "t = %.6g s (step %lld)",
                          k, x[0], x[1], x[2], v[0], v[1], v[2], w->p.lo[0], w->p.hi[0], w->p.lo[1],
                          w->p.hi[1], w->p.lo[2], w->p.hi[2], w->t, (long long)w->step);
    if (v2 > v2max) v2max = v2;
  }
  const double dt = w->p.dt;
  double alert = 2.2 * dt * (sqrt(v2max) + w->g_norm * dt);
  if (alert < w->alert_min) alert = w->alert_min;
  if (alert > w->alert_cap)
    return sf_error_set(err, SF_ERR_NUMERIC,
                        "a sphere moves at %.3g m/s, about a diameter per step (dt = %g s), at "
                        "t = %.6g s: the run has blown up or dt is too large",
                        sqrt(v2max), dt, w->t);
  *alert_out = alert;
  return SF_OK;
}

/* Indexes the warm-start list by first body (CSR in prev_start / prev_order). */
static void index_previous(sf_spheres *w) {
  memset(w->prev_start, 0, ((size_t)w->n + 1) * sizeof(int));
  for (int k = 0; k < w->nprev; k++) w->prev_start[w->pi[k] + 1]++;
  for (int i = 0; i < w->n; i++) w->prev_start[i + 1] += w->prev_start[i];
  int *cursor = w->cell_of; /* scratch: detection is done with it */
  memcpy(cursor, w->prev_start, (size_t)w->n * sizeof(int));
  for (int k = 0; k < w->nprev; k++) w->prev_order[cursor[w->pi[k]]++] = k;
}

static void warm_start(const sf_spheres *w, int i, int j, const sf_real *F, sf_real *imp) {
  imp[0] = imp[1] = imp[2] = 0.0;
  for (int s = w->prev_start[i]; s < w->prev_start[i + 1]; s++) {
    const int o = w->prev_order[s];
    if (w->pj[o] != j) continue;
    const sf_real *T = w->prt + 3 * o;
    imp[0] = w->prn[o];
    imp[1] = T[0] * F[3] + T[1] * F[4] + T[2] * F[5];
    imp[2] = T[0] * F[6] + T[1] * F[7] + T[2] * F[8];
    return;
  }
}

sf_status sf_spheres_step(sf_spheres *w, sf_spheres_step_stats *stats, sf_error *err) {
  const sf_spheres_params *p = &w->p;
  const int n = w->n;
  const double dt = p->dt, theta = p->theta;
  memset(stats, 0, sizeof *stats);
  /* 1. state checks and the alert distance */
  double alert = 0.0;
  sf_status cs = check_state(w, &alert, err);
  if (cs != SF_OK) return cs;
  stats->alert = alert;

  /* 2. detection */
  const int nraw = sf_spheres_detect(w, p->detect, alert, true, true);
  if (nraw < 0)
    return sf_error_set(err, SF_ERR_NUMERIC,
                        "more than %d contacts among %d spheres at t = %.6g s: spheres overlap "
                        "massively (the run has blown up)",
                        w->ccap, n, w->t);

  /* 3. band layout by the height of the contact point */
  const double h = 2.0 * p->max_radius + alert;
  for (int q = 0; q < nraw; q++) {
    const int i = w->raw.i[q], j = w->raw.j[q];
    const double lever = j >= 0 ? w->r[i] + 0.5 * w->raw.gap[q] : w->r[i];
    w->key[q] = w->x[3 * i + 1] - lever * w->raw.n[3 * q + 1];
  }
  const int nbins = (int)floor((p->hi[1] - p->lo[1]) / h) + 1;
  w->ngroups =
      sf_gs_layout_bands(nraw, w->key, p->hi[1], h, nbins, SPHERE_BANDS, w->bin, w->bin_count,
                         w->dest, w->phase_start, &w->nphases, w->group_start);

  /* 4. contacts in sweep order: frame, bias, friction, warm start */
  index_previous(w);
  const double inv_theta_dt = 1.0 / (theta * dt);
  for (int q = 0; q < nraw; q++) {
    const int k = w->dest[q];
    const int i = w->raw.i[q], j = w->raw.j[q];
    sf_real *F = w->frame + 9 * k;
    for (int a = 0; a < 3; a++) F[a] = w->raw.n[3 * q + a];
    sf_contact3_tangents(F, F + 3, F + 6);
    w->ci[k] = i;
    w->cj[k] = j;
    w->gap[k] = w->raw.gap[q];
    w->cmu[k] = j >= 0 ? p->friction : w->walls[-1 - j].mu;
    double un = 0.0;
    for (int a = 0; a < 3; a++) un += (w->v[3 * i + a] - (j >= 0 ? w->v[3 * j + a] : 0.0)) * F[a];
    const double gstar = w->gap[k] + (1.0 - theta) * dt * un;
    w->bias[k] = gstar > 0.0 ? gstar * inv_theta_dt : p->restitution * (un < 0.0 ? un : 0.0);
    warm_start(w, i, j, F, w->imp + 3 * k);
  }
  w->nc = nraw;

  /* 5. free velocities and the velocity scale */
  double v2max = 0.0;
  for (int k = 0; k < n; k++) {
    sf_real *v = w->v + 3 * k;
    for (int a = 0; a < 3; a++) {
      w->v0[3 * k + a] = v[a];
      v[a] += dt * p->g[a];
    }
    const double s = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    v2max = s > v2max ? s : v2max;
  }
  double V = w->g_norm * dt;
  if (sqrt(v2max) > V) V = sqrt(v2max);

  /* 6. the contact problem */
  sf_contact3_problem cp = {.nbodies = n,
                            .v = w->v,
                            .w = w->w,
                            .inv_m = w->inv_m,
                            .inv_I = w->inv_I,
                            .r = w->r,
                            .ncontacts = nraw,
                            .nphases = w->nphases,
                            .ngroups = w->ngroups,
                            .phase_start = w->phase_start,
                            .group_start = w->group_start,
                            .body_i = w->ci,
                            .body_j = w->cj,
                            .frame = w->frame,
                            .bias = w->bias,
                            .mu = w->cmu,
                            .imp = w->imp,
                            .work = w->work,
                            .body_work = w->body_work,
                            .partial = w->partial,
                            .velocity_scale = V};
  sf_contact3_options opt = sf_contact3_default_options();
  opt.tolerance = p->tolerance;
  opt.max_iterations = p->max_iterations;
  opt.residual_interval = p->residual_interval;
  opt.threads = w->threads;
  opt.parallel_min_contacts = p->parallel_min_contacts;
  sf_contact3_solve(&cp, &opt, &stats->solve);
  if (!stats->solve.converged) w->capped++;

  /* 7. positions */
  const double a0 = dt * (1.0 - theta), b0 = dt * theta;
  for (int k = 0; k < 3 * n; k++) w->x[k] += a0 * w->v0[k] + b0 * w->v[k];

  /* 8. the impulses for the next warm start (tangential part as a vector) */
  int active = 0;
  for (int k = 0; k < nraw; k++) {
    const sf_real *F = w->frame + 9 * k, *r = w->imp + 3 * k;
    w->pi[k] = w->ci[k];
    w->pj[k] = w->cj[k];
    w->prn[k] = r[0];
    for (int a = 0; a < 3; a++) w->prt[3 * k + a] = r[1] * F[3 + a] + r[2] * F[6 + a];
    active += r[0] > 0.0;
  }
  w->nprev = nraw;
  w->t += dt;
  w->step++;
  stats->contacts = nraw;
  stats->active = active;
  stats->phases = w->nphases;
  stats->groups = w->ngroups;
  return SF_OK;
}

sf_spheres_bodies sf_spheres_get_bodies(sf_spheres *w) {
  sf_spheres_bodies b = {w->n, w->x, w->v, w->w, w->r, w->m};
  return b;
}

sf_spheres_contacts sf_spheres_get_contacts(const sf_spheres *w) {
  sf_spheres_contacts c = {w->nc, w->ci, w->cj, w->frame, w->gap, w->imp};
  return c;
}

double sf_spheres_time(const sf_spheres *w) {
  return w->t;
}

int64_t sf_spheres_step_count(const sf_spheres *w) {
  return w->step;
}

int64_t sf_spheres_capped_steps(const sf_spheres *w) {
  return w->capped;
}

static int compare_pairs(const void *a, const void *b) {
  const int *p = a, *q = b;
  if (p[0] != q[0]) return p[0] < q[0] ? -1 : 1;
  if (p[1] != q[1]) return p[1] < q[1] ? -1 : 1;
  return 0;
}

int sf_spheres_detect_pairs(sf_spheres *w, sf_detect_method method, double alert, int *pairs,
                            int max_pairs) {
  if (alert > w->alert_cap) alert = w->alert_cap;
  const int nc = sf_spheres_detect(w, method, alert, false, false);
  if (nc < 0 || nc > max_pairs) return -1;
  for (int k = 0; k < nc; k++) {
    pairs[2 * k] = w->raw.i[k];
    pairs[2 * k + 1] = w->raw.j[k];
  }
  qsort(pairs, (size_t)nc, 2 * sizeof(int), compare_pairs);
  return nc;
}

double sf_spheres_kinetic_energy(const sf_spheres *w) {
  double e = 0.0;
  for (int k = 0; k < w->n; k++) {
    const sf_real *v = w->v + 3 * k, *s = w->w + 3 * k;
    const double I = w->p.inertia_factor * w->m[k] * w->r[k] * w->r[k];
    e += 0.5 * w->m[k] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) +
         0.5 * I * (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
  }
  return e;
}

uint64_t sf_spheres_state_hash(const sf_spheres *w) {
  uint64_t h = SF_HASH_SEED;
  const size_t bytes = 3 * (size_t)w->n * sizeof(sf_real);
  h = sf_hash_bytes(h, w->x, bytes);
  h = sf_hash_bytes(h, w->v, bytes);
  h = sf_hash_bytes(h, w->w, bytes);
  return h;
}

double sf_spheres_draw_radius(sf_rng *rng, double d, double dispersion) {
  SF_ASSERT(d > 0.0 && dispersion >= 0.0 && dispersion < 2.0);
  return 0.5 * d * sf_rng_uniform_range(rng, 1.0 - 0.5 * dispersion, 1.0 + 0.5 * dispersion);
}

sf_spheres_state_view sf_spheres_state(sf_spheres *w) {
  sf_spheres_state_view v = {w->n,  w->x,   w->v,   w->w, w->r,    w->nprev, w->pi,
                             w->pj, w->prn, w->prt, w->t, w->step, w->capped};
  return v;
}

int sf_spheres_contact_capacity(const sf_spheres *w) {
  return w->ccap;
}

sf_status sf_spheres_restore(sf_spheres *w, int n, int ncontacts, double t, int64_t step,
                             int64_t capped, sf_error *err) {
  if (n < 0 || n > w->cap || ncontacts < 0 || ncontacts > w->ccap)
    return sf_error_set(err, SF_ERR_INPUT,
                        "restore: %d spheres / %d contacts exceed the capacity (%d / %d)", n,
                        ncontacts, w->cap, w->ccap);
  for (int k = 0; k < n; k++)
    if (!(w->r[k] > 0.0 && w->r[k] <= w->p.max_radius * (1.0 + 1e-12)))
      return sf_error_set(err, SF_ERR_INPUT,
                          "restore: sphere %d has radius %g m, not in (0, max_radius = %g m]", k,
                          w->r[k], w->p.max_radius);
  for (int k = 0; k < ncontacts; k++)
    if (w->pi[k] < 0 || w->pi[k] >= n || w->pj[k] >= n || w->pj[k] < -w->nwalls)
      return sf_error_set(err, SF_ERR_INPUT,
                          "restore: contact %d joins %d and %d (spheres 0 .. %d, walls -1 .. %d)",
                          k, w->pi[k], w->pj[k], n - 1, -w->nwalls);
  w->n = n;
  for (int k = 0; k < n; k++) set_mass(w, k);
  w->nprev = ncontacts;
  w->nc = 0;
  w->t = t;
  w->step = step;
  w->capped = capped;
  return SF_OK;
}
