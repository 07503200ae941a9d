/* coarse_grain3d.c — slab fields of a sphere packing: exact sphere–box volumes per cell,
 * branch vectors split by length, the fields of the sums (coarse_grain3d.h).
 *
 * Volumes: the corner function T of sphere_box.c is evaluated once per corner of the cells a
 * sphere covers, on the two planes of the slab, and combined per cell (eight corners); summed
 * over the cells the differences telescope, so a sphere's volume inside the grid is conserved
 * to round-off. Branches: the segment is clipped to the slab (its parameter interval there),
 * then cut at every grid line it crosses; each piece goes to the cell of its midpoint with
 * its fraction of the branch's parameter (= length) range. */
#include "siloflow/coarse_grain3d.h"

#include <math.h>
#include <string.h>

#include "sphere_box.h"

/* the in-plane axes of a grid (coarse_grain3d.h) */
static void plane_axes(int normal, int *a1, int *a2) {
  *a1 = normal == 0 ? 1 : 0;
  *a2 = normal == 2 ? 1 : 2;
}

static int cell_floor(double x, double x0, double h) {
  const double q = floor((x - x0) / h);
  return q < -1e9 ? -1000000000 : q > 1e9 ? 1000000000 : (int)q;
}

static double clip(double t, double r) {
  return t < -r ? -r : t > r ? r : t;
}

enum { NODES_MAX = 12 }; /* a sphere spanning up to 11 x 11 cells uses a table of corners */

/* Adds one sphere's volume share vol, its momentum and second moments to cell k. */
static void add_share(double *out, size_t k, double vol, const double v[3]) {
  if (!(vol > 0.0)) return;
  double *o = out + (size_t)SF_CG3_WIDTH * k;
  o[0] += vol;
  o[1] += vol * v[0];
  o[2] += vol * v[1];
  o[3] += vol * v[2];
  o[4] += vol * v[0] * v[0];
  o[5] += vol * v[0] * v[1];
  o[6] += vol * v[0] * v[2];
  o[7] += vol * v[1] * v[1];
  o[8] += vol * v[1] * v[2];
  o[9] += vol * v[2] * v[2];
}

static void add_spheres(const sf_cg3_grid *g, const sf_cg3_spheres *s, double *out) {
  int a1, a2;
  plane_axes(g->normal, &a1, &a2);
  const int an = g->normal;
  double T0[NODES_MAX][NODES_MAX], T1[NODES_MAX][NODES_MAX];
  for (int k = 0; k < s->n; k++) {
    const double r = s->r[k];
    const double *c = s->x + 3 * (size_t)k;
    const double v[3] = {s->v ? s->v[3 * k] : 0.0, s->v ? s->v[3 * k + 1] : 0.0,
                         s->v ? s->v[3 * k + 2] : 0.0};
    if (!(r > 0.0) || c[an] + r <= g->slab_lo || c[an] - r >= g->slab_hi) continue;
    int i0 = cell_floor(c[a1] - r, g->lo1, g->h1), i1 = cell_floor(c[a1] + r, g->lo1, g->h1);
    int j0 = cell_floor(c[a2] - r, g->lo2, g->h2), j1 = cell_floor(c[a2] + r, g->lo2, g->h2);
    if (i1 < 0 || j1 < 0 || i0 >= g->n1 || j0 >= g->n2) continue;
    i0 = i0 < 0 ? 0 : i0;
    j0 = j0 < 0 ? 0 : j0;
    i1 = i1 >= g->n1 ? g->n1 - 1 : i1;
    j1 = j1 >= g->n2 ? g->n2 - 1 : j1;
    if (i1 - i0 + 2 > NODES_MAX || j1 - j0 + 2 > NODES_MAX) {
      /* cells much smaller than the sphere: box by box */
      for (int j = j0; j <= j1; j++)
        for (int i = i0; i <= i1; i++) {
          double lo[3], hi[3];
          lo[a1] = g->lo1 + i * g->h1;
          hi[a1] = lo[a1] + g->h1;
          lo[a2] = g->lo2 + j * g->h2;
          hi[a2] = lo[a2] + g->h2;
          lo[an] = g->slab_lo;
          hi[an] = g->slab_hi;
          add_share(out, (size_t)j * g->n1 + i, sf_cg3_sphere_box_volume(c, r, lo, hi), v);
        }
      continue;
    }
    const double cn0 = clip(g->slab_lo - c[an], r), cn1 = clip(g->slab_hi - c[an], r);
    for (int j = j0; j <= j1 + 1; j++) {
      const double b = clip(g->lo2 + j * g->h2 - c[a2], r);
      for (int i = i0; i <= i1 + 1; i++) {
        const double a = clip(g->lo1 + i * g->h1 - c[a1], r);
        T0[j - j0][i - i0] = sf_cg3_corner_volume(r, a, b, cn0);
        T1[j - j0][i - i0] = cn1 >= r ? 0.0 : sf_cg3_corner_volume(r, a, b, cn1);
      }
    }
    for (int j = j0; j <= j1; j++)
      for (int i = i0; i <= i1; i++) {
        const int p = i - i0, q = j - j0;
        const double lower = T0[q][p] - T0[q][p + 1] - T0[q + 1][p] + T0[q + 1][p + 1];
        const double upper = T1[q][p] - T1[q][p + 1] - T1[q + 1][p] + T1[q + 1][p + 1];
        add_share(out, (size_t)j * g->n1 + i, lower - upper, v);
      }
  }
}

/* The parameter of the next grid line of one axis after the current one, walking the lines
 * k = k_next, k_next + step, ... of lo + k h crossed by P + s e; INFINITY when none is left
 * before s_end. */
typedef struct line_walk {
  double p, e, lo, h, s_end;
  int k, step;
} line_walk;

static line_walk line_walk_start(double p, double e, double lo, double h, double s0, double s1) {
  line_walk w = {p, e, lo, h, s1, 0, e > 0.0 ? 1 : -1};
  const double start = p + s0 * e;
  const int k = cell_floor(start, lo, h);
  w.k = e > 0.0 ? k + 1 : k; /* the first line strictly ahead (a line at the start is behind) */
  if (e < 0.0 && lo + k * h >= start) w.k = k - 1;
  return w;
}

static double line_walk_next(const line_walk *w) {
  if (w->e == 0.0) return INFINITY;
  const double s = (w->lo + w->k * w->h - w->p) / w->e;
  return s < w->s_end ? s : INFINITY;
}

/* Adds the moment m[6] of one contact along its branch, each cell the fraction inside it. */
static void add_branch(const sf_cg3_grid *g, const double *end, const double *l, const double m[6],
                       double *out) {
  int a1, a2;
  plane_axes(g->normal, &a1, &a2);
  const int an = g->normal;
  const double P[3] = {end[0] - l[0], end[1] - l[1], end[2] - l[2]};
  double s0 = 0.0, s1 = 1.0;
  if (l[an] != 0.0) {
    double sa = (g->slab_lo - P[an]) / l[an], sb = (g->slab_hi - P[an]) / l[an];
    if (sa > sb) {
      const double t = sa;
      sa = sb;
      sb = t;
    }
    s0 = fmax(s0, sa);
    s1 = fmin(s1, sb);
  } else if (!(P[an] >= g->slab_lo && P[an] < g->slab_hi)) {
    return;
  }
  if (!(s1 > s0)) return;
  line_walk w1 = line_walk_start(P[a1], l[a1], g->lo1, g->h1, s0, s1);
  line_walk w2 = line_walk_start(P[a2], l[a2], g->lo2, g->h2, s0, s1);
  double s = s0;
  while (s < s1) {
    const double n1 = line_walk_next(&w1), n2 = line_walk_next(&w2);
    const double next = fmin(fmin(n1, n2), s1);
    if (next > s) {
      const double mid = 0.5 * (s + next);
      const int i = cell_floor(P[a1] + mid * l[a1], g->lo1, g->h1),
                j = cell_floor(P[a2] + mid * l[a2], g->lo2, g->h2);
      if (i >= 0 && j >= 0 && i < g->n1 && j < g->n2) {
        double *o = out + (size_t)SF_CG3_WIDTH * ((size_t)j * g->n1 + i) + 10;
        const double f = next - s;
        for (int t = 0; t < 6; t++) o[t] += f * m[t];
      }
    }
    if (n1 <= next) w1.k += w1.step;
    if (n2 <= next) w2.k += w2.step;
    s = fmax(s, next); /* a line rounded to just behind s adds nothing and moves nothing back */
  }
}

void sf_cg3_sample(const sf_cg3_grid *g, const sf_cg3_spheres *s, const sf_cg3_contacts *c,
                   double *out) {
  memset(out, 0, (size_t)SF_CG3_WIDTH * (size_t)g->n1 * (size_t)g->n2 * sizeof(double));
  add_spheres(g, s, out);
  if (!c) return;
  for (int q = 0; q < c->n; q++) {
    const double *f = c->force + 3 * (size_t)q, *l = c->branch + 3 * (size_t)q;
    const double m[6] = {
        f[0] * l[0], 0.5 * (f[0] * l[1] + f[1] * l[0]), 0.5 * (f[0] * l[2] + f[2] * l[0]),
        f[1] * l[1], 0.5 * (f[1] * l[2] + f[2] * l[1]), f[2] * l[2]};
    add_branch(g, c->end + 3 * (size_t)q, l, m, out);
  }
}

int sf_cg3_contacts_of_step(const sf_spheres_contacts *c, const sf_real *x, const sf_real *r,
                            double dt, double *end, double *branch, double *force) {
  int n = 0;
  for (int q = 0; q < c->n; q++) {
    const sf_real *imp = c->imp + 3 * (size_t)q, *fr = c->frame + 9 * (size_t)q;
    if (!(imp[0] > 0.0)) continue;
    const int i = c->body_i[q], j = c->body_j[q];
    const double lever = r[i] + c->gap[q];
    for (int d = 0; d < 3; d++) {
      end[3 * n + d] = x[3 * i + d];
      force[3 * n + d] = (imp[0] * fr[d] + imp[1] * fr[3 + d] + imp[2] * fr[6 + d]) / dt;
      branch[3 * n + d] = j >= 0 ? x[3 * i + d] - x[3 * j + d] : lever * fr[d];
    }
    n++;
  }
  return n;
}

void sf_cg3_fields_from_sums(const sf_cg3_grid *g, double rho_p, const double *sums,
                             const sf_cg3_fields *f) {
  const size_t nc = (size_t)g->n1 * (size_t)g->n2;
  const double V = g->h1 * g->h2 * (g->slab_hi - g->slab_lo);
  /* tensor slot t holds components (ta[t], tb[t]) */
  static const int ta[6] = {0, 0, 0, 1, 1, 2}, tb[6] = {0, 1, 2, 1, 2, 2};
  for (size_t k = 0; k < nc; k++) {
    const double *o = sums + SF_CG3_WIDTH * k;
    const double vol = o[0];
    double u[3] = {0.0, 0.0, 0.0};
    if (vol > 0.0)
      for (int d = 0; d < 3; d++) u[d] = o[1 + d] / vol;
    f->phi[k] = vol / V;
    f->u[k] = u[0];
    f->v[k] = u[1];
    f->w[k] = u[2];
    f->speed[k] = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    double trace = 0.0;
    for (int t = 0; t < 6; t++) {
      /* sum V (v - u)(v - u) = sum V v v - V_sum u u; tension positive */
      const double kin = vol > 0.0 ? -rho_p * (o[4 + t] - vol * u[ta[t]] * u[tb[t]]) / V : 0.0;
      const double con = -o[10 + t] / V;
      f->kin[t][k] = kin;
      f->con[t][k] = con;
      f->stress[t][k] = kin + con;
      if (ta[t] == tb[t]) trace += kin + con;
    }
    f->p[k] = -trace / 3.0;
  }
}
