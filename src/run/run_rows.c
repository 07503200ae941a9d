/* run_rows.c — flow rows: the CSV written again, the steady window (run_rows.h). */
#include "run/run_rows.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/rundir.h"

sf_status sf_run_rows_rewrite(const char *dir, const char *name, const char *header,
                              const double *rows, int64_t nrows, int cols, sf_csv **csv,
                              sf_error *err) {
  char path[SF_PATH_MAX];
  sf_status s = sf_path_join(path, sizeof path, dir, name, err);
  if (s == SF_OK) s = sf_csv_open(csv, path, header, SF_CSV_CREATE, err);
  for (int64_t k = 0; k < nrows && s == SF_OK; k++)
    s = sf_csv_write_row(*csv, rows + k * cols, (size_t)cols, err);
  return s;
}

sf_status sf_run_rows_steady(const double *rows, int64_t nrows, int cols, int t_col, int out_col,
                             sf_steady_result *result, sf_error *err) {
  memset(result, 0, sizeof *result);
  snprintf(result->reason, sizeof result->reason, "fewer than 2 flow samples");
  if (nrows < 2) return SF_OK;
  double *t = malloc((size_t)nrows * sizeof(double)), *out = malloc((size_t)nrows * sizeof(double));
  if (!t || !out) {
    free(t);
    free(out);
    return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  }
  for (int64_t k = 0; k < nrows; k++) {
    t[k] = rows[k * cols + t_col];
    out[k] = rows[k * cols + out_col];
  }
  sf_steady_options so = sf_steady_default_options();
  sf_status s = sf_steady_window(t, out, (size_t)nrows, &so, result, err);
  free(t);
  free(out);
  return s;
}

const char *const sf_surface_header = "t,x,h,h_fill,x_over_d,h_over_d,h_fill_over_d";

sf_status sf_run_rows_surface(double t, int nx, double x0, double dx, double d, const double *top,
                              const double *fill, double *rows, int64_t *nrows, int64_t cap,
                              sf_csv *csv, sf_error *err) {
  if (*nrows + nx > cap)
    return sf_error_set(err, SF_ERR_NUMERIC, "surface.csv: more profiles than planned");
  sf_status s = SF_OK;
  for (int i = 0; i < nx && s == SF_OK; i++) {
    double *row = rows + *nrows * SF_SURFACE_COLS;
    const double x = x0 + (i + 0.5) * dx;
    row[0] = t;
    row[1] = x;
    row[2] = top[i];
    row[3] = fill[i];
    row[4] = x / d;
    row[5] = top[i] / d;
    row[6] = fill[i] / d;
    (*nrows)++;
    s = sf_csv_write_row(csv, row, SF_SURFACE_COLS, err);
  }
  return s;
}
