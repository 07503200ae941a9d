/* run_rows.h — the flow rows that both discrete drivers keep in memory (and in their
 * checkpoints): flow.csv written again from them, and the steady window of their cumulative
 * outflow.
 *
 * A row is `cols` doubles; a driver keeps its rows in one array so that a checkpoint stores them
 * as one dataset and --resume rewrites the CSV byte for byte. */
#ifndef SF_RUN_RUN_ROWS_H
#define SF_RUN_RUN_ROWS_H

#include <stdint.h>

#include "siloflow/csv.h"
#include "siloflow/status.h"
#include "siloflow/steady.h"

/* Creates dir/name with header and writes rows[0 .. nrows) of cols values (a new run: none;
 * --resume: those of the checkpoint); *csv stays open for the next rows. */
sf_status sf_run_rows_rewrite(const char *dir, const char *name, const char *header,
                              const double *rows, int64_t nrows, int cols, sf_csv **csv,
                              sf_error *err);

/* The steady window (steady.h, default options) of the cumulative outflow in column out_col
 * against the time in column t_col of the rows; with fewer than 2 rows, not found, reason
 * "fewer than 2 flow samples". */
sf_status sf_run_rows_steady(const double *rows, int64_t nrows, int cols, int t_col, int out_col,
                             sf_steady_result *result, sf_error *err);

/* ---- Free-surface profiles (surface.csv of both discrete drivers) ---- */

enum { SF_SURFACE_COLS = 7 };
extern const char *const sf_surface_header; /* "t,x,h,h_fill,x_over_d,h_over_d,h_fill_over_d" */

/* Appends the profile at time t to rows (one row per strip i, centre x0 + (i + 1/2) dx: t, x,
 * top[i], fill[i], and x, top, fill over d) and writes those rows to csv. SF_ERR_NUMERIC when
 * they would pass cap rows (more profiles than the driver planned). */
sf_status sf_run_rows_surface(double t, int nx, double x0, double dx, double d, const double *top,
                              const double *fill, double *rows, int64_t *nrows, int64_t cap,
                              sf_csv *csv, sf_error *err);

#endif
