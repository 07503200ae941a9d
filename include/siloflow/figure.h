/* figure.h — figures as data + gnuplot script + PNG (gnuplot's pngcairo terminal).
 *
 * Every figure is written as three files side by side: NAME.dat (the data, gnuplot
 * index blocks), NAME.gp (a script that redraws NAME.png from NAME.dat with
 * `gnuplot NAME.gp`) and NAME.png. If gnuplot is not installed the data and the
 * script are still written and the plotter warns once (through its logger).
 *
 * Titles and labels are gnuplot enhanced text (`D^{1.5}`, `u_D`; `\_` for a literal
 * underscore). In a series, a point with a NaN coordinate breaks the line, so several
 * polylines (streamlines) can share one series; series with n = 0 are skipped.
 * Implementation and file layout: src/io/figure.c, docs/outputs.md. */
#ifndef SILOFLOW_FIGURE_H
#define SILOFLOW_FIGURE_H

#include <stdbool.h>
#include <stddef.h>

#include "siloflow/log.h"
#include "siloflow/status.h"

typedef enum {
  SF_SERIES_POINTS,
  SF_SERIES_LINES,
  SF_SERIES_LINESPOINTS,
  SF_SERIES_ERRORBARS
} sf_series_style;

typedef struct sf_series {
  const char *title;   /* legend entry (NULL: none) */
  const double *x, *y; /* n points */
  const double *yerr;  /* SF_SERIES_ERRORBARS only */
  size_t n;
  sf_series_style style;
} sf_series;

/* An optional colour map drawn under the series (fields: speed with streamlines). */
typedef struct sf_heatmap {
  const double *values; /* nx * ny, row-major from the bottom row (values[j*nx + i]) */
  int nx, ny;
  double x0, y0, dx, dy; /* centre of cell (0,0) is (x0 + dx/2, y0 + dy/2) */
  const char *label;     /* colour-bar label */
  bool log_scale;
} sf_heatmap;

typedef struct sf_figure {
  const char *title;
  const char *xlabel, *ylabel;
  bool logx, logy;
  bool equal_axes;               /* same scale on x and y (fields) */
  double xmin, xmax, ymin, ymax; /* used when min < max */
  const sf_series *series;
  size_t nseries;
  const int *series_colour; /* NULL, or per series 0 (the next colour of gnuplot's cycle) or k > 0
                               (gnuplot's colour k, cycle of 8): a data series and its fit can
                               share one */
  const int *series_point;  /* NULL, or per series 0 (a filled circle) or gnuplot's point type k > 0
                               (5 filled square, 9 filled triangle, ...) */
  const sf_heatmap *heatmap; /* NULL: none */
  int width_px, height_px;   /* 0: 800 x 600 */
  const char *key_position;  /* gnuplot key position ("bottom right"...); NULL: "top right" */
} sf_figure;

typedef struct sf_plotter sf_plotter;

/* A plotter that looks for gnuplot once; log may be NULL. */
sf_plotter *sf_plotter_create(sf_logger *log);
void sf_plotter_destroy(sf_plotter **p);
/* True if gnuplot with the pngcairo terminal was found. */
bool sf_plotter_can_render(const sf_plotter *p);
/* True if the figure has a heatmap or at least one point with finite x and y (gnuplot
 * refuses to draw axes with no valid point: "x range is invalid"). */
bool sf_figure_has_data(const sf_figure *fig);
/* Writes png_path's .dat and .gp siblings and renders png_path (when gnuplot exists).
 * png_path must end in ".png" and its directory must exist. SF_ERR_INPUT: nothing to
 * plot (no finite point, see sf_figure_has_data) or an invalid heatmap; SF_ERR_IO: a
 * file cannot be written, or gnuplot failed (the message carries gnuplot's; no stale
 * NAME.png is left). */
sf_status sf_figure_write(sf_plotter *p, const sf_figure *fig, const char *png_path, sf_error *err);

#endif
