/* continuum_results.c — the end of a continuum run: steady window, outlet profiles, mean
 * fields, streamlines and the stagnant zone, figures and summary.json (docs/outputs.md).
 *
 *   * Steady window: sf_steady_window (steady.h, default options) on the cumulative orifice
 *     outflow m(t) of flow.csv; Q is its slope over the window with the batch-means
 *     standard error. No window: status "no steady discharge: <reason>", no numbers.
 *   * Window averages: the intervals of the per-interval integrals whose midpoint lies in
 *     the steady window are combined (diagnostics.h); the span actually averaged is
 *     reported as averaging_window.
 *   * Outlet profiles on x = L: u the projected face velocity, v and phi = f the values of
 *     the last column of cells (equal to the face values under the orifice's zero normal
 *     gradient), speed the time average of |u| (not the speed of the mean); y/R measured
 *     from the orifice centre y0 + D/2, R = D/2, output.outlet_bins equal bins over
 *     [-1, 1], each the exact overlap-weighted average of the faces. u_mean, v_mean,
 *     phi_mean are plain averages over the opening; speed_center and theta_center_deg =
 *     atan2(u, -v) (0: straight down, 90: horizontal) come from the mean velocity
 *     interpolated linearly between face centres at the orifice centre.
 *   * Mean fields over the window (u, v, f per cell), speed of the mean velocity;
 *     streamlines traced backwards from the orifice (RK4 in arclength, streamline.h) through
 *     the grains (cells with mean f < 1/2 are light fluid: velocity masked to 0 there);
 *     stagnant zone: mean speed below 1 % of the mean outlet speed (the opening's average of
 *     the speed profile), drawn as the contour of that level inside the grains, and the
 *     stagnant floor height per column in stagnant.csv. The mean fields are also written to
 *     fields/mean.vti for ParaView. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/rundir.h"
#include "io/summary.h"
#include "run/continuum_run.h"
#include "run/flow_field.h"
#include "siloflow/figure.h"
#include "siloflow/stag.h"
#include "siloflow/steady.h"

enum { SF_CR_STREAMLINES = 14, SF_CR_SURFACES_DRAWN = 12 };

typedef struct results {
  sf_steady_result steady;
  bool averaged;               /* window averages exist */
  double used_start, used_end; /* s */
  /* outlet (SI), per bin */
  int nbins;
  double *y_over_R, *phi, *u, *v, *speed;
  double u_mean, v_mean, phi_mean, speed_mean, speed_center, theta_center_deg;
  /* mean fields (SI), nx * ny */
  double *mu, *mv, *mf, *mspeed;
  double stagnant_threshold; /* m/s */
} results;

static void results_free(results *res) {
  free(res->y_over_R);
  free(res->mu);
  memset(res, 0, sizeof *res);
}

static sf_status outlet_profiles(const sf_cr *r, results *res, sf_error *err) {
  res->u_mean = res->v_mean = res->phi_mean = res->speed_mean = NAN;
  res->speed_center = res->theta_center_deg = NAN;
  if (!r->outlet || !res->steady.found) return SF_OK;
  size_t nof = (size_t)r->nof;
  double *mean = malloc(SF_CR_OUT_COUNT * nof * sizeof(double));
  double *col = malloc(nof * sizeof(double));
  int nbins = r->c->output.outlet_bins;
  res->y_over_R = malloc(5 * (size_t)nbins * sizeof(double));
  if (!mean || !col || !res->y_over_R) {
    free(mean);
    free(col);
    return sf_error_set(err, SF_ERR_NOMEM, "outlet profiles: out of memory");
  }
  res->nbins = nbins;
  res->phi = res->y_over_R + nbins;
  res->u = res->phi + nbins;
  res->v = res->u + nbins;
  res->speed = res->v + nbins;
  double t0 = res->steady.t_start / r->sc.time, t1 = res->steady.t_end / r->sc.time;
  if (!sf_window_acc_mean(r->outlet, t0, t1, mean, NULL, NULL)) {
    free(mean);
    free(col);
    res->nbins = 0;
    return SF_OK;
  }
  const sf_orifice *o = &r->p.silo.orifice;
  double a = o->y0, b = o->y0 + o->D, R = 0.5 * o->D;
  double yc = a + R, y_first = r->j_lo * r->h;
  double *dest[SF_CR_OUT_COUNT] = {res->phi, res->u, res->v, res->speed};
  double *means[SF_CR_OUT_COUNT] = {&res->phi_mean, &res->u_mean, &res->v_mean, &res->speed_mean};
  const double scale[SF_CR_OUT_COUNT] = {1.0, r->sc.velocity, r->sc.velocity, r->sc.velocity};
  double centre[SF_CR_OUT_COUNT];
  for (int q = 0; q < SF_CR_OUT_COUNT; q++) {
    for (size_t k = 0; k < nof; k++) col[k] = mean[k * SF_CR_OUT_COUNT + (size_t)q] * scale[q];
    sf_profile_rebin(col, r->nof, y_first, r->h, a, b, nbins, dest[q]);
    *means[q] = sf_profile_mean(col, r->nof, y_first, r->h, a, b);
    centre[q] = sf_profile_interpolate(col, r->nof, y_first, r->h, yc);
  }
  sf_geometry_outlet_bins(nbins, res->y_over_R);
  res->speed_center = hypot(centre[SF_CR_OUT_U], centre[SF_CR_OUT_V]);
  res->theta_center_deg = sf_flow_angle_from_vertical_deg(centre[SF_CR_OUT_U], centre[SF_CR_OUT_V]);
  free(mean);
  free(col);
  return SF_OK;
}

static sf_status mean_fields(const sf_cr *r, results *res, sf_error *err) {
  if (!res->steady.found) return SF_OK;
  size_t ncells = (size_t)r->nx * (size_t)r->ny;
  double *mean = malloc(SF_CR_MEAN_COUNT * ncells * sizeof(double));
  res->mu = malloc(4 * ncells * sizeof(double));
  if (!mean || !res->mu) {
    free(mean);
    return sf_error_set(err, SF_ERR_NOMEM, "mean fields: out of memory");
  }
  res->mv = res->mu + ncells;
  res->mf = res->mv + ncells;
  res->mspeed = res->mf + ncells;
  double t0 = res->steady.t_start / r->sc.time, t1 = res->steady.t_end / r->sc.time;
  double a = 0, b = 0;
  res->averaged = sf_window_acc_mean(r->fields, t0, t1, mean, &a, &b);
  res->used_start = a * r->sc.time;
  res->used_end = b * r->sc.time;
  for (size_t q = 0; res->averaged && q < ncells; q++) {
    res->mu[q] = mean[q * SF_CR_MEAN_COUNT + SF_CR_MEAN_U] * r->sc.velocity;
    res->mv[q] = mean[q * SF_CR_MEAN_COUNT + SF_CR_MEAN_V] * r->sc.velocity;
    res->mf[q] = mean[q * SF_CR_MEAN_COUNT + SF_CR_MEAN_F];
    res->mspeed[q] = hypot(res->mu[q], res->mv[q]);
  }
  free(mean);
  res->stagnant_threshold = 0.01 * res->speed_mean;
  return SF_OK;
}

static sf_status write_outlet_csv(const sf_cr *r, const results *res, sf_error *err) {
  char path[SF_PATH_MAX];
  sf_csv *csv = NULL;
  sf_status st = sf_path_join(path, sizeof path, r->env->dir, "outlet.csv", err);
  if (st == SF_OK) st = sf_csv_open(&csv, path, "y_over_R,phi,u,v,speed", SF_CSV_CREATE, err);
  for (int m = 0; st == SF_OK && m < res->nbins; m++) {
    double row[5] = {res->y_over_R[m], res->phi[m], res->u[m], res->v[m], res->speed[m]};
    st = sf_csv_write_row(csv, row, 5, err);
  }
  sf_status cs = sf_csv_close(&csv, st == SF_OK ? err : NULL);
  return st == SF_OK ? cs : st;
}

static sf_status figure_path(const sf_cr *r, const char *name, char *path, sf_error *err) {
  char dir[SF_PATH_MAX];
  sf_status st = sf_rundir_subdir(r->env->dir, "figures", dir, sizeof dir, err);
  if (st == SF_OK) st = sf_path_join(path, SF_PATH_MAX, dir, name, err);
  return st;
}

/* Mean speed field with streamlines and the stagnant limit, stagnant.csv (flow_field.h);
 * fields/mean.vti. */
static sf_status field_outputs(const sf_cr *r, const results *res, sf_plotter *plotter,
                               sf_error *err) {
  if (!res->averaged || !(res->stagnant_threshold > 0)) return SF_OK;
  const int nx = r->nx, ny = r->ny;
  const double hs = r->h * r->sc.length, Ls = r->sc.length;
  const sf_flow_field ff = {.nx = nx,
                            .ny = ny,
                            .dx = hs,
                            .dy = hs,
                            .u = res->mu,
                            .v = res->mv,
                            .speed = res->mspeed,
                            .fraction = res->mf,
                            .fraction_min = sf_flow_field_fraction_min(false, NAN),
                            .seed_x = (nx - 0.5) * hs,
                            .seed_y0 = r->p.silo.orifice.y0 * Ls,
                            .seed_y1 = (r->p.silo.orifice.y0 + r->p.silo.orifice.D) * Ls,
                            .nlines = SF_CR_STREAMLINES,
                            .stagnant_threshold = res->stagnant_threshold};
  sf_status st = sf_flow_field_write(&ff, r->env->dir, plotter, err);
  if (st == SF_OK) {
    char dir[SF_PATH_MAX], path[SF_PATH_MAX];
    const sf_vtk_field f[5] = {{"velocity", 2, {res->mu, res->mv, NULL}},
                               {"u", 1, {res->mu, NULL, NULL}},
                               {"v", 1, {res->mv, NULL, NULL}},
                               {"f", 1, {res->mf, NULL, NULL}},
                               {"speed", 1, {res->mspeed, NULL, NULL}}};
    sf_vtk_grid grid = {nx, ny, 0.0, 0.0, hs, hs};
    st = sf_rundir_subdir(r->env->dir, "fields", dir, sizeof dir, err);
    if (st == SF_OK) st = sf_path_join(path, sizeof path, dir, "mean.vti", err);
    if (st == SF_OK) st = sf_vtk_write_image(path, &grid, f, 5, SF_VTK_RAW, err);
  }
  return st;
}

static sf_status flow_figure(const sf_cr *r, const results *res, sf_plotter *plotter,
                             sf_error *err) {
  size_t n = r->flow.n;
  if (n < 2) return SF_OK;
  double *t = malloc(2 * n * sizeof(double));
  if (!t) return sf_error_set(err, SF_ERR_NOMEM, "figure: out of memory");
  double *q = t + n;
  for (size_t k = 0; k < n; k++) {
    t[k] = r->flow.values[4 * k];
    q[k] = r->flow.values[4 * k + 3];
  }
  const sf_steady_result *s = &res->steady;
  double qmax = 0;
  for (size_t k = 0; k < n; k++) qmax = fmax(qmax, q[k]);
  double mx[2] = {s->t_start, s->t_end}, my[2] = {s->rate, s->rate};
  double ax[2] = {s->t_start, s->t_start}, bx[2] = {s->t_end, s->t_end}, ey[2] = {0.0, 1.1 * qmax};
  sf_series series[4] = {{"Q_i(t)", t, q, NULL, n, SF_SERIES_LINES},
                         {"mean Q over the steady window", mx, my, NULL, 2, SF_SERIES_LINES},
                         {"window start", ax, ey, NULL, 2, SF_SERIES_LINES},
                         {"window end", bx, ey, NULL, 2, SF_SERIES_LINES}};
  sf_figure fig = {0};
  fig.title = s->found ? "instantaneous flow rate, steady mean and window"
                       : "instantaneous flow rate (no steady window)";
  fig.xlabel = "t (s)";
  fig.ylabel = r->c->model.dimension == SF_DIM_2D ? "Q_i (kg/(m s))" : "Q_i (kg/s)";
  fig.series = series;
  fig.nseries = s->found ? 4 : 1;
  char path[SF_PATH_MAX];
  sf_status st = figure_path(r, "flow_rate.png", path, err);
  if (st == SF_OK) st = sf_figure_write(plotter, &fig, path, err);
  free(t);
  return st;
}

static sf_status surface_figure(const sf_cr *r, sf_plotter *plotter, sf_error *err) {
  size_t n = r->surface.n;
  if (n == 0) return SF_OK;
  size_t step = (n + SF_CR_SURFACES_DRAWN - 1) / SF_CR_SURFACES_DRAWN;
  if (step == 0) step = 1;
  sf_series series[SF_CR_SURFACES_DRAWN + 1];
  char titles[SF_CR_SURFACES_DRAWN + 1][32];
  double *x = malloc((size_t)r->nx * sizeof(double));
  if (!x) return sf_error_set(err, SF_ERR_NOMEM, "figure: out of memory");
  for (int i = 0; i < r->nx; i++) x[i] = (i + 0.5) * r->h * r->sc.length;
  size_t ns = 0;
  for (size_t k = 0; k < n && ns <= SF_CR_SURFACES_DRAWN; k += step) {
    const double *row = r->surface.values + k * r->surface.width;
    snprintf(titles[ns], sizeof titles[ns], "t = %.3g s", row[0]);
    series[ns] = (sf_series){titles[ns], x, row + 1, NULL, (size_t)r->nx, SF_SERIES_LINES};
    ns++;
  }
  sf_figure fig = {0};
  fig.title = "free surface";
  fig.xlabel = "x (m)";
  fig.ylabel = "h (m)";
  fig.series = series;
  fig.nseries = ns;
  char path[SF_PATH_MAX];
  sf_status st = figure_path(r, "surfaces.png", path, err);
  if (st == SF_OK) st = sf_figure_write(plotter, &fig, path, err);
  free(x);
  return st;
}

static sf_status outlet_figure(const sf_cr *r, const results *res, sf_plotter *plotter,
                               sf_error *err) {
  if (res->nbins == 0) return SF_OK;
  size_t n = (size_t)res->nbins;
  sf_series series[4] = {{"u (m/s)", res->y_over_R, res->u, NULL, n, SF_SERIES_LINESPOINTS},
                         {"v (m/s)", res->y_over_R, res->v, NULL, n, SF_SERIES_LINESPOINTS},
                         {"|u| (m/s)", res->y_over_R, res->speed, NULL, n, SF_SERIES_LINESPOINTS},
                         {"phi", res->y_over_R, res->phi, NULL, n, SF_SERIES_LINESPOINTS}};
  sf_figure fig = {0};
  fig.title = "outlet profiles (mean over the steady window)";
  fig.xlabel = "y / R (from the orifice centre)";
  fig.ylabel = "velocity (m/s), phi";
  fig.series = series;
  fig.nseries = 4;
  char path[SF_PATH_MAX];
  sf_status st = figure_path(r, "outlet_profiles.png", path, err);
  if (st == SF_OK) st = sf_figure_write(plotter, &fig, path, err);
  return st;
}

static sf_status write_summary(const sf_cr *r, const results *res, double wall_seconds,
                               sf_error *err) {
  const sf_case *c = r->c;
  cJSON *j = cJSON_CreateObject();
  if (!j) return sf_error_set(err, SF_ERR_NOMEM, "summary: out of memory");
  const sf_steady_result *s = &res->steady;
  sf_status st = sf_summary_add_case(j, c);
  if (st == SF_OK)
    st = sf_summary_add_flow(j, c, c->material.phi_b, s->found, s->rate, s->rate_stderr, s->t_start,
                             s->t_end);
  double window[2] = {res->averaged ? res->used_start : NAN, res->averaged ? res->used_end : NAN};
  double steps = r->solver ? (double)sf_continuum_steps(r->solver) : (double)r->steps;
  double solves = r->mg_solves_steps > 0 ? r->mg_solves_steps : NAN;
  if (st == SF_OK) st = sf_json_set_number(j, "u_mean", res->u_mean);
  if (st == SF_OK) st = sf_json_set_number(j, "v_mean", res->v_mean);
  if (st == SF_OK) st = sf_json_set_number(j, "phi_mean", res->phi_mean);
  if (st == SF_OK) st = sf_json_set_number(j, "speed_mean", res->speed_mean);
  if (st == SF_OK) st = sf_json_set_number(j, "speed_center", res->speed_center);
  if (st == SF_OK) st = sf_json_set_number(j, "theta_center_deg", res->theta_center_deg);
  if (st == SF_OK) st = sf_json_set_numbers(j, "averaging_window", window, 2);
  if (st == SF_OK)
    st = sf_json_set_number(j, "stagnant_threshold", res->averaged ? res->stagnant_threshold : NAN);
  if (st == SF_OK) st = sf_json_set_int(j, "steps", (int64_t)steps);
  if (st == SF_OK) st = sf_json_set_int(j, "cells", (int64_t)r->nx * r->ny);
  if (st == SF_OK) st = sf_json_set_int(j, "cells_across", r->nx);
  if (st == SF_OK) st = sf_json_set_number(j, "t_end", c->numerics.t_end);
  if (st == SF_OK) st = sf_json_set_number(j, "wall_seconds", wall_seconds);
  if (st == SF_OK)
    st = sf_json_set_number(j, "mg_cycles_viscous_mean", r->mg_viscous_cycles / solves);
  if (st == SF_OK)
    st = sf_json_set_number(j, "mg_cycles_pressure_mean", r->mg_pressure_cycles / solves);
  if (st == SF_OK)
    st = sf_json_set_number(j, "mg_cycles_mean",
                            (r->mg_viscous_cycles + r->mg_pressure_cycles) / (2 * solves));
  if (st == SF_OK) st = sf_json_set_number(j, "balance_drift", r->balance.max_drift);
  if (st == SF_OK) st = sf_json_set_number(j, "outflow_total", r->balance.out_orifice * r->sc.mass);
  if (st == SF_OK) st = sf_json_set_number(j, "inside_initial", r->balance.inside0 * r->sc.mass);
  char status[256];
  if (s->found)
    snprintf(status, sizeof status, "ok");
  else
    snprintf(status, sizeof status, "no steady discharge: %s",
             s->reason[0] ? s->reason : "no window found");
  if (st == SF_OK)
    st = sf_summary_add_state_hash(j,
                                   r->solver ? sf_continuum_state_hash(r->solver) : r->state_hash);
  if (st == SF_OK && r->engine) st = sf_json_set_string(j, "engine", r->engine);
  if (st == SF_OK && r->engine) st = sf_json_set_int(j, "ranks", sf_parallel_size());
  if (st == SF_OK) st = sf_json_set_string(j, "status", status);
  if (st != SF_OK) {
    cJSON_Delete(j);
    return sf_error_set(err, st, "summary: cannot build the JSON object");
  }
  char path[SF_PATH_MAX];
  st = sf_path_join(path, sizeof path, r->env->dir, "summary.json", err);
  if (st == SF_OK) st = sf_json_write_file(j, path, err);
  cJSON_Delete(j);
  return st;
}

sf_status sf_cr_write_results(sf_cr *r, double wall_seconds, sf_error *err) {
  results res;
  memset(&res, 0, sizeof res);
  size_t n = r->flow.n;
  double *t = malloc((n ? n : 1) * 2 * sizeof(double));
  if (!t) return sf_error_set(err, SF_ERR_NOMEM, "results: out of memory");
  double *m = t + n;
  for (size_t k = 0; k < n; k++) {
    t[k] = r->flow.values[4 * k];
    m[k] = r->flow.values[4 * k + 2];
  }
  sf_status st = SF_OK;
  if (n >= 2) {
    /* The continuum rate is a smooth, noise-free signal: a batch that deviates by more than
     * 2 % from the window's rate is start-up or drainage, not fluctuation (the default 15 %
     * is sized for the noisy discrete series). See docs/analysis.md. */
    sf_steady_options opt = sf_steady_default_options();
    opt.tolerance = 0.02;
    st = sf_steady_window(t, m, n, &opt, &res.steady, err);
  } else {
    res.steady.found = false;
    snprintf(res.steady.reason, sizeof res.steady.reason, "fewer than 2 samples");
  }
  free(t);
  if (st != SF_OK) return st;
  if (res.steady.found)
    sf_log_info(r->env->log, "steady window [%.4g, %.4g] s: Q = %.6g +- %.2g %s",
                res.steady.t_start, res.steady.t_end, res.steady.rate, res.steady.rate_stderr,
                r->c->model.dimension == SF_DIM_2D ? "kg/(m s)" : "kg/s");
  st = outlet_profiles(r, &res, err);
  if (st == SF_OK) st = mean_fields(r, &res, err);
  if (st == SF_OK) st = write_outlet_csv(r, &res, err);
  sf_plotter *plotter = NULL;
  if (st == SF_OK && r->c->output.figures) plotter = sf_plotter_create(r->env->log);
  if (st == SF_OK) st = field_outputs(r, &res, plotter, err);
  if (st == SF_OK && plotter) st = flow_figure(r, &res, plotter, err);
  if (st == SF_OK && plotter) st = surface_figure(r, plotter, err);
  if (st == SF_OK && plotter) st = outlet_figure(r, &res, plotter, err);
  sf_plotter_destroy(&plotter);
  if (st == SF_OK) st = write_summary(r, &res, wall_seconds, err);
  /* No success without a result (docs/outputs.md): every output is kept, the summary's
   * status gives the reason, and the run ends with SF_ERR_NO_RESULT (exit status 3). */
  if (st == SF_OK && !res.steady.found)
    st = sf_error_set(err, SF_ERR_NO_RESULT,
                      "no steady discharge: %s; no flow rate (summary.json status says so, the "
                      "outputs are kept in %s; a longer numerics.t_end may reach one)",
                      res.steady.reason[0] ? res.steady.reason : "no window found", r->env->dir);
  results_free(&res);
  return st;
}
