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
 *
 * Conventions every figure follows (docs/outputs.md, "Figure conventions"):
 *  - colour maps (heatmaps, disks) use viridis, a perceptually uniform palette, never a rainbow;
 *  - the key is outside the plot area (above it unless asked elsewhere), never over data;
 *  - every series without a colour of its own gets a colour no other series of the figure has
 *    (SF_FIGURE_QUALITATIVE distinct colours, then evenly spaced viridis colours for more);
 *  - a field map (equal_axes) is drawn at most SF_FIGURE_MAX_ASPECT times as tall as wide:
 *    callers crop taller fields (flow_field.h), and its canvas is sized from its aspect unless
 *    the caller gives one; its x axis has at most 4 tic intervals, so labels do not overprint.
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

/* Distinct colours given to series without a colour of their own before viridis takes over. */
#define SF_FIGURE_QUALITATIVE 7
/* The tallest field map drawn: its height over its width (callers crop taller fields). */
#define SF_FIGURE_MAX_ASPECT 2.5

/* An optional colour map drawn under the series (fields: speed with streamlines). */
typedef struct sf_heatmap {
  const double *values; /* nx * ny, row-major from the bottom row (values[j*nx + i]) */
  int nx, ny;
  double x0, y0, dx, dy; /* centre of cell (0,0) is (x0 + dx/2, y0 + dy/2) */
  const char *label;     /* colour-bar label */
  bool log_scale;
} sf_heatmap;

/* Optional disks coloured by a value (a discrete snapshot): centres, radii, values. */
typedef struct sf_disks {
  const double *x, *y, *r, *value;
  size_t n;
  double vmax;       /* top of the colour scale (0: the largest value) */
  const char *label; /* colour-bar label */
} sf_disks;

/* A filled grey rectangle drawn behind the data (walls). */
typedef struct sf_rect {
  double x0, y0, x1, y1;
} sf_rect;

typedef struct sf_figure {
  const char *title;
  const char *xlabel, *ylabel;
  bool logx, logy;
  bool equal_axes;               /* same scale on x and y (fields) */
  double xmin, xmax, ymin, ymax; /* used when min < max */
  const sf_series *series;
  size_t nseries;
  const int *series_colour; /* NULL, or per series 0 (a colour of its own, distinct from every
                               other series') or k > 0 (gnuplot's colour k, cycle of 8): a data
                               series and its fit can share one */
  const int *series_point;  /* NULL, or per series 0 (a filled circle) or gnuplot's point type k > 0
                               (5 filled square, 9 filled triangle, ...) */
  const sf_heatmap *heatmap; /* NULL: none */
  const sf_disks *disks;     /* NULL: none (drawn with a colour bar, like a heatmap) */
  const sf_rect *rects;      /* nrects grey rectangles behind the data */
  size_t nrects;
  int width_px, height_px;  /* 0: 800 x 600, or for equal_axes sized from the aspect */
  const char *key_position; /* where outside the plot the key goes: gnuplot's "below",
                               "outside right top", ...; a position without outside, below or
                               above is taken outside ("top left": "outside top left"); NULL:
                               "above" */
} sf_figure;

/* The canvas (pixels) of a field map of the given height/width aspect: about 700 px of plot
 * height for tall maps, room for the labels, the colour bar and a key below. */
void sf_figure_field_canvas(double aspect, int *width_px, int *height_px);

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
