/* dem.c — the disk world: bodies (structure of arrays), walls, contact detection and the
 * Moreau–Jean time step (equations at the top of include/siloflow/discrete.h; the contact
 * problem and its solver in contact.h / nlgs.c).
 *
 * Detection. Disk pairs: a cell list with cell size h = largest diameter + alert distance
 * (so any pair with gap below the alert distance lies in the same or adjacent cells),
 * rebuilt every step by a counting sort of the disks into cells; each cell is paired with
 * itself and its E, NW, N and NE neighbours. The brute-force O(N^2) loop over all pairs is
 * kept as the test oracle. Walls: a second, fixed grid lists for each of its cells the
 * walls whose bounding box, inflated by the largest radius plus the largest alert
 * distance, overlaps the cell.
 *
 * Alert distance: the cells are sized with max(alert_min, 2.2 dt (v_max + |g| dt)), v_max the
 * largest disk speed, so that every pair that could close within a step is a candidate (it
 * may not exceed two largest diameters: a disk crossing about a diameter per step means the
 * run has blown up, reported as a numerical failure; for 2 mm disks at dt = 0.5 ms the limit
 * is 4 m/s, twice the speed a collapsing 1 m lattice reaches). A candidate becomes a contact when
 * it may close within the step judging by its own approach speed: g < alert_min + dt (1.5 max(0,
 * -u_n) + 2 |g| dt), alert_min = 0.1 d_M by default, which leaves room for a gain of alert_min / dt
 * (0.44 m/s for 2 mm disks at dt = 0.5 ms) in approach speed within the step (a falling lattice
 * moves fast but its pairs do not approach).
 *
 * Sweep layout (contact.h). Bands: each contact gets the height of its contact point,
 * contacts are binned by rows of height h (= the pair cell size, so two contacts of one
 * disk fall in the same or adjacent rows), rows are taken top-down and cut into
 * SF_DEM_BANDS bands of about equal contact counts, each at least one row high: bands two
 * apart share no disk. Phase 0 sweeps the even bands (in parallel), phase 1 the odd ones;
 * inside a band contacts go top-down, which carries the weight of the column down in one
 * sweep (per-contact colouring, the alternative, moves information by at most one contact
 * per colour per sweep and needs several times more sweeps in a tall column).
 *
 * Warm start: the previous step's contacts are indexed by their first body (CSR) and a new
 * contact (i, j) takes the impulses of the old contact with the same (i, j). Disk pairs are
 * stored with i < j, so the orientation (normal from j to i) is the same at every step. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "discrete/gauss_seidel.h"
#include "siloflow/arena.h"
#include "siloflow/assert.h"
#include "siloflow/discrete.h"
#include "siloflow/hash.h"

static const double sf_pi = 3.14159265358979323846;

enum { SF_DEM_BANDS = 8, SF_DEM_BLOCK = 256 };

typedef enum { WALL_SEGMENT, WALL_ARC } wall_kind;

typedef struct dem_wall {
  wall_kind kind;
  double ax, ay, bx, by;    /* segment ends */
  double cx, cy, R, a0, a1; /* arc */
  double mu;
  bool active;
} dem_wall;

struct sf_dem {
  sf_dem_params p;
  sf_arena *arena;
  double alert_min, alert_cap, g_dt2; /* g_dt2 = 2 |g| dt: velocity gained in a step, twice */
  /* bodies */
  int n, cap;
  sf_real *x, *y, *vx, *vy, *w, *r, *m, *inv_m, *inv_I, *vx0, *vy0, *w0;
  /* walls and their grid */
  int nwalls;
  dem_wall *walls;
  bool wall_grid_ready;
  double wg_h;
  int wg_nx, wg_ny;
  int *wg_start, *wg_items;
  /* pair grid (sized for the smallest cell) */
  int cg_cells_cap;
  int *cell_count, *cell_of, *sorted;
  /* raw contacts of the detection */
  int ccap;
  int *raw_i, *raw_j, *raw_colour, *raw_dest;
  sf_real *raw_nx, *raw_ny, *raw_gap, *raw_key;
  /* contacts of the step, sweep order */
  int nc, nphases, ngroups, group_cap;
  int phase_start[66];
  int *group_start;
  int *ci, *cj;
  sf_real *cnx, *cny, *cgap, *bias, *cmu, *rn, *rt, *inv_wnn, *inv_wtt, *partial;
  unsigned char *zero_run;
  unsigned long long *used;
  /* warm-start list (last step's contacts) */
  int nprev;
  int *pi, *pj, *prev_start, *prev_order;
  sf_real *prn, *prt;
  double t;
  int64_t step;
  sf_dem_problem_observer observer; /* NULL: none */
  void *observer_user;
};

sf_dem_params sf_dem_default_params(void) {
  sf_dem_params p = {.dt = 5e-4,
                     .theta = 0.5,
                     .gx = 0.0,
                     .gy = -9.81,
                     .rho = 2500.0,
                     .friction = 0.4,
                     .restitution = 0.0,
                     .nlgs_tolerance = 1e-4,
                     .nlgs_max_iterations = 1000,
                     .nlgs_relaxation = 1.0,
                     .nlgs_residual = 0.0,
                     .nlgs_residual_interval = 10,
                     .nlgs_skip_zero = false,
                     .threads = 1,
                     .parallel_min_contacts = 4000,
                     .alert = 0.0,
                     .max_radius = 1e-3,
                     .xmin = -1.0,
                     .xmax = 1.0,
                     .ymin = -1.0,
                     .ymax = 1.0,
                     .capacity = 1000,
                     .wall_capacity = 64,
                     .detect = SF_DETECT_CELLS,
                     .order = SF_ORDER_BANDS};
  return p;
}

#define ALLOC(ptr, count)                                                   \
  do {                                                                      \
    (ptr) = sf_arena_alloc(w->arena, (size_t)(count) * sizeof *(ptr) + 64); \
    if (!(ptr)) goto nomem;                                                 \
  } while (0)

sf_status sf_dem_create(const sf_dem_params *p, sf_dem **out, sf_error *err) {
  *out = NULL;
  if (!(p->dt > 0.0) || !(p->theta >= 0.5 && p->theta <= 1.0) || !(p->rho > 0.0) ||
      !(p->max_radius > 0.0) || p->capacity < 1 || !(p->xmax > p->xmin) || !(p->ymax > p->ymin) ||
      !(p->friction >= 0.0) || !(p->restitution >= 0.0 && p->restitution <= 1.0) ||
      !(p->nlgs_tolerance > 0.0) || p->nlgs_max_iterations < 1 || p->wall_capacity < 1 ||
      !(p->nlgs_relaxation >= 0.0 && p->nlgs_relaxation < 2.0) || !(p->nlgs_residual >= 0.0) ||
      p->nlgs_residual_interval < 1)
    return sf_error_set(
        err, SF_ERR_INPUT,
        "disk world: invalid parameters (dt > 0, theta in [0.5, 1], rho > 0, "
        "max_radius > 0, capacity >= 1, a non-empty domain, friction >= 0, "
        "restitution in [0, 1], tolerance > 0, max_iterations >= 1, a relaxation in "
        "[0, 2), a residual tolerance >= 0 and a residual interval >= 1)");
  sf_dem *w = calloc(1, sizeof *w);
  if (!w) return sf_error_set(err, SF_ERR_NOMEM, "disk world: out of memory");
  w->p = *p;
  w->alert_min = p->alert > 0.0 ? p->alert : 0.2 * p->max_radius;
  w->alert_cap = 4.0 * p->max_radius;
  w->g_dt2 = 2.0 * sqrt(p->gx * p->gx + p->gy * p->gy) * p->dt;
  if (w->alert_min > w->alert_cap) w->alert_min = w->alert_cap;
  w->cap = p->capacity;
  /* A disk of dispersion <= 0.2 touches at most ~7 others within the alert distance; pairs
   * are counted once, plus a few walls: 6 per disk is ample and checked at every step. */
  w->ccap = 6 * p->capacity + 64;
  double hmin = 2.0 * p->max_radius + w->alert_min;
  double cells =
      (floor((p->xmax - p->xmin) / hmin) + 1.0) * (floor((p->ymax - p->ymin) / hmin) + 1.0);
  if (cells > 5e7) {
    free(w);
    return sf_error_set(err, SF_ERR_INPUT,
                        "disk world: the domain holds %.3g cells of %.3g m; "
                        "shrink the domain or enlarge the disks",
                        cells, hmin);
  }
  w->cg_cells_cap = (int)cells;
  w->wg_h = 2.0 * p->max_radius + w->alert_cap;
  w->wg_nx = (int)floor((p->xmax - p->xmin) / w->wg_h) + 1;
  w->wg_ny = (int)floor((p->ymax - p->ymin) / w->wg_h) + 1;
  size_t nb = (size_t)w->cap, nc = (size_t)w->ccap;
  w->arena = sf_arena_create(nb * 16 * sizeof(sf_real) + nc * 20 * sizeof(sf_real) +
                             (size_t)cells * sizeof(int) + (1u << 20));
  if (!w->arena) goto nomem;
  ALLOC(w->x, nb);
  ALLOC(w->y, nb);
  ALLOC(w->vx, nb);
  ALLOC(w->vy, nb);
  ALLOC(w->w, nb);
  ALLOC(w->r, nb);
  ALLOC(w->m, nb);
  ALLOC(w->inv_m, nb);
  ALLOC(w->inv_I, nb);
  ALLOC(w->vx0, nb);
  ALLOC(w->vy0, nb);
  ALLOC(w->w0, nb);
  ALLOC(w->walls, p->wall_capacity);
  ALLOC(w->wg_start, (size_t)w->wg_nx * w->wg_ny + 1);
  ALLOC(w->cell_count, (size_t)w->cg_cells_cap + 1);
  ALLOC(w->cell_of, nb);
  ALLOC(w->sorted, nb);
  ALLOC(w->raw_i, nc);
  ALLOC(w->raw_j, nc);
  ALLOC(w->raw_colour, nc);
  ALLOC(w->raw_dest, nc);
  ALLOC(w->raw_nx, nc);
  ALLOC(w->raw_ny, nc);
  ALLOC(w->raw_gap, nc);
  ALLOC(w->raw_key, nc);
  w->group_cap = (int)(nc / SF_DEM_BLOCK) + 130;
  ALLOC(w->group_start, w->group_cap + 1);
  ALLOC(w->ci, nc);
  ALLOC(w->cj, nc);
  ALLOC(w->cnx, nc);
  ALLOC(w->cny, nc);
  ALLOC(w->cgap, nc);
  ALLOC(w->bias, nc);
  ALLOC(w->cmu, nc);
  ALLOC(w->rn, nc);
  ALLOC(w->rt, nc);
  ALLOC(w->inv_wnn, nc);
  ALLOC(w->inv_wtt, nc);
  ALLOC(w->zero_run, nc);
  ALLOC(w->partial, 2 * (size_t)w->group_cap + 2);
  ALLOC(w->used, nb);
  ALLOC(w->pi, nc);
  ALLOC(w->pj, nc);
  ALLOC(w->prn, nc);
  ALLOC(w->prt, nc);
  ALLOC(w->prev_start, nb + 1);
  ALLOC(w->prev_order, nc);
  *out = w;
  return SF_OK;
nomem:
  sf_arena_destroy(&w->arena);
  free(w);
  return sf_error_set(err, SF_ERR_NOMEM, "disk world: out of memory for %d disks", p->capacity);
}
#undef ALLOC

void sf_dem_destroy(sf_dem **world) {
  if (!world || !*world) return;
  sf_arena_destroy(&(*world)->arena);
  free(*world);
  *world = NULL;
}

const sf_dem_params *sf_dem_get_params(const sf_dem *w) {
  return &w->p;
}

static void set_mass(sf_dem *w, int k) {
  double m = w->p.rho * sf_pi * w->r[k] * w->r[k];
  w->m[k] = m;
  w->inv_m[k] = 1.0 / m;
  w->inv_I[k] = 2.0 / (m * w->r[k] * w->r[k]);
}

sf_status sf_dem_add_disk(sf_dem *w, double x, double y, double r, int *index, sf_error *err) {
  if (w->n >= w->cap)
    return sf_error_set(err, SF_ERR_INPUT, "disk world: capacity of %d disks reached", w->cap);
  if (!(r > 0.0 && r <= w->p.max_radius * (1.0 + 1e-12)))
    return sf_error_set(err, SF_ERR_INPUT, "disk world: radius %g m not in (0, max_radius = %g m]",
                        r, w->p.max_radius);
  if (!(x >= w->p.xmin && x <= w->p.xmax && y >= w->p.ymin && y <= w->p.ymax))
    return sf_error_set(err, SF_ERR_INPUT, "disk world: disk at (%g, %g) m outside the domain", x,
                        y);
  int k = w->n++;
  w->x[k] = x;
  w->y[k] = y;
  w->vx[k] = w->vy[k] = w->w[k] = 0.0;
  w->r[k] = r;
  set_mass(w, k);
  if (index) *index = k;
  return SF_OK;
}

void sf_dem_set_relaxation(sf_dem *w, double omega) {
  SF_ASSERT(omega > 0.0 && omega < 2.0);
  w->p.nlgs_relaxation = omega;
}

void sf_dem_set_residual_rule(sf_dem *w, double tolerance, int interval) {
  SF_ASSERT(tolerance >= 0.0 && interval >= 1);
  w->p.nlgs_residual = tolerance;
  w->p.nlgs_residual_interval = interval;
}

void sf_dem_set_skip_zero(sf_dem *w, bool skip) {
  w->p.nlgs_skip_zero = skip;
}

void sf_dem_set_numerics(sf_dem *w, double theta, double nlgs_tolerance, int nlgs_max_iterations) {
  SF_ASSERT(theta >= 0.5 && theta <= 1.0 && nlgs_tolerance > 0.0 && nlgs_max_iterations >= 1);
  w->p.theta = theta;
  w->p.nlgs_tolerance = nlgs_tolerance;
  w->p.nlgs_max_iterations = nlgs_max_iterations;
}

void sf_dem_place_disk(sf_dem *w, int k, double x, double y, double vx, double vy, double spin) {
  SF_ASSERT(k >= 0 && k < w->n);
  w->x[k] = x;
  w->y[k] = y;
  w->vx[k] = vx;
  w->vy[k] = vy;
  w->w[k] = spin;
}

int sf_dem_add_segment(sf_dem *w, double ax, double ay, double bx, double by, double mu) {
  if (w->nwalls >= w->p.wall_capacity) return -1;
  dem_wall *s = &w->walls[w->nwalls];
  memset(s, 0, sizeof *s);
  s->kind = WALL_SEGMENT;
  s->ax = ax;
  s->ay = ay;
  s->bx = bx;
  s->by = by;
  s->mu = mu;
  s->active = true;
  w->wall_grid_ready = false;
  return w->nwalls++;
}

int sf_dem_add_arc(sf_dem *w, double cx, double cy, double R, double a0, double a1, double mu) {
  if (w->nwalls >= w->p.wall_capacity || !(R > 0.0) || !(a1 > a0)) return -1;
  dem_wall *s = &w->walls[w->nwalls];
  memset(s, 0, sizeof *s);
  s->kind = WALL_ARC;
  s->cx = cx;
  s->cy = cy;
  s->R = R;
  s->a0 = a0;
  s->a1 = a1;
  s->mu = mu;
  s->active = true;
  w->wall_grid_ready = false;
  return w->nwalls++;
}

void sf_dem_wall_set_active(sf_dem *w, int wall, bool active) {
  SF_ASSERT(wall >= 0 && wall < w->nwalls);
  w->walls[wall].active = active;
}

static double wall_distance(const dem_wall *s, double px, double py, double *nx, double *ny) {
  double qx, qy;
  if (s->kind == WALL_SEGMENT) {
    double ex = s->bx - s->ax, ey = s->by - s->ay;
    double l2 = ex * ex + ey * ey;
    double t = l2 > 0.0 ? ((px - s->ax) * ex + (py - s->ay) * ey) / l2 : 0.0;
    t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
    qx = s->ax + t * ex;
    qy = s->ay + t * ey;
  } else {
    double vx = px - s->cx, vy = py - s->cy;
    double rho = sqrt(vx * vx + vy * vy);
    double phi = atan2(vy, vx) - s->a0;
    phi -= 2.0 * sf_pi * floor(phi / (2.0 * sf_pi));
    if (rho > 0.0 && phi <= s->a1 - s->a0) {
      *nx = vx / rho;
      *ny = vy / rho;
      return rho - s->R;
    }
    double e0x = s->cx + s->R * cos(s->a0), e0y = s->cy + s->R * sin(s->a0);
    double e1x = s->cx + s->R * cos(s->a1), e1y = s->cy + s->R * sin(s->a1);
    double d0 = (px - e0x) * (px - e0x) + (py - e0y) * (py - e0y);
    double d1 = (px - e1x) * (px - e1x) + (py - e1y) * (py - e1y);
    qx = d0 <= d1 ? e0x : e1x;
    qy = d0 <= d1 ? e0y : e1y;
  }
  double dx = px - qx, dy = py - qy;
  double d = sqrt(dx * dx + dy * dy);
  if (d > 0.0) {
    *nx = dx / d;
    *ny = dy / d;
  } else { /* centre on the wall: any normal will do, this is a failure state anyway */
    *nx = 0.0;
    *ny = 1.0;
  }
  return d;
}

double sf_dem_wall_distance(const sf_dem *w, int wall, double px, double py, double *nx,
                            double *ny) {
  SF_ASSERT(wall >= 0 && wall < w->nwalls);
  return wall_distance(&w->walls[wall], px, py, nx, ny);
}

static void wall_box(const dem_wall *s, double *x0, double *y0, double *x1, double *y1) {
  if (s->kind == WALL_SEGMENT) {
    *x0 = fmin(s->ax, s->bx);
    *x1 = fmax(s->ax, s->bx);
    *y0 = fmin(s->ay, s->by);
    *y1 = fmax(s->ay, s->by);
  } else {
    *x0 = s->cx - s->R;
    *x1 = s->cx + s->R;
    *y0 = s->cy - s->R;
    *y1 = s->cy + s->R;
  }
}

/* Builds the wall grid (outside the time loop: once, and again only if walls are added). */
static sf_status build_wall_grid(sf_dem *w, sf_error *err) {
  const int ncell = w->wg_nx * w->wg_ny;
  const double pad = w->p.max_radius + w->alert_cap;
  const double h = w->wg_h;
  memset(w->wg_start, 0, ((size_t)ncell + 1) * sizeof(int));
  for (int pass = 0; pass < 2; pass++) {
    for (int k = 0; k < w->nwalls; k++) {
      double x0, y0, x1, y1;
      wall_box(&w->walls[k], &x0, &y0, &x1, &y1);
      int i0 = (int)floor((x0 - pad - w->p.xmin) / h), i1 = (int)floor((x1 + pad - w->p.xmin) / h);
      int j0 = (int)floor((y0 - pad - w->p.ymin) / h), j1 = (int)floor((y1 + pad - w->p.ymin) / h);
      i0 = i0 < 0 ? 0 : i0;
      j0 = j0 < 0 ? 0 : j0;
      i1 = i1 >= w->wg_nx ? w->wg_nx - 1 : i1;
      j1 = j1 >= w->wg_ny ? w->wg_ny - 1 : j1;
      for (int j = j0; j <= j1; j++)
        for (int i = i0; i <= i1; i++) {
          int c = j * w->wg_nx + i;
          if (pass == 0)
            w->wg_start[c + 1]++;
          else
            w->wg_items[w->cell_count[c]++] = k;
        }
    }
    if (pass == 0) {
      for (int c = 0; c < ncell; c++) w->wg_start[c + 1] += w->wg_start[c];
      int total = w->wg_start[ncell];
      w->wg_items = sf_arena_alloc(w->arena, (size_t)(total + 1) * sizeof(int));
      if (!w->wg_items)
        return sf_error_set(err, SF_ERR_NOMEM, "disk world: out of memory for walls");
      /* cell_count serves as the fill cursor (wall grid has at most as many cells as the
       * pair grid, whose cell size is smaller). */
      SF_ASSERT(ncell <= w->cg_cells_cap);
      memcpy(w->cell_count, w->wg_start, (size_t)ncell * sizeof(int));
    }
  }
  w->wall_grid_ready = true;
  return SF_OK;
}

static inline int push_contact(sf_dem *w, int *nc, int i, int j, double nx, double ny, double gap) {
  if (*nc >= w->ccap) return -1;
  int k = (*nc)++;
  w->raw_i[k] = i;
  w->raw_j[k] = j;
  w->raw_nx[k] = nx;
  w->raw_ny[k] = ny;
  w->raw_gap[k] = gap;
  return 0;
}

/* Pair i < j (normal from j to i), if its gap is below alert; with `predicted`, also only
 * if it may close within the step: g < alert_min + dt (1.5 max(0, -u_n) + 2 |g| dt). */
static inline int try_pair(sf_dem *w, int *nc, int a, int b, double alert, bool predicted) {
  int i = a < b ? a : b, j = a < b ? b : a;
  double dx = w->x[i] - w->x[j], dy = w->y[i] - w->y[j];
  double rr = w->r[i] + w->r[j];
  double lim = rr + alert;
  double d2 = dx * dx + dy * dy;
  if (d2 >= lim * lim) return 0;
  double d = sqrt(d2);
  double nx = d > 0.0 ? dx / d : 0.0, ny = d > 0.0 ? dy / d : 1.0;
  if (predicted) {
    double un = (w->vx[i] - w->vx[j]) * nx + (w->vy[i] - w->vy[j]) * ny;
    double reach = w->alert_min + w->p.dt * (1.5 * (un < 0.0 ? -un : 0.0) + w->g_dt2);
    if (d - rr >= reach) return 0;
  }
  return push_contact(w, nc, i, j, nx, ny, d - rr);
}

/* Detection into the raw arrays; returns the number of contacts or -1 (capacity). */
static int detect(sf_dem *w, sf_detect_method method, double alert, bool with_walls) {
  const bool predicted = with_walls;
  int nc = 0;
  const int n = w->n;
  if (method == SF_DETECT_BRUTE) {
    for (int i = 0; i < n; i++)
      for (int j = i + 1; j < n; j++)
        if (try_pair(w, &nc, i, j, alert, predicted)) return -1;
  } else {
    const double h = 2.0 * w->p.max_radius + alert;
    const int gx = (int)floor((w->p.xmax - w->p.xmin) / h) + 1;
    const int gy = (int)floor((w->p.ymax - w->p.ymin) / h) + 1;
    const int ncell = gx * gy;
    SF_ASSERT(ncell <= w->cg_cells_cap);
    int *count = w->cell_count;
    memset(count, 0, ((size_t)ncell + 1) * sizeof(int));
    for (int k = 0; k < n; k++) {
      int ix = (int)((w->x[k] - w->p.xmin) / h), iy = (int)((w->y[k] - w->p.ymin) / h);
      ix = ix < 0 ? 0 : (ix >= gx ? gx - 1 : ix);
      iy = iy < 0 ? 0 : (iy >= gy ? gy - 1 : iy);
      int c = iy * gx + ix;
      w->cell_of[k] = c;
      count[c + 1]++;
    }
    for (int c = 0; c < ncell; c++) count[c + 1] += count[c];
    /* count[c] is now the start of cell c; fill with a cursor that ends at start of c+1. */
    for (int k = 0; k < n; k++) w->sorted[count[w->cell_of[k]]++] = k;
    /* count[c] = end of cell c = start of cell c+1; start of cell c is count[c-1] (0 for c = 0). */
    for (int cy = 0; cy < gy; cy++)
      for (int cx = 0; cx < gx; cx++) {
        const int c = cy * gx + cx;
        const int s0 = c > 0 ? count[c - 1] : 0, e0 = count[c];
        if (s0 == e0) continue;
        static const int off[4][2] = {{1, 0}, {-1, 1}, {0, 1}, {1, 1}};
        for (int a = s0; a < e0; a++) {
          const int ka = w->sorted[a];
          for (int b = a + 1; b < e0; b++)
            if (try_pair(w, &nc, ka, w->sorted[b], alert, predicted)) return -1;
          for (int o = 0; o < 4; o++) {
            int nxc = cx + off[o][0], nyc = cy + off[o][1];
            if (nxc < 0 || nxc >= gx || nyc >= gy) continue;
            int cn = nyc * gx + nxc;
            int s1 = count[cn - 1], e1 = count[cn];
            for (int b = s1; b < e1; b++)
              if (try_pair(w, &nc, ka, w->sorted[b], alert, predicted)) return -1;
          }
        }
      }
  }
  if (with_walls && w->nwalls > 0) {
    const double h = w->wg_h;
    for (int k = 0; k < n; k++) {
      int ix = (int)((w->x[k] - w->p.xmin) / h), iy = (int)((w->y[k] - w->p.ymin) / h);
      ix = ix < 0 ? 0 : (ix >= w->wg_nx ? w->wg_nx - 1 : ix);
      iy = iy < 0 ? 0 : (iy >= w->wg_ny ? w->wg_ny - 1 : iy);
      int c = iy * w->wg_nx + ix;
      for (int q = w->wg_start[c]; q < w->wg_start[c + 1]; q++) {
        int wall = w->wg_items[q];
        if (!w->walls[wall].active) continue;
        double nx, ny;
        double gap = wall_distance(&w->walls[wall], w->x[k], w->y[k], &nx, &ny) - w->r[k];
        if (gap >= alert) continue;
        double un = w->vx[k] * nx + w->vy[k] * ny;
        if (gap >= w->alert_min + w->p.dt * (1.5 * (un < 0.0 ? -un : 0.0) + w->g_dt2)) continue;
        if (push_contact(w, &nc, k, -1 - wall, nx, ny, gap)) return -1;
      }
    }
  }
  return nc;
}

static int compare_pairs(const void *a, const void *b) {
  const int *p = a, *q = b;
  if (p[0] != q[0]) return p[0] < q[0] ? -1 : 1;
  if (p[1] != q[1]) return p[1] < q[1] ? -1 : 1;
  return 0;
}

int sf_dem_detect_pairs(sf_dem *w, sf_detect_method method, double alert, int *pairs,
                        int max_pairs) {
  if (alert > w->alert_cap) alert = w->alert_cap;
  int nc = detect(w, method, alert, false);
  if (nc < 0 || nc > max_pairs) return -1;
  for (int k = 0; k < nc; k++) {
    pairs[2 * k] = w->raw_i[k];
    pairs[2 * k + 1] = w->raw_j[k];
  }
  qsort(pairs, (size_t)nc, 2 * sizeof(int), compare_pairs);
  return nc;
}

/* Indexes the warm-start list by first body (CSR in prev_start/prev_order). */
static void index_previous(sf_dem *w) {
  memset(w->prev_start, 0, ((size_t)w->n + 1) * sizeof(int));
  for (int k = 0; k < w->nprev; k++) w->prev_start[w->pi[k] + 1]++;
  for (int i = 0; i < w->n; i++) w->prev_start[i + 1] += w->prev_start[i];
  /* fill using used[] as a cursor (scratch until colouring) */
  int *cursor = (int *)w->used;
  memcpy(cursor, w->prev_start, (size_t)w->n * sizeof(int));
  for (int k = 0; k < w->nprev; k++) w->prev_order[cursor[w->pi[k]]++] = k;
}

/* Band layout (top of file; sf_gs_layout_bands, the one of the 3D spheres too): raw_dest[q] =
 * sweep position of raw contact q. */
static void layout_bands(sf_dem *w, int nraw, double h) {
  const int nbins = (int)floor((w->p.ymax - w->p.ymin) / h) + 1;
  SF_ASSERT(nbins <= w->cg_cells_cap);
  /* scratch: raw_colour (the contacts' rows) and cell_count (detection is done with it) */
  w->ngroups =
      sf_gs_layout_bands(nraw, w->raw_key, w->p.ymax, h, nbins, SF_DEM_BANDS, w->raw_colour,
                         w->cell_count, w->raw_dest, w->phase_start, &w->nphases, w->group_start);
}

/* Colour layout: phases = colours, groups = blocks of SF_DEM_BLOCK contacts of one colour.
 * Returns false when more than 64 colours would be needed. */
static bool layout_colours(sf_dem *w, int nraw) {
  int ncol = sf_contact_colour(nraw, w->raw_i, w->raw_j, w->n, w->used, w->raw_colour);
  if (ncol < 0) return false;
  int start[66] = {0};
  for (int q = 0; q < nraw; q++) start[w->raw_colour[q] + 1]++;
  for (int c = 0; c < ncol; c++) start[c + 1] += start[c];
  int ng = 0;
  w->phase_start[0] = 0;
  w->group_start[0] = 0;
  for (int c = 0; c < ncol; c++) {
    for (int k = start[c]; k < start[c + 1]; k += SF_DEM_BLOCK) {
      SF_ASSERT(ng < w->group_cap);
      int e = k + SF_DEM_BLOCK < start[c + 1] ? k + SF_DEM_BLOCK : start[c + 1];
      w->group_start[++ng] = e;
    }
    w->phase_start[c + 1] = ng;
  }
  w->nphases = ncol;
  w->ngroups = ng;
  for (int q = 0; q < nraw; q++) w->raw_dest[q] = start[w->raw_colour[q]]++;
  return true;
}

void sf_dem_set_problem_observer(sf_dem *w, sf_dem_problem_observer observer, void *user) {
  w->observer = observer;
  w->observer_user = user;
}

/* The state check that begins a step: every disk inside the domain with finite velocity and
 * spin, none moving about a diameter per step; *alert: the step's alert distance. */
static sf_status check_state(const sf_dem *w, double *alert_out, sf_error *err) {
  const sf_dem_params *p = &w->p;
  const double dt = p->dt;
  double v2max = 0.0;
  for (int k = 0; k < w->n; k++) {
    double x = w->x[k], y = w->y[k];
    double v2 = w->vx[k] * w->vx[k] + w->vy[k] * w->vy[k];
    if (!(x >= p->xmin && x <= p->xmax && y >= p->ymin && y <= p->ymax) || !isfinite(v2) ||
        !isfinite(w->w[k]))
      return sf_error_set(err, SF_ERR_NUMERIC,
                          "disk %d at (%g, %g) m with velocity (%g, %g) m/s has left the domain "
                          "[%g, %g] x [%g, %g] m or is not finite, at t = %.6g s (step %lld)",
                          k, x, y, w->vx[k], w->vy[k], p->xmin, p->xmax, p->ymin, p->ymax, w->t,
                          (long long)w->step);
    if (v2 > v2max) v2max = v2;
  }
  const double gnorm = sqrt(p->gx * p->gx + p->gy * p->gy);
  double alert = 2.2 * dt * (sqrt(v2max) + gnorm * dt);
  if (alert < w->alert_min) alert = w->alert_min;
  if (alert > w->alert_cap)
    return sf_error_set(err, SF_ERR_NUMERIC,
                        "a disk moves at %.3g m/s, about a diameter per step (dt = %g s), at "
                        "t = %.6g s: the run has blown up or dt is too large",
                        sqrt(v2max), dt, w->t);
  *alert_out = alert;
  return SF_OK;
}

sf_status sf_dem_check_state(const sf_dem *w, sf_error *err) {
  double alert = 0.0;
  return check_state(w, &alert, err);
}

int sf_dem_contact_capacity(const sf_dem *w) {
  return w->ccap;
}

sf_status sf_dem_step(sf_dem *w, sf_dem_step_stats *stats, sf_error *err) {
  const sf_dem_params *p = &w->p;
  const int n = w->n;
  const double dt = p->dt, theta = p->theta;
  memset(stats, 0, sizeof *stats);
  if (!w->wall_grid_ready) {
    sf_status s = build_wall_grid(w, err);
    if (s != SF_OK) return s;
  }
  /* 1. state checks and the alert distance */
  double alert = 0.0;
  sf_status cs = check_state(w, &alert, err);
  if (cs != SF_OK) return cs;
  stats->alert = alert;

  /* 2. detection */
  int nraw = detect(w, p->detect, alert, true);
  if (nraw < 0)
    return sf_error_set(err, SF_ERR_NUMERIC,
                        "more than %d contacts among %d disks at t = %.6g s: disks overlap "
                        "massively (the run has blown up)",
                        w->ccap, n, w->t);

  /* 3. warm-start index, sweep layout, contacts in sweep order with their bias */
  index_previous(w);
  for (int q = 0; q < nraw; q++) {
    int i = w->raw_i[q], j = w->raw_j[q];
    double lever = j >= 0 ? w->r[i] + 0.5 * w->raw_gap[q] : w->r[i];
    w->raw_key[q] = w->y[i] - lever * w->raw_ny[q];
  }
  if (p->order == SF_ORDER_COLOURS) {
    if (!layout_colours(w, nraw))
      return sf_error_set(err, SF_ERR_NUMERIC,
                          "contact graph needs more than 64 colours at "
                          "t = %.6g s: disks overlap massively",
                          w->t);
  } else {
    layout_bands(w, nraw, 2.0 * p->max_radius + alert);
  }
  const double inv_theta_dt = 1.0 / (theta * dt);
  for (int q = 0; q < nraw; q++) {
    int k = w->raw_dest[q];
    int i = w->raw_i[q], j = w->raw_j[q];
    double nx = w->raw_nx[q], ny = w->raw_ny[q], gap = w->raw_gap[q];
    w->ci[k] = i;
    w->cj[k] = j;
    w->cnx[k] = nx;
    w->cny[k] = ny;
    w->cgap[k] = gap;
    w->cmu[k] = j >= 0 ? p->friction : w->walls[-1 - j].mu;
    double dvx = w->vx[i], dvy = w->vy[i];
    if (j >= 0) {
      dvx -= w->vx[j];
      dvy -= w->vy[j];
    }
    double un = dvx * nx + dvy * ny;
    double gstar = gap + (1.0 - theta) * dt * un;
    w->bias[k] = gstar > 0.0 ? gstar * inv_theta_dt : p->restitution * (un < 0.0 ? un : 0.0);
    w->rn[k] = w->rt[k] = 0.0;
    for (int s = w->prev_start[i]; s < w->prev_start[i + 1]; s++) {
      int o = w->prev_order[s];
      if (w->pj[o] == j) {
        w->rn[k] = w->prn[o];
        w->rt[k] = w->prt[o];
        break;
      }
    }
  }
  w->nc = nraw;

  /* 4. free velocities */
  for (int k = 0; k < n; k++) {
    w->vx0[k] = w->vx[k];
    w->vy0[k] = w->vy[k];
    w->w0[k] = w->w[k];
    w->vx[k] += dt * p->gx;
    w->vy[k] += dt * p->gy;
  }

  /* 5. the contact problem */
  sf_contact_problem cp = {.nbodies = n,
                           .vx = w->vx,
                           .vy = w->vy,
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
                           .nx = w->cnx,
                           .ny = w->cny,
                           .bias = w->bias,
                           .mu = w->cmu,
                           .rn = w->rn,
                           .rt = w->rt,
                           .inv_wnn = w->inv_wnn,
                           .inv_wtt = w->inv_wtt,
                           .zero_run = w->zero_run,
                           .partial = w->partial};
  if (w->observer) {
    sf_status s = w->observer(&cp, w->observer_user, err);
    if (s != SF_OK) return s;
  }
  sf_nlgs_options opt = sf_nlgs_default_options();
  opt.tolerance = p->nlgs_tolerance;
  opt.max_iterations = p->nlgs_max_iterations;
  opt.threads = p->threads;
  opt.parallel_min_contacts = p->parallel_min_contacts;
  opt.relaxation = p->nlgs_relaxation > 0.0 ? p->nlgs_relaxation : 1.0;
  opt.residual_tolerance = p->nlgs_residual;
  opt.residual_interval = p->nlgs_residual_interval;
  opt.skip_zero = p->nlgs_skip_zero;
  sf_contact_solve(&cp, &opt, &stats->nlgs);

  /* 6. positions */
  const double a = dt * (1.0 - theta), b = dt * theta;
  for (int k = 0; k < n; k++) {
    w->x[k] += a * w->vx0[k] + b * w->vx[k];
    w->y[k] += a * w->vy0[k] + b * w->vy[k];
  }

  /* 7. keep the impulses for the next warm start */
  memcpy(w->pi, w->ci, (size_t)nraw * sizeof(int));
  memcpy(w->pj, w->cj, (size_t)nraw * sizeof(int));
  memcpy(w->prn, w->rn, (size_t)nraw * sizeof(sf_real));
  memcpy(w->prt, w->rt, (size_t)nraw * sizeof(sf_real));
  w->nprev = nraw;
  int active = 0;
  for (int k = 0; k < nraw; k++) active += w->rn[k] > 0.0;

  w->t += dt;
  w->step++;
  stats->contacts = nraw;
  stats->active = active;
  stats->phases = w->nphases;
  stats->groups = w->ngroups;
  return SF_OK;
}

sf_dem_bodies sf_dem_get_bodies(sf_dem *w) {
  sf_dem_bodies b = {w->n, w->x, w->y, w->vx, w->vy, w->w, w->r, w->m};
  return b;
}

sf_dem_contacts sf_dem_get_contacts(const sf_dem *w) {
  sf_dem_contacts c = {w->nc, w->ci, w->cj, w->cnx, w->cny, w->cgap, w->rn, w->rt};
  return c;
}

double sf_dem_time(const sf_dem *w) {
  return w->t;
}
int64_t sf_dem_step_count(const sf_dem *w) {
  return w->step;
}

double sf_dem_kinetic_energy(const sf_dem *w) {
  double e = 0.0;
  for (int k = 0; k < w->n; k++)
    e += 0.5 * w->m[k] *
         (w->vx[k] * w->vx[k] + w->vy[k] * w->vy[k] + 0.5 * w->r[k] * w->r[k] * w->w[k] * w->w[k]);
  return e;
}

uint64_t sf_dem_state_hash(const sf_dem *w) {
  uint64_t h = SF_HASH_SEED;
  size_t bytes = (size_t)w->n * sizeof(sf_real);
  h = sf_hash_bytes(h, w->x, bytes);
  h = sf_hash_bytes(h, w->y, bytes);
  h = sf_hash_bytes(h, w->vx, bytes);
  h = sf_hash_bytes(h, w->vy, bytes);
  h = sf_hash_bytes(h, w->w, bytes);
  return h;
}

sf_dem_state_view sf_dem_state(sf_dem *w) {
  sf_dem_state_view v = {w->n,     w->x,  w->y,  w->vx,  w->vy,  w->w, w->r,
                         w->nprev, w->pi, w->pj, w->prn, w->prt, w->t, w->step};
  return v;
}

sf_status sf_dem_restore(sf_dem *w, int n, int ncontacts, double t, int64_t step, sf_error *err) {
  if (n < 0 || n > w->cap || ncontacts < 0 || ncontacts > w->ccap)
    return sf_error_set(err, SF_ERR_INPUT,
                        "restore: %d disks / %d contacts exceed the capacity "
                        "(%d / %d)",
                        n, ncontacts, w->cap, w->ccap);
  for (int k = 0; k < n; k++) {
    if (!(w->r[k] > 0.0 && w->r[k] <= w->p.max_radius * (1.0 + 1e-12)))
      return sf_error_set(err, SF_ERR_INPUT, "restore: disk %d has radius %g m", k, w->r[k]);
  }
  for (int k = 0; k < ncontacts; k++)
    if (w->pi[k] < 0 || w->pi[k] >= n || w->pj[k] >= n || w->pj[k] < -w->nwalls)
      return sf_error_set(err, SF_ERR_INPUT, "restore: contact %d joins %d and %d", k, w->pi[k],
                          w->pj[k]);
  w->n = n;
  for (int k = 0; k < n; k++) set_mass(w, k);
  w->nprev = ncontacts;
  w->nc = 0;
  w->t = t;
  w->step = step;
  return SF_OK;
}
