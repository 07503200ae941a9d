/* streamline.c — bilinear sampling, RK4 streamlines, speed contours (marching squares)
 * and the stagnant floor layer of a cell-centred 2D velocity field (streamline.h).
 *
 * RK4 on dx/ds = u/|u| (arclength) or dx/dt = u (time): local error O(h^5), global
 * O(h^4) for a smooth field; on a field that is linear in x and y (solid-body rotation,
 * uniform flow) the bilinear interpolation is exact, so only the integrator's error
 * remains. Marching squares (Lorensen & Cline's 2D analogue) on the dual grid of cell
 * centres: each square with corners on both sides of the threshold contributes one or
 * two segments between points linearly interpolated along its edges; the two saddle
 * configurations are resolved by the mean of the four corners. Segments are then
 * chained through their shared edges into open or closed polylines. */
#include "siloflow/streamline.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "siloflow/assert.h"

/* ---- Sampling ------------------------------------------------------------------------------ */

/* Bilinear interpolation between cell centres, clamped to the outer centres. */
static void sample_clamped(const sf_vfield2 *f, double x, double y, double *u, double *v) {
  double px = (x - f->x0) / f->dx - 0.5, py = (y - f->y0) / f->dy - 0.5;
  px = fmin(fmax(px, 0.0), (double)(f->nx - 1));
  py = fmin(fmax(py, 0.0), (double)(f->ny - 1));
  int i = f->nx > 1 ? (int)floor(px) : 0, j = f->ny > 1 ? (int)floor(py) : 0;
  if (i > f->nx - 2) i = f->nx > 1 ? f->nx - 2 : 0;
  if (j > f->ny - 2) j = f->ny > 1 ? f->ny - 2 : 0;
  double fx = f->nx > 1 ? px - i : 0.0, fy = f->ny > 1 ? py - j : 0.0;
  int i1 = f->nx > 1 ? i + 1 : i, j1 = f->ny > 1 ? j + 1 : j;
  size_t k00 = (size_t)j * f->nx + i, k10 = (size_t)j * f->nx + i1;
  size_t k01 = (size_t)j1 * f->nx + i, k11 = (size_t)j1 * f->nx + i1;
  double w00 = (1 - fx) * (1 - fy), w10 = fx * (1 - fy), w01 = (1 - fx) * fy, w11 = fx * fy;
  *u = w00 * f->u[k00] + w10 * f->u[k10] + w01 * f->u[k01] + w11 * f->u[k11];
  *v = w00 * f->v[k00] + w10 * f->v[k10] + w01 * f->v[k01] + w11 * f->v[k11];
}

static bool inside(const sf_vfield2 *f, double x, double y) {
  return x >= f->x0 && x <= f->x0 + f->nx * f->dx && y >= f->y0 && y <= f->y0 + f->ny * f->dy;
}

bool sf_vfield2_sample(const sf_vfield2 *field, double x, double y, double *u, double *v) {
  if (!inside(field, x, y)) return false;
  sample_clamped(field, x, y, u, v);
  return true;
}

void sf_vfield2_speed(const sf_vfield2 *field, double *speed) {
  size_t n = (size_t)field->nx * field->ny;
  for (size_t k = 0; k < n; k++) speed[k] = hypot(field->u[k], field->v[k]);
}

sf_streamline_options sf_streamline_default_options(const sf_vfield2 *field) {
  sf_streamline_options o;
  o.mode = SF_STEP_ARCLENGTH;
  o.step = 0.1 * fmin(field->dx, field->dy);
  o.backward = false;
  o.min_speed = 0.0;
  o.max_steps = 100000;
  return o;
}

/* ---- Polylines ------------------------------------------------------------------------------- */

void sf_polyline_init(sf_polyline *line) {
  memset(line, 0, sizeof *line);
}

void sf_polyline_free(sf_polyline *line) {
  free(line->x);
  free(line->y);
  memset(line, 0, sizeof *line);
}

sf_status sf_polyline_push(sf_polyline *line, double x, double y, sf_error *err) {
  if (line->n == line->capacity) {
    size_t cap = line->capacity ? 2 * line->capacity : 64;
    double *nx = realloc(line->x, cap * sizeof *nx);
    if (!nx) return sf_error_set(err, SF_ERR_NOMEM, "out of memory growing a polyline");
    line->x = nx;
    double *ny = realloc(line->y, cap * sizeof *ny);
    if (!ny) return sf_error_set(err, SF_ERR_NOMEM, "out of memory growing a polyline");
    line->y = ny;
    line->capacity = cap;
  }
  line->x[line->n] = x;
  line->y[line->n] = y;
  line->n++;
  return SF_OK;
}

/* ---- Streamlines ---- */

/* The right-hand side: direction (arclength) or velocity (time), signed; false if |u| = 0. */
static bool rhs(const sf_vfield2 *f, const sf_streamline_options *o, double x, double y, double *kx,
                double *ky) {
  double u, v;
  sample_clamped(f, x, y, &u, &v);
  double sign = o->backward ? -1.0 : 1.0;
  if (o->mode == SF_STEP_ARCLENGTH) {
    double s = hypot(u, v);
    if (!(s > 0)) return false;
    *kx = sign * u / s;
    *ky = sign * v / s;
  } else {
    *kx = sign * u;
    *ky = sign * v;
  }
  return true;
}

sf_status sf_streamline_trace(const sf_vfield2 *field, double xs, double ys,
                              const sf_streamline_options *opt, sf_polyline *line,
                              sf_stop_reason *stop, sf_error *err) {
  SF_ASSERT(field && opt && line && stop);
  if (!(opt->step > 0) || opt->max_steps < 1)
    return sf_error_set(err, SF_ERR_INPUT,
                        "streamline: step = %g must be > 0 and max_steps = %d >= 1", opt->step,
                        opt->max_steps);
  line->n = 0;
  line->closed = false;
  if (!inside(field, xs, ys)) {
    *stop = SF_STOP_START_OUTSIDE;
    return SF_OK;
  }
  sf_status s = sf_polyline_push(line, xs, ys, err);
  if (s != SF_OK) return s;
  double x = xs, y = ys, h = opt->step;
  *stop = SF_STOP_MAX_STEPS;
  for (int k = 0; k < opt->max_steps; k++) {
    double u, v;
    sample_clamped(field, x, y, &u, &v);
    if (hypot(u, v) < opt->min_speed) {
      *stop = SF_STOP_SLOW;
      break;
    }
    double k1x, k1y, k2x, k2y, k3x, k3y, k4x, k4y;
    if (!rhs(field, opt, x, y, &k1x, &k1y) ||
        !rhs(field, opt, x + 0.5 * h * k1x, y + 0.5 * h * k1y, &k2x, &k2y) ||
        !rhs(field, opt, x + 0.5 * h * k2x, y + 0.5 * h * k2y, &k3x, &k3y) ||
        !rhs(field, opt, x + h * k3x, y + h * k3y, &k4x, &k4y)) {
      *stop = SF_STOP_SLOW;
      break;
    }
    double xn = x + h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
    double yn = y + h / 6.0 * (k1y + 2 * k2y + 2 * k3y + k4y);
    if (!inside(field, xn, yn)) {
      *stop = SF_STOP_BOUNDARY;
      break;
    }
    x = xn;
    y = yn;
    if ((s = sf_polyline_push(line, x, y, err)) != SF_OK) return s;
  }
  return SF_OK;
}

sf_status sf_streamlines_from_line(const sf_vfield2 *field, double xa, double ya, double xb,
                                   double yb, int n, const sf_streamline_options *opt,
                                   sf_polyline *lines, sf_error *err) {
  if (n < 1) return sf_error_set(err, SF_ERR_INPUT, "streamlines: %d seeds, need at least 1", n);
  for (int k = 0; k < n; k++) {
    double f = (k + 0.5) / n;
    sf_stop_reason stop;
    sf_status s = sf_streamline_trace(field, xa + f * (xb - xa), ya + f * (yb - ya), opt, &lines[k],
                                      &stop, err);
    if (s != SF_OK) return s;
  }
  return SF_OK;
}

/* ---- Stagnant zone ---- */

void sf_stagnant_height(const double *speed, int nx, int ny, double y0, double dy, double threshold,
                        double *height) {
  for (int i = 0; i < nx; i++) {
    double h = y0 + ny * dy; /* the whole column is stagnant unless a moving cell is found */
    for (int j = 0; j < ny; j++) {
      double s = speed[(size_t)j * nx + i];
      if (s >= threshold) {
        if (j == 0) {
          h = y0;
        } else {
          double below = speed[(size_t)(j - 1) * nx + i];
          double f = (threshold - below) / (s - below);
          h = y0 + (j - 0.5 + f) * dy;
        }
        break;
      }
    }
    height[i] = h;
  }
}

typedef struct {
  size_t a, b; /* edge ids of the two ends */
} segment;

/* Edge ids: horizontal edge from centre (i, j) to (i+1, j): 2 (j nx + i); vertical edge
 * from (i, j) to (i, j+1): 2 (j nx + i) + 1. */
static size_t edge_h(int nx, int i, int j) {
  return 2 * ((size_t)j * nx + i);
}
static size_t edge_v(int nx, int i, int j) {
  return 2 * ((size_t)j * nx + i) + 1;
}

sf_status sf_speed_contour(const double *speed, int nx, int ny, double x0, double y0, double dx,
                           double dy, double threshold, sf_polyline **lines, int *nlines,
                           sf_error *err) {
  *lines = NULL;
  *nlines = 0;
  if (nx < 2 || ny < 2) return SF_OK;
  size_t nedges = 2 * (size_t)nx * ny, nseg = 0, capseg = 256;
  segment *seg = malloc(capseg * sizeof *seg);
  double *ex = malloc(nedges * sizeof *ex), *ey = malloc(nedges * sizeof *ey);
  long *slot = malloc(2 * nedges * sizeof *slot); /* up to two segments per edge */
  unsigned char *used = NULL;
  sf_status s = SF_OK;
  if (!seg || !ex || !ey || !slot) {
    s = sf_error_set(err, SF_ERR_NOMEM, "contour: out of memory");
    goto done;
  }
  for (size_t e = 0; e < 2 * nedges; e++) slot[e] = -1;
  /* Crossing points on every edge that straddles the threshold. */
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      double a = speed[(size_t)j * nx + i], xc = x0 + (i + 0.5) * dx, yc = y0 + (j + 0.5) * dy;
      if (i + 1 < nx) {
        double b = speed[(size_t)j * nx + i + 1];
        if ((a > threshold) != (b > threshold)) {
          ex[edge_h(nx, i, j)] = xc + (threshold - a) / (b - a) * dx;
          ey[edge_h(nx, i, j)] = yc;
        }
      }
      if (j + 1 < ny) {
        double b = speed[(size_t)(j + 1) * nx + i];
        if ((a > threshold) != (b > threshold)) {
          ex[edge_v(nx, i, j)] = xc;
          ey[edge_v(nx, i, j)] = yc + (threshold - a) / (b - a) * dy;
        }
      }
    }
  /* Segments per square; edge codes 0 bottom, 1 right, 2 top, 3 left. */
  static const signed char table[16][4] = {
      {-1, -1, -1, -1}, {3, 0, -1, -1}, {0, 1, -1, -1}, {3, 1, -1, -1},
      {1, 2, -1, -1},   {3, 0, 1, 2},   {0, 2, -1, -1}, {3, 2, -1, -1},
      {2, 3, -1, -1},   {0, 2, -1, -1}, {0, 1, 2, 3},   {1, 2, -1, -1},
      {1, 3, -1, -1},   {0, 1, -1, -1}, {3, 0, -1, -1}, {-1, -1, -1, -1}};
  for (int j = 0; j + 1 < ny && s == SF_OK; j++)
    for (int i = 0; i + 1 < nx; i++) {
      double c0 = speed[(size_t)j * nx + i], c1 = speed[(size_t)j * nx + i + 1];
      double c2 = speed[(size_t)(j + 1) * nx + i + 1], c3 = speed[(size_t)(j + 1) * nx + i];
      int code =
          (c0 > threshold) | (c1 > threshold) << 1 | (c2 > threshold) << 2 | (c3 > threshold) << 3;
      signed char e4[4];
      memcpy(e4, table[code], 4);
      bool centre_above = 0.25 * (c0 + c1 + c2 + c3) > threshold;
      if (code == 5 && centre_above) memcpy(e4, (signed char[4]){0, 1, 2, 3}, 4);
      if (code == 10 && centre_above) memcpy(e4, (signed char[4]){3, 0, 1, 2}, 4);
      size_t ids[4] = {edge_h(nx, i, j), edge_v(nx, i + 1, j), edge_h(nx, i, j + 1),
                       edge_v(nx, i, j)};
      for (int q = 0; q < 4 && e4[q] >= 0; q += 2) {
        if (nseg == capseg) {
          segment *grown = realloc(seg, 2 * capseg * sizeof *seg);
          if (!grown) {
            s = sf_error_set(err, SF_ERR_NOMEM, "contour: out of memory");
            break;
          }
          seg = grown;
          capseg *= 2;
        }
        segment sg = {ids[(int)e4[q]], ids[(int)e4[q + 1]]};
        seg[nseg] = sg;
        size_t ends[2] = {sg.a, sg.b};
        for (int z = 0; z < 2; z++) {
          long *sl = &slot[2 * ends[z]];
          if (sl[0] < 0)
            sl[0] = (long)nseg;
          else
            sl[1] = (long)nseg;
        }
        nseg++;
      }
    }
  if (s != SF_OK) goto done;
  used = calloc(nseg ? nseg : 1, 1);
  if (!used) {
    s = sf_error_set(err, SF_ERR_NOMEM, "contour: out of memory");
    goto done;
  }
  /* Chain: open chains first (from an edge with one segment), then closed loops. */
  for (int pass = 0; pass < 2 && s == SF_OK; pass++) {
    for (size_t k = 0; k < nseg && s == SF_OK; k++) {
      if (used[k]) continue;
      size_t start;
      if (pass == 0) {
        if (slot[2 * seg[k].a + 1] < 0)
          start = seg[k].a;
        else if (slot[2 * seg[k].b + 1] < 0)
          start = seg[k].b;
        else
          continue;
      } else {
        start = seg[k].a;
      }
      sf_polyline *grown = realloc(*lines, (size_t)(*nlines + 1) * sizeof **lines);
      if (!grown) {
        s = sf_error_set(err, SF_ERR_NOMEM, "contour: out of memory");
        break;
      }
      *lines = grown;
      sf_polyline *pl = &(*lines)[(*nlines)++];
      sf_polyline_init(pl);
      s = sf_polyline_push(pl, ex[start], ey[start], err);
      size_t edge = start;
      long cur = (long)k;
      while (cur >= 0 && s == SF_OK) {
        used[cur] = 1;
        size_t next_edge = seg[cur].a == edge ? seg[cur].b : seg[cur].a;
        if (pass == 1 && next_edge == start) {
          pl->closed = true;
          break;
        }
        s = sf_polyline_push(pl, ex[next_edge], ey[next_edge], err);
        edge = next_edge;
        long *sl = &slot[2 * edge];
        long other = sl[0] == cur ? sl[1] : sl[0];
        cur = (other >= 0 && !used[other]) ? other : -1;
      }
    }
  }
done:
  if (s != SF_OK && *lines) {
    for (int k = 0; k < *nlines; k++) sf_polyline_free(&(*lines)[k]);
    free(*lines);
    *lines = NULL;
    *nlines = 0;
  }
  free(used);
  free(seg);
  free(ex);
  free(ey);
  free(slot);
  return s;
}
