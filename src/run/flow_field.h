/* flow_field.h — streamlines and the stagnant zone of a time-averaged silo flow, written the
 * same way for both solvers (the continuum's mean fields and the discrete solver's
 * coarse-grained fields).
 *
 * The field is cell-centred on the rectangle [0, nx dx] x [0, ny dy] (streamline.h's layout,
 * values[j*nx + i], row 0 at the bottom), with the grain fraction of each cell (continuum:
 * the VOF fraction f; discrete: the solid fraction phi). A cell *holds grains* when its
 * fraction is at least `fraction_min` (continuum 1/2; discrete phi_b / 2); elsewhere the
 * velocity is masked to 0 for the streamlines, and the speed is raised above the threshold
 * for the stagnant contour, so that empty space above the free surface is not counted as
 * stagnant grains.
 *
 * sf_flow_field_write produces, in the run directory `dir`:
 *   * stagnant.csv (x, h_stagnant; m): per column, the top of the stagnant layer resting on
 *     the floor, speed below `stagnant_threshold` (by convention 1 % of the mean outlet
 *     speed; streamline.h, sf_stagnant_height);
 *   * figures/speed_streamlines.png (+ .dat, .gp): the mean speed of the grain cells, the
 *     `nlines` streamlines traced backwards (RK4 in arclength) from the midpoints of equal
 *     pieces of the seed segment x = seed_x, y in [seed_y0, seed_y1] (the outlet), stopping
 *     where the speed falls below the threshold, and the contour speed = threshold (the
 *     stagnant limit). It shows the bottom sf_flow_field_view_height of the field. The figure
 *     needs a plotter (NULL: only stagnant.csv). */
#ifndef SILOFLOW_FLOW_FIELD_H
#define SILOFLOW_FLOW_FIELD_H

#include <stdbool.h>

#include "siloflow/figure.h"
#include "siloflow/status.h"

typedef struct sf_flow_field {
  int nx, ny;
  double dx, dy;                   /* cell size, m */
  const double *u, *v;             /* mean velocity, m/s, nx * ny */
  const double *speed;             /* speed of the mean velocity, m/s, nx * ny */
  const double *fraction;          /* grain fraction, nx * ny */
  double fraction_min;             /* a cell holds grains when fraction >= fraction_min */
  double seed_x, seed_y0, seed_y1; /* streamline seed segment (the outlet), m */
  int nlines;                      /* number of streamlines (> 0) */
  double stagnant_threshold;       /* m/s (> 0) */
} sf_flow_field;

/* The grain-cell threshold above: 1/2 of the VOF fraction (continuum), phi_b / 2 of the solid
 * fraction (discrete). */
static inline double sf_flow_field_fraction_min(bool discrete, double phi_b) {
  return discrete ? 0.5 * phi_b : 0.5;
}

/* The height of the part of a field of width L and height H that the field figures show (this
 * run's speed fields and snapshots, and a sweep's): all of it up to H = SF_FIGURE_MAX_ASPECT L
 * (2.5 L), else the bottom 2.5 L. That is where the grains turn towards the orifice and where
 * the stagnant zone lies; higher up the column descends as a plug, and the whole of a tall
 * column (4 L in the continuum reference, about 15 L for a discrete one) would be drawn as a
 * strip too narrow to read. */
static inline double sf_flow_field_view_height(double L, double H) {
  return H <= SF_FIGURE_MAX_ASPECT * L ? H : SF_FIGURE_MAX_ASPECT * L;
}

/* The height shown of a field of width L and height H (sf_flow_field_view_height), and its
 * figure title: `what`, followed by " (bottom SHOWN m of H m)" when the field is cropped. */
double sf_flow_field_view_title(char *title, size_t n, const char *what, double L, double H);

sf_status sf_flow_field_write(const sf_flow_field *ff, const char *dir, sf_plotter *plotter,
                              sf_error *err);

#endif
