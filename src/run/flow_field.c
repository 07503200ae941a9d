/* flow_field.c — streamlines, the stagnant limit and stagnant.csv of a mean silo flow
 * (flow_field.h), shared by the continuum and discrete run drivers. */
#include "run/flow_field.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/rundir.h"
#include "siloflow/csv.h"
#include "siloflow/streamline.h"

/* Appends the polylines to (x, y) separated by NaN (one figure series). */
static sf_status append_lines(const sf_polyline *lines, int n, double **x, double **y, size_t *len,
                              sf_error *err) {
  size_t total = *len;
  for (int k = 0; k < n; k++) total += lines[k].n + 1 + (lines[k].closed ? 1 : 0);
  double *nx_ = realloc(*x, (total ? total : 1) * sizeof(double));
  if (nx_) *x = nx_;
  double *ny_ = realloc(*y, (total ? total : 1) * sizeof(double));
  if (ny_) *y = ny_;
  if (!nx_ || !ny_) return sf_error_set(err, SF_ERR_NOMEM, "figure: out of memory");
  size_t m = *len;
  for (int k = 0; k < n; k++) {
    for (size_t i = 0; i < lines[k].n; i++) {
      (*x)[m] = lines[k].x[i];
      (*y)[m++] = lines[k].y[i];
    }
    if (lines[k].closed && lines[k].n > 0) {
      (*x)[m] = lines[k].x[0];
      (*y)[m++] = lines[k].y[0];
    }
    (*x)[m] = NAN;
    (*y)[m++] = NAN;
  }
  *len = m;
  return SF_OK;
}

static sf_status write_stagnant_csv(const sf_flow_field *ff, const double *speed_contour,
                                    const char *dir, sf_error *err) {
  double *heights = malloc((size_t)ff->nx * sizeof(double));
  if (!heights) return sf_error_set(err, SF_ERR_NOMEM, "stagnant.csv: out of memory");
  sf_stagnant_height(speed_contour, ff->nx, ff->ny, 0.0, ff->dy, ff->stagnant_threshold, heights);
  char path[SF_PATH_MAX];
  sf_csv *csv = NULL;
  sf_status st = sf_path_join(path, sizeof path, dir, "stagnant.csv", err);
  if (st == SF_OK) st = sf_csv_open(&csv, path, "x,h_stagnant", SF_CSV_CREATE, err);
  for (int i = 0; st == SF_OK && i < ff->nx; i++) {
    double row[2] = {(i + 0.5) * ff->dx, heights[i]};
    st = sf_csv_write_row(csv, row, 2, err);
  }
  sf_status cs = sf_csv_close(&csv, st == SF_OK ? err : NULL);
  free(heights);
  return st == SF_OK ? cs : st;
}

static sf_status write_figure(const sf_flow_field *ff, const double *u, const double *v,
                              const double *speed_contour, const double *shown, const char *dir,
                              sf_plotter *plotter, sf_error *err) {
  const int nx = ff->nx, ny = ff->ny, n = ff->nlines;
  sf_vfield2 field = {nx, ny, 0.0, 0.0, ff->dx, ff->dy, u, v};
  sf_polyline *lines = calloc((size_t)n, sizeof *lines);
  if (!lines) return sf_error_set(err, SF_ERR_NOMEM, "streamlines: out of memory");
  for (int k = 0; k < n; k++) sf_polyline_init(&lines[k]);
  sf_streamline_options opt = sf_streamline_default_options(&field);
  opt.backward = true;
  opt.min_speed = ff->stagnant_threshold;
  opt.max_steps = 400 * (nx + ny);
  sf_status st = sf_streamlines_from_line(&field, ff->seed_x, ff->seed_y0, ff->seed_x, ff->seed_y1,
                                          n, &opt, lines, err);
  sf_polyline *contour = NULL;
  int ncontour = 0;
  if (st == SF_OK)
    st = sf_speed_contour(speed_contour, nx, ny, 0.0, 0.0, ff->dx, ff->dy, ff->stagnant_threshold,
                          &contour, &ncontour, err);
  double *sx = NULL, *sy = NULL, *cx = NULL, *cy = NULL;
  size_t ns = 0, nc = 0;
  if (st == SF_OK) st = append_lines(lines, n, &sx, &sy, &ns, err);
  if (st == SF_OK && ncontour > 0) st = append_lines(contour, ncontour, &cx, &cy, &nc, err);
  if (st == SF_OK) {
    sf_heatmap map = {shown, nx, ny, 0.0, 0.0, ff->dx, ff->dy, "mean speed of the grains (m/s)",
                      false};
    sf_series series[2] = {
        {"streamlines", sx, sy, NULL, ns, SF_SERIES_LINES},
        {"stagnant limit (1% of outlet speed)", cx, cy, NULL, nc, SF_SERIES_LINES}};
    const double L = nx * ff->dx, H = ny * ff->dy;
    char title[128];
    const double shown_h =
        sf_flow_field_view_title(title, sizeof title, "mean speed over the steady window", L, H);
    /* the key below the map (figure.h), the canvas sized from the shown aspect */
    const sf_figure fig = {.title = title,
                           .xlabel = "x (m)",
                           .ylabel = "y (m)",
                           .equal_axes = true,
                           .xmin = 0.0,
                           .xmax = L,
                           .ymin = 0.0,
                           .ymax = shown_h,
                           .series = series,
                           .nseries = nc > 0 ? 2 : 1,
                           .heatmap = &map};
    char fdir[SF_PATH_MAX], path[SF_PATH_MAX];
    st = sf_rundir_subdir(dir, "figures", fdir, sizeof fdir, err);
    if (st == SF_OK) st = sf_path_join(path, sizeof path, fdir, "speed_streamlines.png", err);
    if (st == SF_OK) st = sf_figure_write(plotter, &fig, path, err);
  }
  for (int k = 0; k < n; k++) sf_polyline_free(&lines[k]);
  for (int k = 0; k < ncontour; k++) sf_polyline_free(&contour[k]);
  free(lines);
  free(contour);
  free(sx);
  free(sy);
  free(cx);
  free(cy);
  return st;
}

double sf_flow_field_view_title(char *title, size_t n, const char *what, double L, double H) {
  const double shown = sf_flow_field_view_height(L, H);
  if (shown < H)
    snprintf(title, n, "%s (bottom %.3g m of %.3g m)", what, shown, H);
  else
    snprintf(title, n, "%s", what);
  return shown;
}

sf_status sf_flow_field_write(const sf_flow_field *ff, const char *dir, sf_plotter *plotter,
                              sf_error *err) {
  if (ff->nx <= 0 || ff->ny <= 0 || !(ff->dx > 0.0) || !(ff->dy > 0.0) || ff->nlines <= 0 ||
      !(ff->stagnant_threshold > 0.0))
    return sf_error_set(err, SF_ERR_INPUT,
                        "flow field: empty grid, no streamlines or no threshold");
  const size_t ncells = (size_t)ff->nx * (size_t)ff->ny;
  double *u = malloc(4 * ncells * sizeof(double));
  if (!u) return sf_error_set(err, SF_ERR_NOMEM, "flow field: out of memory");
  double *v = u + ncells, *speed_contour = v + ncells, *shown = speed_contour + ncells;
  for (size_t q = 0; q < ncells; q++) {
    bool grains = ff->fraction[q] >= ff->fraction_min;
    u[q] = grains ? ff->u[q] : 0.0;
    v[q] = grains ? ff->v[q] : 0.0;
    /* empty space is not stagnant grains: above the level, so the contour stays in the grains */
    speed_contour[q] = grains ? ff->speed[q] : 2.0 * ff->stagnant_threshold;
    /* the figure shows the grains only (NaN: not drawn) */
    shown[q] = grains ? ff->speed[q] : NAN;
  }
  sf_status st = write_stagnant_csv(ff, speed_contour, dir, err);
  if (st == SF_OK && plotter) st = write_figure(ff, u, v, speed_contour, shown, dir, plotter, err);
  free(u);
  return st;
}
