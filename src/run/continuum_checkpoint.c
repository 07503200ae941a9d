/* continuum_checkpoint.c — what the continuum drivers of both engines (run_continuum.c on the
 * collocated grid, run_stag.c on the staggered one) share: the scales from solver units to SI,
 * the driver's part of checkpoint.h5 (the output schedule, the volume balance, the flow and
 * surface series, the window accumulators), the writers of flow.csv, surface.csv and
 * fields.pvd (opened and closed), and the testing hook SILOFLOW_STOP_AFTER_STEPS (continuum_run.h).
 */
#define _POSIX_C_SOURCE 200809L
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/rundir.h"
#include "run/continuum_run.h"

void sf_cr_set_scales(sf_cr *r) {
  const sf_case *c = r->c;
  /* the mu(I) fluid's bulk density: grain density times packing fraction (docs/model.md §2;
   * phi_b = 1 gives rho_p itself, bit for bit) */
  double L = c->geometry.L, g = c->geometry.g, rho = c->material.rho_p * c->material.phi_b;
  r->sc.length = L;
  r->sc.time = sqrt(L / g);
  r->sc.velocity = sqrt(g * L);
  r->sc.pressure = rho * g * L;
  r->sc.viscosity = rho * sqrt(g) * pow(L, 1.5);
  r->sc.mass = rho * L * L * (c->model.dimension == SF_DIM_2D ? 1.0 : c->geometry.W);
  r->t_end = c->numerics.t_end / r->sc.time;
}

long sf_cr_stop_after_steps(void) {
  const char *text = getenv("SILOFLOW_STOP_AFTER_STEPS");
  if (!text || !*text) return -1;
  char *end = NULL;
  long n = strtol(text, &end, 10);
  return (end && *end == '\0' && n > 0) ? n : -1;
}

sf_status sf_cr_checkpoint_put(sf_checkpoint_writer *w, const sf_cr *r, const char *format,
                               double wall_seconds, sf_error *err) {
  const double balance[6] = {r->balance.inside0,        r->balance.out_orifice,
                             r->balance.out_boundary,   r->balance.dilation,
                             r->balance.last_imbalance, r->balance.max_drift};
  const double mg[3] = {r->mg_viscous_cycles, r->mg_pressure_cycles, r->mg_solves_steps};
  sf_status st = sf_checkpoint_set_string(w, "format", format, err);
  if (st == SF_OK) st = sf_checkpoint_set_int64(w, "nx", r->nx, err);
  if (st == SF_OK) st = sf_checkpoint_set_int64(w, "ny", r->ny, err);
  if (st == SF_OK) st = sf_checkpoint_set_int64(w, "field_index", r->field_index, err);
  if (st == SF_OK) st = sf_checkpoint_set_int64(w, "surface_index", r->surface_index, err);
  if (st == SF_OK) st = sf_checkpoint_set_double(w, "wall_seconds", wall_seconds, err);
  if (st == SF_OK) st = sf_checkpoint_set_double(w, "dt_last", r->dt_last, err);
  if (st == SF_OK) st = sf_checkpoint_set_double(w, "t_end", r->c->numerics.t_end, err);
  if (st == SF_OK) st = sf_checkpoint_write_double(w, "driver/balance", balance, 6, err);
  if (st == SF_OK) st = sf_checkpoint_write_double(w, "driver/mg", mg, 3, err);
  if (st == SF_OK)
    st = sf_checkpoint_write_double(w, "driver/flow", r->flow.values, r->flow.n * r->flow.width,
                                    err);
  if (st == SF_OK)
    st = sf_checkpoint_write_double(w, "driver/surface", r->surface.values,
                                    r->surface.n * r->surface.width, err);
  if (st == SF_OK && r->outlet)
    st = sf_checkpoint_write_double(w, "driver/outlet_sums", r->outlet->sums,
                                    (size_t)r->outlet->intervals * r->outlet->width, err);
  if (st == SF_OK && r->outlet)
    st = sf_checkpoint_write_double(w, "driver/outlet_covered", r->outlet->covered,
                                    (size_t)r->outlet->intervals, err);
  if (st == SF_OK)
    st = sf_checkpoint_write_double(w, "driver/field_sums", r->fields->sums,
                                    (size_t)r->fields->intervals * r->fields->width, err);
  if (st == SF_OK)
    st = sf_checkpoint_write_double(w, "driver/field_covered", r->fields->covered,
                                    (size_t)r->fields->intervals, err);
  return st;
}

static sf_status read_rows(sf_checkpoint_reader *cr, const char *name, sf_cr_series *s,
                           sf_error *err) {
  size_t n = 0;
  sf_status st = sf_checkpoint_length(cr, name, &n, err);
  if (st != SF_OK) return st;
  if (n % s->width != 0)
    return sf_error_set(err, SF_ERR_INPUT, "checkpoint: %s holds %zu values, not rows of %zu", name,
                        n, s->width);
  s->n = 0;
  s->capacity = n / s->width + 1024;
  s->values = malloc(s->capacity * s->width * sizeof(double));
  if (!s->values) return sf_error_set(err, SF_ERR_NOMEM, "checkpoint: cannot allocate %s", name);
  st = sf_checkpoint_read_double(cr, name, s->values, n, err);
  if (st == SF_OK) s->n = n / s->width;
  return st;
}

/* Reads an accumulator's sums and coverage. The checkpoint's accumulator spans [0, t1_old]
 * in n1 intervals; a run extended to a later t_end (t1_old < acc->t1) gets one of intervals
 * 2^k times as wide over [0, n2 w] >= [0, t_end], at most n1 of them, the old intervals
 * merged into them exactly (sums and coverage add), so nothing accumulated is lost. */
static sf_status read_acc(sf_checkpoint_reader *cr, const char *sums_name, const char *covered_name,
                          sf_window_acc **acc, double t1_old, sf_error *err) {
  sf_window_acc *a = *acc;
  if (t1_old == a->t1) {
    sf_status st =
        sf_checkpoint_read_double(cr, sums_name, a->sums, (size_t)a->intervals * a->width, err);
    if (st == SF_OK)
      st = sf_checkpoint_read_double(cr, covered_name, a->covered, (size_t)a->intervals, err);
    return st;
  }
  size_t n1 = 0;
  sf_status st = sf_checkpoint_length(cr, covered_name, &n1, err);
  if (st != SF_OK) return st;
  if (n1 < 1 || n1 > (size_t)INT_MAX / 2 || !(t1_old > 0) || !(a->t1 > t1_old))
    return sf_error_set(err, SF_ERR_INPUT,
                        "checkpoint: %s of %zu intervals over [0, %g] cannot be extended",
                        covered_name, n1, t1_old);
  double *sums = malloc(n1 * a->width * sizeof(double)), *covered = malloc(n1 * sizeof(double));
  if (!sums || !covered)
    st = sf_error_set(err, SF_ERR_NOMEM, "checkpoint: cannot allocate %s", sums_name);
  if (st == SF_OK) st = sf_checkpoint_read_double(cr, sums_name, sums, n1 * a->width, err);
  if (st == SF_OK) st = sf_checkpoint_read_double(cr, covered_name, covered, n1, err);
  double w1 = t1_old / (double)n1;
  size_t m = 1, n2 = n1;
  for (; st == SF_OK; m *= 2) {
    n2 = (size_t)ceil(a->t1 / (w1 * (double)m) * (1.0 - 1e-12));
    if (n2 <= n1) break;
  }
  if (n2 < (n1 + m - 1) / m) n2 = (n1 + m - 1) / m; /* every old interval has a home */
  sf_window_acc *b = NULL;
  if (st == SF_OK)
    st = sf_window_acc_create(&b, (int)n2, 0.0, (double)n2 * w1 * (double)m, a->width, err);
  if (st == SF_OK) {
    for (size_t i = 0; i < n1; i++) {
      size_t j = i / m;
      for (size_t c = 0; c < a->width; c++) b->sums[j * a->width + c] += sums[i * a->width + c];
      b->covered[j] += covered[i];
    }
    sf_window_acc_destroy(acc);
    *acc = b;
  }
  free(sums);
  free(covered);
  return st;
}

sf_status sf_cr_checkpoint_get(sf_checkpoint_reader *cr, sf_cr *r, const char *path,
                               const char *format, sf_cr_load_fn load_solver, void *solver_ctx,
                               sf_error *err) {
  int64_t nx = 0, ny = 0, field_index = 0, surface_index = 0;
  double balance[6], mg[3];
  char found[64];
  sf_status st = sf_checkpoint_get_string(cr, "format", found, sizeof found, err);
  if (st == SF_OK && strcmp(found, format) != 0)
    st = sf_error_set(err, SF_ERR_INPUT, "%s is a '%s' checkpoint, not a continuum run's (%s)",
                      path, found, format);
  if (st == SF_OK) st = sf_checkpoint_get_int64(cr, "nx", &nx, err);
  if (st == SF_OK) st = sf_checkpoint_get_int64(cr, "ny", &ny, err);
  if (st == SF_OK && (nx != r->nx || ny != r->ny))
    st = sf_error_set(err, SF_ERR_INPUT, "%s holds a %lld x %lld grid, the case gives %d x %d",
                      path, (long long)nx, (long long)ny, r->nx, r->ny);
  if (st == SF_OK) st = sf_checkpoint_get_int64(cr, "field_index", &field_index, err);
  if (st == SF_OK) st = sf_checkpoint_get_int64(cr, "surface_index", &surface_index, err);
  if (st == SF_OK) st = sf_checkpoint_get_double(cr, "wall_seconds", &r->wall_before, err);
  if (st == SF_OK) st = sf_checkpoint_get_double(cr, "dt_last", &r->dt_last, err);
  /* the t_end the checkpoint's run was going to (absent from older checkpoints: the t_end
   * of the run's case.ini, which an extension replaced); a later one in the case extends
   * the run */
  const double t_end_was = r->env->resumed_t_end > 0 ? r->env->resumed_t_end : r->c->numerics.t_end;
  double t_end_ck = t_end_was;
  if (st == SF_OK && sf_checkpoint_get_double(cr, "t_end", &t_end_ck, NULL) != SF_OK)
    t_end_ck = t_end_was;
  const bool shortened = st == SF_OK && !(t_end_ck <= r->c->numerics.t_end);
  if (shortened)
    st =
        sf_error_set(err, SF_ERR_INPUT,
                     "numerics.t_end = %g s is before the t_end of the run in %s (%g s); accepted: "
                     "numerics.t_end >= %g s (--resume can lengthen a run, not shorten it)",
                     r->c->numerics.t_end, path, t_end_ck, t_end_ck);
  const double t1_old = t_end_ck == r->c->numerics.t_end ? r->t_end : t_end_ck / r->sc.time;
  if (st == SF_OK) st = load_solver(cr, solver_ctx, err);
  if (st == SF_OK) st = sf_checkpoint_read_double(cr, "driver/balance", balance, 6, err);
  if (st == SF_OK) st = sf_checkpoint_read_double(cr, "driver/mg", mg, 3, err);
  if (st == SF_OK) st = read_rows(cr, "driver/flow", &r->flow, err);
  if (st == SF_OK) st = read_rows(cr, "driver/surface", &r->surface, err);
  if (st == SF_OK && r->outlet)
    st = read_acc(cr, "driver/outlet_sums", "driver/outlet_covered", &r->outlet, t1_old, err);
  if (st == SF_OK)
    st = read_acc(cr, "driver/field_sums", "driver/field_covered", &r->fields, t1_old, err);
  if (st == SF_OK && !(field_index >= 0 && field_index <= LONG_MAX && surface_index >= 0 &&
                       surface_index <= LONG_MAX && isfinite(r->wall_before) &&
                       r->wall_before >= 0.0 && isfinite(r->dt_last) && r->dt_last >= 0.0))
    st = sf_error_set(err, SF_ERR_IO,
                      "%s: field_index %lld, surface_index %lld, wall_seconds %g, dt_last %g: "
                      "out of range (corrupt checkpoint)",
                      path, (long long)field_index, (long long)surface_index, r->wall_before,
                      r->dt_last);
  for (int k = 0; st == SF_OK && k < 6; k++)
    if (!isfinite(balance[k]))
      st = sf_error_set(err, SF_ERR_IO,
                        "%s: driver/balance holds a non-finite value (corrupt checkpoint)", path);
  /* a checkpoint that does not fit this case, or whose values are out of range, is refused as
   * the file it is (exit 4, the file named), like one HDF5 cannot read */
  if (shortened) return st; /* the case's fault, not the file's */
  if (st == SF_ERR_INPUT && err) {
    if (strstr(err->message, path)) {
      err->status = SF_ERR_IO;
    } else {
      char inner[sizeof err->message];
      snprintf(inner, sizeof inner, "%s", err->message);
      sf_error_set(err, SF_ERR_IO, "%s: %s", path, inner);
    }
  }
  if (st == SF_ERR_INPUT) st = SF_ERR_IO;
  if (st != SF_OK) return st;
  r->balance.inside0 = balance[0];
  r->balance.out_orifice = balance[1];
  r->balance.out_boundary = balance[2];
  r->balance.dilation = balance[3];
  r->balance.last_imbalance = balance[4];
  r->balance.max_drift = balance[5];
  r->mg_viscous_cycles = mg[0];
  r->mg_pressure_cycles = mg[1];
  r->mg_solves_steps = mg[2];
  r->field_index = (long)field_index;
  r->surface_index = (long)surface_index;
  return SF_OK;
}

sf_status sf_cr_open_writers(sf_cr *r, sf_error *err) {
  char path[SF_PATH_MAX];
  sf_status st = sf_path_join(path, sizeof path, r->env->dir, "flow.csv", err);
  if (st == SF_OK) st = sf_csv_open(&r->flow_csv, path, "t,inside,outflow,Q_i", SF_CSV_CREATE, err);
  /* On resume the series from the checkpoint replace whatever the files held. */
  for (size_t k = 0; st == SF_OK && k < r->flow.n; k++)
    st = sf_csv_write_row(r->flow_csv, r->flow.values + k * 4, 4, err);
  if (st == SF_OK) st = sf_path_join(path, sizeof path, r->env->dir, "surface.csv", err);
  if (st == SF_OK) st = sf_csv_open(&r->surface_csv, path, "t,x,h", SF_CSV_CREATE, err);
  for (size_t k = 0; st == SF_OK && k < r->surface.n; k++) {
    const double *row = r->surface.values + k * r->surface.width;
    for (int i = 0; st == SF_OK && i < r->nx; i++) {
      double line[3] = {row[0], (i + 0.5) * r->h * r->sc.length, row[1 + i]};
      st = sf_csv_write_row(r->surface_csv, line, 3, err);
    }
  }
  if (st == SF_OK) st = sf_path_join(path, sizeof path, r->env->dir, "fields.pvd", err);
  if (st == SF_OK) st = sf_pvd_open(&r->pvd, path, r->env->resume, err);
  return st;
}
void sf_cr_close_outputs(sf_cr *r) {
  sf_csv_close(&r->flow_csv, NULL);
  sf_csv_close(&r->surface_csv, NULL);
  sf_pvd_destroy(&r->pvd);
  sf_window_acc_destroy(&r->outlet);
  sf_window_acc_destroy(&r->fields);
  sf_cr_series_free(&r->flow);
  sf_cr_series_free(&r->surface);
}
