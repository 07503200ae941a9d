/* cell_list3d.c — contact detection of the sphere world: a 3D cell list (brute force kept as
 * the test oracle) and the sphere–wall pairs (sphere_world.h).
 *
 * Cells of size h = largest diameter + alert distance, so every pair with gap below the alert
 * distance lies in the same or in adjacent cells; the spheres are sorted into cells by a
 * counting sort at every call, and each cell is paired with itself and with the 13 of its 26
 * neighbours that come after it (dz > 0, or dz = 0 and dy > 0, or dz = dy = 0 and dx > 0),
 * so that each pair is met once. Walls: every active wall whose bounding box, widened by the
 * sphere's radius plus the alert distance, holds the sphere's centre (a silo has a handful).
 *
 * Threads: the cells (and the spheres, for the walls) are split into contiguous blocks of a
 * static schedule, thread t filling its own buffer; the buffers are then joined in thread
 * order. A static schedule gives thread t the t-th block in the loop's order, so the joined
 * list is the serial list for any thread count. */
#include <math.h>
#include <string.h>

#include "discrete/sphere_world.h"
#include "siloflow/assert.h"

#ifdef _OPENMP
#include <omp.h>
#endif

static inline int push(sphere_raw *b, int *nc, int cap, int i, int j, const double n[3],
                       double gap) {
  if (*nc >= cap) return -1;
  const int k = (*nc)++;
  b->i[k] = i;
  b->j[k] = j;
  b->n[3 * k] = n[0];
  b->n[3 * k + 1] = n[1];
  b->n[3 * k + 2] = n[2];
  b->gap[k] = gap;
  return 0;
}

/* Within the step by its own approach speed: g < alert_min + dt (1.5 max(0, -u_n) + 2 |g| dt). */
static inline bool may_close(const sf_spheres *w, double gap, double un) {
  return gap < w->alert_min + w->p.dt * (1.5 * (un < 0.0 ? -un : 0.0) + w->g_dt2);
}

/* Pair a, b (stored i < j, normal from j to i) when its gap is below alert. */
static inline int try_pair(const sf_spheres *w, sphere_raw *b, int *nc, int a, int c, double alert,
                           bool predicted) {
  const int i = a < c ? a : c, j = a < c ? c : a;
  const sf_real *xi = w->x + 3 * i, *xj = w->x + 3 * j;
  const double d[3] = {xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]};
  const double rr = w->r[i] + w->r[j], lim = rr + alert;
  const double d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  if (d2 >= lim * lim) return 0;
  const double len = sqrt(d2);
  double n[3] = {0.0, 1.0, 0.0};
  if (len > 0.0)
    for (int q = 0; q < 3; q++) n[q] = d[q] / len;
  if (predicted) {
    double un = 0.0;
    for (int q = 0; q < 3; q++) un += (w->v[3 * i + q] - w->v[3 * j + q]) * n[q];
    if (!may_close(w, len - rr, un)) return 0;
  }
  return push(b, nc, w->ccap, i, j, n, len - rr);
}

static int thread_id(void) {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}

/* Joins the thread buffers after the first `base` raw contacts; the new count or -1. */
static int join(sf_spheres *w, int base) {
  int nc = base;
  for (int t = 0; t < w->threads; t++) {
    const int c = w->tcount[t];
    if (c < 0 || nc + c > w->ccap) return -1;
    const sphere_raw *b = &w->tbuf[t];
    memcpy(w->raw.i + nc, b->i, (size_t)c * sizeof(int));
    memcpy(w->raw.j + nc, b->j, (size_t)c * sizeof(int));
    memcpy(w->raw.n + 3 * nc, b->n, 3 * (size_t)c * sizeof(sf_real));
    memcpy(w->raw.gap + nc, b->gap, (size_t)c * sizeof(sf_real));
    nc += c;
  }
  return nc;
}

/* What one item of a threaded detection loop needs (a cell, or a sphere for the walls). */
typedef struct detect_ctx {
  double alert;
  bool predicted;
  int g[3];         /* cell grid */
  const int *start; /* cell c holds sorted[start[c] .. start[c + 1]) */
} detect_ctx;

typedef int (*detect_item_fn)(const sf_spheres *w, const detect_ctx *c, sphere_raw *b, int *nc,
                              long item);

/* Runs item(0 .. count - 1) over the threads, each filling its own buffer (static schedule),
 * then joins the buffers after the first `base` raw contacts: the new count, or -1. */
static int run_items(sf_spheres *w, const detect_ctx *c, detect_item_fn item, long count,
                     int base) {
  for (int t = 0; t < w->threads; t++) w->tcount[t] = 0;
#pragma omp parallel num_threads(w->threads) if (w->threads > 1)
  {
    const int t = thread_id();
    sphere_raw *b = &w->tbuf[t];
    int nc = 0;
    bool full = false;
#pragma omp for schedule(static)
    for (long q = 0; q < count; q++)
      if (!full && item(w, c, b, &nc, q)) full = true;
    w->tcount[t] = full ? -1 : nc;
  }
  return join(w, base);
}

/* The pairs of cell `cell`: within it and with its 13 forward neighbours. */
static int cell_pairs(const sf_spheres *w, const detect_ctx *c, sphere_raw *b, int *nc, long cell) {
  static const int off[13][3] = {{1, 0, 0},  {-1, 1, 0}, {0, 1, 0},  {1, 1, 0}, {-1, -1, 1},
                                 {0, -1, 1}, {1, -1, 1}, {-1, 0, 1}, {0, 0, 1}, {1, 0, 1},
                                 {-1, 1, 1}, {0, 1, 1},  {1, 1, 1}};
  const int *g = c->g, *start = c->start;
  const int s0 = start[cell], e0 = start[cell + 1];
  if (s0 == e0) return 0;
  const int cx = (int)(cell % g[0]), cy = (int)((cell / g[0]) % g[1]);
  const int cz = (int)(cell / g[0] / g[1]);
  for (int q = s0; q < e0; q++) {
    const int ka = w->sorted[q];
    for (int s = q + 1; s < e0; s++)
      if (try_pair(w, b, nc, ka, w->sorted[s], c->alert, c->predicted)) return -1;
    for (int o = 0; o < 13; o++) {
      const int x = cx + off[o][0], y = cy + off[o][1], z = cz + off[o][2];
      if (x < 0 || x >= g[0] || y < 0 || y >= g[1] || z >= g[2]) continue;
      const long cn = ((long)z * g[1] + y) * g[0] + x;
      for (int s = start[cn]; s < start[cn + 1]; s++)
        if (try_pair(w, b, nc, ka, w->sorted[s], c->alert, c->predicted)) return -1;
    }
  }
  return 0;
}

/* The walls of sphere k. */
static int sphere_walls(const sf_spheres *w, const detect_ctx *c, sphere_raw *b, int *nc,
                        long item) {
  const int k = (int)item;
  const sf_real *x = w->x + 3 * k;
  const double reach = w->r[k] + c->alert;
  for (int q = 0; q < w->nwalls; q++) {
    const sphere_wall *s = &w->walls[q];
    if (!s->active) continue;
    bool near = true;
    for (int a = 0; a < 3; a++) near = near && x[a] > s->lo[a] - reach && x[a] < s->hi[a] + reach;
    if (!near) continue;
    double nrm[3];
    const double p[3] = {x[0], x[1], x[2]};
    const double gap = sf_shape3_distance(&s->shape, p, nrm) - w->r[k];
    if (gap >= c->alert) continue;
    if (c->predicted) {
      const double un = w->v[3 * k] * nrm[0] + w->v[3 * k + 1] * nrm[1] + w->v[3 * k + 2] * nrm[2];
      if (!may_close(w, gap, un)) continue;
    }
    if (push(b, nc, w->ccap, k, -1 - q, nrm, gap)) return -1;
  }
  return 0;
}

/* Sorts the spheres into cells of size h (counting sort); the cell count. */
static long sort_into_cells(sf_spheres *w, double h, int g[3]) {
  const sf_spheres_params *p = &w->p;
  for (int a = 0; a < 3; a++) g[a] = (int)floor((p->hi[a] - p->lo[a]) / h) + 1;
  const long ncell = (long)g[0] * g[1] * g[2];
  SF_ASSERT(ncell <= w->cells_cap);
  int *start = w->cell_start;
  memset(start, 0, ((size_t)ncell + 2) * sizeof(int));
  for (int k = 0; k < w->n; k++) {
    int c[3];
    for (int a = 0; a < 3; a++) {
      c[a] = (int)((w->x[3 * k + a] - p->lo[a]) / h);
      c[a] = c[a] < 0 ? 0 : (c[a] >= g[a] ? g[a] - 1 : c[a]);
    }
    const int cell = (c[2] * g[1] + c[1]) * g[0] + c[0];
    w->cell_of[k] = cell;
    start[cell + 2]++;
  }
  for (long c = 0; c < ncell; c++) start[c + 2] += start[c + 1];
  /* start[c + 1] is the start of cell c; filling with it as the cursor leaves start[c] there */
  for (int k = 0; k < w->n; k++) w->sorted[start[w->cell_of[k] + 1]++] = k;
  return ncell;
}

int sf_spheres_detect(sf_spheres *w, sf_detect_method method, double alert, bool walls,
                      bool predicted) {
  detect_ctx c = {.alert = alert, .predicted = predicted, .start = w->cell_start};
  int nc;
  if (method == SF_DETECT_BRUTE) {
    nc = 0;
    for (int i = 0; i < w->n; i++)
      for (int j = i + 1; j < w->n; j++)
        if (try_pair(w, &w->raw, &nc, i, j, alert, predicted)) return -1;
  } else {
    const long ncell = sort_into_cells(w, 2.0 * w->p.max_radius + alert, c.g);
    nc = run_items(w, &c, cell_pairs, ncell, 0);
  }
  if (nc < 0 || !walls || w->nwalls == 0) return nc;
  return run_items(w, &c, sphere_walls, w->n, nc);
}
