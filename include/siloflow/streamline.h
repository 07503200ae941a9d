/* streamline.h — streamlines and the stagnant-zone limit of a 2D velocity field.
 *
 * The field is cell-centred on a uniform grid: cell (i, j), i = 0..nx-1 from the left,
 * j = 0..ny-1 from the bottom, has its centre at (x0 + (i + 1/2) dx, y0 + (j + 1/2) dy)
 * and its values at u[j*nx + i], v[j*nx + i] (the layout of figure.h's heatmap). The
 * domain is the rectangle [x0, x0 + nx dx] x [y0, y0 + ny dy]. Velocities are
 * interpolated bilinearly between cell centres; in the half cell along the domain
 * boundary the nearest centres' values are used (constant extrapolation).
 *
 * Streamlines are integrated with the classical fourth-order Runge–Kutta scheme, either
 * in arclength (dx/ds = u/|u|, fixed step in m: the path is independent of the speed and
 * slow regions are crossed at the same resolution) or in time (dx/dt = u, fixed step in
 * s), forwards or backwards, until the path leaves the domain, the speed falls below a
 * threshold or a step budget is spent.
 *
 * The stagnant zone is where the speed |u| is below a threshold (by convention 1 % of a
 * reference speed such as the outlet speed). Its limit is given two ways:
 *   - the contour |u| = threshold as polylines (marching squares on the cell-centred
 *     speed, linear interpolation along cell edges, segments chained into polylines);
 *   - per column i, the height h_i of the top of the stagnant layer resting on the floor:
 *     the height where the speed first reaches the threshold going up from the bottom
 *     cell (linear interpolation between the two centres around the crossing); h_i = y0
 *     if the bottom cell already moves, y0 + ny dy if the whole column is stagnant. */
#ifndef SILOFLOW_STREAMLINE_H
#define SILOFLOW_STREAMLINE_H

#include <stdbool.h>
#include <stddef.h>

#include "siloflow/status.h"

typedef struct sf_vfield2 {
  int nx, ny;
  double x0, y0;   /* lower-left corner of the domain, m */
  double dx, dy;   /* cell size, m */
  const double *u; /* nx * ny, m/s */
  const double *v; /* nx * ny, m/s */
} sf_vfield2;

/* A growable polyline (x[k], y[k]), k = 0..n-1, in m. */
typedef struct sf_polyline {
  double *x, *y;
  size_t n, capacity;
  bool closed; /* contours: the last point joins the first */
} sf_polyline;

typedef enum { SF_STEP_ARCLENGTH, SF_STEP_TIME } sf_step_mode;
typedef enum {
  SF_STOP_BOUNDARY,  /* left the domain */
  SF_STOP_SLOW,      /* speed below min_speed */
  SF_STOP_MAX_STEPS, /* step budget spent */
  SF_STOP_START_OUTSIDE
} sf_stop_reason;

typedef struct sf_streamline_options {
  sf_step_mode mode;
  double step;      /* arclength step (m) or time step (s) */
  bool backward;    /* integrate against the flow (from the orifice into the silo) */
  double min_speed; /* stop where |u| < min_speed, m/s */
  int max_steps;
} sf_streamline_options;

/* Arclength steps of a tenth of the smaller cell size, forward, min_speed 0, 100000 steps. */
sf_streamline_options sf_streamline_default_options(const sf_vfield2 *field);

/* Velocity at (x, y), m/s; false outside the domain. */
bool sf_vfield2_sample(const sf_vfield2 *field, double x, double y, double *u, double *v);

void sf_polyline_init(sf_polyline *line);
void sf_polyline_free(sf_polyline *line);
sf_status sf_polyline_push(sf_polyline *line, double x, double y, sf_error *err);

/* Traces one streamline from (xs, ys) into `line` (cleared first; the start is its first
 * point). The last point is the last one inside the domain. */
sf_status sf_streamline_trace(const sf_vfield2 *field, double xs, double ys,
                              const sf_streamline_options *opt, sf_polyline *line,
                              sf_stop_reason *stop, sf_error *err);
/* Seeds n streamlines at the midpoints of n equal pieces of the segment (xa, ya)-(xb, yb)
 * and traces each into lines[k] (n initialised polylines). */
sf_status sf_streamlines_from_line(const sf_vfield2 *field, double xa, double ya, double xb,
                                   double yb, int n, const sf_streamline_options *opt,
                                   sf_polyline *lines, sf_error *err);

/* The contour speed = threshold of the cell-centred speed field (nx * ny, same layout):
 * *lines gets *nlines malloc'ed polylines (free each, then the array). */
sf_status sf_speed_contour(const double *speed, int nx, int ny, double x0, double y0, double dx,
                           double dy, double threshold, sf_polyline **lines, int *nlines,
                           sf_error *err);
/* Per-column height of the stagnant floor layer (see above): height[i], i = 0..nx-1, m. */
void sf_stagnant_height(const double *speed, int nx, int ny, double y0, double dy, double threshold,
                        double *height);
/* speed[k] = sqrt(u^2 + v^2) for the nx * ny cells. */
void sf_vfield2_speed(const sf_vfield2 *field, double *speed);

#endif
