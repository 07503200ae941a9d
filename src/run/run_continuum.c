/* run_continuum.c — the continuum silo run: case -> solver -> diagnostics -> writers.
 *
 * Loop (docs/continuum.md §9):
 *   1. convert the case (sf_continuum_params_from_case), create the solver at rest;
 *   2. every step: the grain area inside, sum f h^2, and the orifice outflow of the step from
 *      the VOF face fluxes; the balance inside(t) + out(t) - dilation(t) = inside(0) (out
 *      through every boundary, dilation the VOF term) is checked every step and its largest
 *      relative drift reported; one flow.csv row t, inside, outflow, Q_i with
 *      Q_i = (orifice outflow of the step) / dt, the instantaneous rate, not smoothed;
 *   3. the time integrals of the outlet values (phi, u, v, |u| on every orifice face) and of
 *      the fields (u, v, f per cell) are accumulated per interval (diagnostics.h), because the
 *      steady window is only known at the end;
 *   4. snapshots: fields for ParaView every output.field_interval, free-surface profiles
 *      every output.surface_interval (steps are shortened to land on those times, so the
 *      snapshot times are exact; a remainder of one to two steps is split into two equal
 *      steps, so that no sliver of a step throttles the step growth afterwards);
 *   5. checkpoints (checkpoint.h5: the solver state bytes, the series, the accumulators,
 *      the schedule) every output.checkpoint_interval wall seconds, at the end, on
 *      SIGINT/SIGTERM (then SF_ERR_INTERRUPTED) and before returning a numerical failure
 *      (the solver leaves the last good state in place when a step fails);
 *   6. the results (continuum_results.c), summary.json last.
 *
 * --resume loads checkpoint.h5 and rewrites flow.csv and surface.csv from the series it
 * holds, so the continued run's files are bit-identical to those of an uninterrupted run
 * (whatever rows a crash after the last checkpoint left behind are replaced).
 *
 * Testing hook: the environment variable SILOFLOW_STOP_AFTER_STEPS=N makes the driver act as
 * if SIGINT arrived right after step N (checkpoint, exit status 130), so the resume test
 * interrupts at a reproducible point. */
#define _POSIX_C_SOURCE 200809L
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/progress.h"
#include "io/rundir.h"
#include "run/continuum_run.h"
#include "siloflow/checkpoint.h"

#define SF_CR_FORMAT "siloflow-continuum-run-1"
enum { SF_CR_OUTLET_INTERVALS = 64, SF_CR_FIELD_INTERVALS_MAX = 32, SF_CR_FIELD_INTERVALS_MIN = 8 };
/* Memory allowed for the per-interval field integrals (bytes). */
static const size_t SF_CR_FIELD_BYTES = (size_t)16 << 20;

int sf_cr_field_intervals(double ncells) {
  /* sf_window_acc_bytes(1, width): (width + 1) doubles per interval */
  double per_interval = (SF_CR_MEAN_COUNT * ncells + 1) * sizeof(double);
  if (per_interval > (double)SF_CR_FIELD_BYTES) return SF_CR_FIELD_INTERVALS_MIN;
  size_t k = SF_CR_FIELD_BYTES / sf_window_acc_bytes(1, SF_CR_MEAN_COUNT * (size_t)ncells);
  if (k > SF_CR_FIELD_INTERVALS_MAX) k = SF_CR_FIELD_INTERVALS_MAX;
  if (k < SF_CR_FIELD_INTERVALS_MIN) k = SF_CR_FIELD_INTERVALS_MIN;
  return (int)k;
}

double sf_cr_field_integral_bytes(double ncells) {
  return sf_cr_field_intervals(ncells) * (SF_CR_MEAN_COUNT * ncells + 1) * sizeof(double);
}

sf_status sf_cr_series_push(sf_cr_series *s, const double *row, sf_error *err) {
  if (s->n == s->capacity) {
    size_t cap = s->capacity ? 2 * s->capacity : 1024;
    double *v = realloc(s->values, cap * s->width * sizeof(double));
    if (!v) return sf_error_set(err, SF_ERR_NOMEM, "cannot grow a series to %zu rows", cap);
    s->values = v;
    s->capacity = cap;
  }
  memcpy(s->values + s->n * s->width, row, s->width * sizeof(double));
  s->n++;
  return SF_OK;
}

void sf_cr_series_free(sf_cr_series *s) {
  free(s->values);
  s->values = NULL;
  s->n = s->capacity = 0;
}

/* ---- set-up ------------------------------------------------------------------------ */

/* SIGINT/SIGTERM during the set-up: stop between its stages (there is no state to save). */
static bool setup_interrupted(const sf_cr *r, sf_status *st, sf_error *err) {
  if (!*r->env->stop_requested) return false;
  *st =
      sf_error_set(err, SF_ERR_INTERRUPTED, "interrupted during the set-up, before the first step");
  return true;
}

static sf_status setup(sf_cr *r, sf_error *err) {
  const sf_case *c = r->c;
  sf_status st = sf_continuum_params_from_case(c, &r->p, err);
  if (st != SF_OK) return st;
  sf_cr_set_scales(r);

  r->arena = sf_arena_create((size_t)1 << 20);
  if (!r->arena) return sf_error_set(err, SF_ERR_NOMEM, "cannot create the run's arena");
  if (setup_interrupted(r, &st, err)) return st;
  st = sf_continuum_create(&r->p, r->arena, r->env->log, &r->solver, err);
  if (st != SF_OK || setup_interrupted(r, &st, err)) return st;
  r->nx = sf_continuum_nx(r->solver);
  r->ny = sf_continuum_ny(r->solver);
  r->h = sf_continuum_h(r->solver);
  sf_continuum_set_stop_time(r->solver, r->t_end);

  sf_vof_def def = sf_vof_default_def(r->nx, r->ny, r->h);
  st = sf_vof_create(&def, r->arena, &r->probe, err);
  if (st != SF_OK || setup_interrupted(r, &st, err)) return st;

  r->j_lo = -1;
  r->nof = 0;
  for (int j = 0; j < r->ny; j++) {
    if (!sf_continuum_is_orifice_face(r->solver, j)) continue;
    if (r->j_lo < 0) r->j_lo = j;
    r->nof = j - r->j_lo + 1; /* the opening is one contiguous run of faces */
  }
  if (r->j_lo < 0) r->j_lo = 0;

  size_t ncells = (size_t)r->nx * (size_t)r->ny;
  int field_intervals = sf_cr_field_intervals((double)ncells);
  st = sf_window_acc_create(&r->fields, field_intervals, 0.0, r->t_end, SF_CR_MEAN_COUNT * ncells,
                            err);
  if (st == SF_OK && r->nof > 0)
    st = sf_window_acc_create(&r->outlet, SF_CR_OUTLET_INTERVALS, 0.0, r->t_end,
                              SF_CR_OUT_COUNT * (size_t)r->nof, err);
  if (st != SF_OK || setup_interrupted(r, &st, err)) return st;

  size_t nscratch = SF_CR_MEAN_COUNT * ncells;
  if (SF_CR_OUT_COUNT * (size_t)r->nof > nscratch) nscratch = SF_CR_OUT_COUNT * (size_t)r->nof;
  r->step_values = sf_arena_doubles(r->arena, nscratch);
  r->heights = sf_arena_doubles(r->arena, (size_t)r->nx);
  bool ok = r->step_values && r->heights;
  for (int k = 0; k < 7; k++) {
    r->snap[k] = sf_arena_doubles(r->arena, ncells);
    ok = ok && r->snap[k];
  }
  if (!ok) return sf_error_set(err, SF_ERR_NOMEM, "cannot allocate the driver's scratch arrays");
  r->flow.width = 4;
  r->surface.width = 1 + (size_t)r->nx;
  return SF_OK;
}

/* ---- per-step diagnostics ------------------------------------------------------------ */

static double time_si(const sf_cr *r, double t) {
  return t * r->sc.time;
}

static sf_status record_flow_row(sf_cr *r, double t, double inside, double q_i, sf_error *err) {
  double row[4] = {time_si(r, t), inside * r->sc.mass, r->balance.out_orifice * r->sc.mass, q_i};
  sf_status st = sf_cr_series_push(&r->flow, row, err);
  if (st == SF_OK && r->flow_csv) st = sf_csv_write_row(r->flow_csv, row, 4, err);
  return st;
}

/* Outlet values on the faces x = L of the opening: u is the projected face velocity; v and
 * f are those of the last column of cells, which equal their face values under the
 * orifice's zero-normal-gradient condition (ghost = last cell). */
static void accumulate(sf_cr *r, double ta, double tb) {
  int nx = r->nx, ny = r->ny;
  const sf_real *u = sf_continuum_field(r->solver, SF_FIELD_U);
  const sf_real *v = sf_continuum_field(r->solver, SF_FIELD_V);
  const sf_real *f = sf_continuum_field(r->solver, SF_FIELD_F);
  if (r->outlet) {
    const sf_real *uf = sf_continuum_uf(r->solver);
    for (int k = 0; k < r->nof; k++) {
      int j = r->j_lo + k;
      size_t c = sf_continuum_index(nx, nx - 1, j);
      double uu = uf[(size_t)j * (size_t)(nx + 1) + (size_t)nx], vv = v[c];
      double *row = r->step_values + (size_t)k * SF_CR_OUT_COUNT;
      row[SF_CR_OUT_PHI] = f[c];
      row[SF_CR_OUT_U] = uu;
      row[SF_CR_OUT_V] = vv;
      row[SF_CR_OUT_SPEED] = sqrt(uu * uu + vv * vv);
    }
    sf_window_acc_add(r->outlet, ta, tb, r->step_values);
  }
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t c = sf_continuum_index(nx, i, j);
      double *row = r->step_values + ((size_t)j * (size_t)nx + (size_t)i) * SF_CR_MEAN_COUNT;
      row[SF_CR_MEAN_U] = u[c];
      row[SF_CR_MEAN_V] = v[c];
      row[SF_CR_MEAN_F] = f[c];
    }
  sf_window_acc_add(r->fields, ta, tb, r->step_values);
}

/* ---- snapshots ---------------------------------------------------------------------- */

static double field_interval(const sf_cr *r) {
  return r->c->output.field_interval / r->sc.time;
}
static double surface_interval(const sf_cr *r) {
  return r->c->output.surface_interval / r->sc.time;
}
/* A step that was shortened to land on a time lands on it up to round-off. */
static bool reached(double t, double target) {
  return t >= target - 1e-9 * fmax(1.0, fabs(target));
}

static sf_status write_fields(sf_cr *r, double t, sf_error *err) {
  int nx = r->nx, ny = r->ny;
  static const sf_continuum_field_id which[6] = {SF_FIELD_U, SF_FIELD_V,   SF_FIELD_P,
                                                 SF_FIELD_F, SF_FIELD_ETA, SF_FIELD_I};
  const double scale[6] = {
      r->sc.velocity, r->sc.velocity, r->sc.pressure, 1.0, r->sc.viscosity, 1.0};
  for (int k = 0; k < 6; k++) {
    const sf_real *src = sf_continuum_field(r->solver, which[k]);
    for (int j = 0; j < ny; j++)
      for (int i = 0; i < nx; i++)
        r->snap[k][(size_t)j * (size_t)nx + (size_t)i] =
            src[sf_continuum_index(nx, i, j)] * scale[k];
  }
  size_t ncells = (size_t)nx * (size_t)ny;
  for (size_t q = 0; q < ncells; q++) r->snap[6][q] = hypot(r->snap[0][q], r->snap[1][q]);
  const sf_vtk_field fields[8] = {
      {"velocity", 2, {r->snap[0], r->snap[1], NULL}},
      {"u", 1, {r->snap[0], NULL, NULL}},
      {"v", 1, {r->snap[1], NULL, NULL}},
      {"p", 1, {r->snap[2], NULL, NULL}},
      {"f", 1, {r->snap[3], NULL, NULL}},
      {"eta", 1, {r->snap[4], NULL, NULL}},
      {"I", 1, {r->snap[5], NULL, NULL}},
      {"speed", 1, {r->snap[6], NULL, NULL}},
  };
  double hs = r->h * r->sc.length;
  sf_vtk_grid grid = {nx, ny, 0.0, 0.0, hs, hs};
  char dir[SF_PATH_MAX], name[64], path[SF_PATH_MAX], rel[96];
  sf_status st = sf_rundir_subdir(r->env->dir, "fields", dir, sizeof dir, err);
  snprintf(name, sizeof name, "fields_%06ld.vti", r->field_index);
  snprintf(rel, sizeof rel, "fields/%s", name);
  if (st == SF_OK) st = sf_path_join(path, sizeof path, dir, name, err);
  if (st == SF_OK) st = sf_vtk_write_image(path, &grid, fields, 8, SF_VTK_RAW, err);
  if (st == SF_OK) st = sf_pvd_add(r->pvd, time_si(r, t), rel, err);
  if (st == SF_OK) r->field_index++;
  return st;
}

static sf_status write_surface(sf_cr *r, double t, sf_error *err) {
  const sf_real *f = sf_continuum_field(r->solver, SF_FIELD_F);
  sf_vof_surface_height(r->probe, f, r->heights);
  double *row = r->step_values; /* free between steps */
  row[0] = time_si(r, t);
  for (int i = 0; i < r->nx; i++) row[1 + i] = r->heights[i] * r->sc.length;
  sf_status st = sf_cr_series_push(&r->surface, row, err);
  for (int i = 0; st == SF_OK && i < r->nx; i++) {
    double line[3] = {row[0], (i + 0.5) * r->h * r->sc.length, row[1 + i]};
    st = sf_csv_write_row(r->surface_csv, line, 3, err);
  }
  if (st == SF_OK) r->surface_index++;
  return st;
}

/* Snapshots due at time t (after a step or at the start). */
static sf_status snapshots(sf_cr *r, double t, sf_error *err) {
  sf_status st = SF_OK;
  if (field_interval(r) > 0 && reached(t, r->field_index * field_interval(r)))
    st = write_fields(r, t, err);
  if (st == SF_OK && surface_interval(r) > 0 && reached(t, r->surface_index * surface_interval(r)))
    st = write_surface(r, t, err);
  return st;
}

/* The next time a step must land on: the end or the next snapshot. */
static double next_stop(const sf_cr *r) {
  double stop = r->t_end;
  if (field_interval(r) > 0) stop = fmin(stop, r->field_index * field_interval(r));
  if (surface_interval(r) > 0) stop = fmin(stop, r->surface_index * surface_interval(r));
  return stop;
}

/* ---- checkpoints --------------------------------------------------------------------- */

static sf_status checkpoint_path(const sf_cr *r, char *path, sf_error *err) {
  return sf_path_join(path, SF_PATH_MAX, r->env->dir, "checkpoint.h5", err);
}

static sf_status write_checkpoint(sf_cr *r, double wall_now, sf_error *err) {
  char path[SF_PATH_MAX];
  sf_status st = checkpoint_path(r, path, err);
  if (st != SF_OK) return st;
  if (r->flow_csv) sf_csv_flush(r->flow_csv, NULL);
  if (r->surface_csv) sf_csv_flush(r->surface_csv, NULL);
  size_t bytes = sf_continuum_state_size(r->solver);
  void *state = malloc(bytes ? bytes : 1);
  if (!state)
    return sf_error_set(err, SF_ERR_NOMEM, "checkpoint: cannot allocate %zu bytes", bytes);
  sf_continuum_state_save(r->solver, state);
  sf_checkpoint_writer *w = NULL;
  st = sf_checkpoint_create(&w, path, err);
  if (st == SF_OK) st = sf_checkpoint_set_int64(w, "steps", sf_continuum_steps(r->solver), err);
  if (st == SF_OK)
    st = sf_checkpoint_set_double(w, "t", time_si(r, sf_continuum_time(r->solver)), err);
  if (st == SF_OK) st = sf_checkpoint_write_bytes(w, "solver/state", state, bytes, err);
  if (st == SF_OK) st = sf_cr_checkpoint_put(w, r, SF_CR_FORMAT, r->wall_before + wall_now, err);
  free(state);
  if (st == SF_OK) return sf_checkpoint_commit(&w, err);
  sf_checkpoint_abort(&w);
  return st;
}

/* The solver's part of checkpoint.h5 (sf_cr_checkpoint_get's callback). */
static sf_status load_solver(sf_checkpoint_reader *cr, void *ctx, sf_error *err) {
  sf_cr *r = ctx;
  size_t bytes = 0;
  sf_status st = sf_checkpoint_length(cr, "solver/state", &bytes, err);
  if (st != SF_OK) return st;
  void *state = malloc(bytes ? bytes : 1);
  if (!state)
    return sf_error_set(err, SF_ERR_NOMEM, "checkpoint: cannot allocate %zu bytes", bytes);
  st = sf_checkpoint_read_bytes(cr, "solver/state", state, bytes, err);
  if (st == SF_OK) st = sf_continuum_state_load(r->solver, state, bytes, err);
  free(state);
  return st;
}

static sf_status read_checkpoint(sf_cr *r, sf_error *err) {
  char path[SF_PATH_MAX];
  sf_status st = checkpoint_path(r, path, err);
  if (st != SF_OK) return st;
  sf_checkpoint_reader *cr = NULL;
  st = sf_checkpoint_open(&cr, path, err);
  if (st == SF_OK) st = sf_cr_checkpoint_get(cr, r, path, SF_CR_FORMAT, load_solver, r, err);
  sf_checkpoint_close(&cr);
  return st;
}

/* ---- writers ----------------------------------------------------------------------- */

static void close_all(sf_cr *r) {
  sf_cr_close_outputs(r);
  sf_continuum_destroy(&r->solver);
  sf_arena_destroy(&r->arena);
}

/* ---- the run ----------------------------------------------------------------------- */

static sf_status run_loop(sf_cr *r, double wall0, sf_error *err) {
  const sf_run_env *env = r->env;
  long stop_after = sf_cr_stop_after_steps();
  double last_checkpoint = sf_wall_time();
  sf_progress progress;
  sf_progress_begin(&progress, NULL, r->c->info.name, time_si(r, sf_continuum_time(r->solver)),
                    time_si(r, r->t_end), env->quiet);
  sf_progress_set_status_file(&progress, env->progress_file,
                              time_si(r, sf_continuum_time(r->solver)));
  sf_status st = SF_OK;
  while (!reached(sf_continuum_time(r->solver), r->t_end)) {
    if (*env->stop_requested) {
      sf_progress_end(&progress, time_si(r, sf_continuum_time(r->solver)));
      st = write_checkpoint(r, sf_wall_time() - wall0, err);
      if (st != SF_OK) return st;
      return sf_error_set(err, SF_ERR_INTERRUPTED,
                          "interrupted at t = %.6g s (step %ld); the state is in %s/checkpoint.h5",
                          time_si(r, sf_continuum_time(r->solver)), sf_continuum_steps(r->solver),
                          env->dir);
    }
    double ta = sf_continuum_time(r->solver);
    /* Landing on a stop time: a remainder between one and two steps is split into two equal
     * steps, so no step is a sliver (after a sliver the growth limit dt_growth would take
     * tens of small steps to recover). */
    double stop = next_stop(r), remain = stop - ta;
    if (r->dt_last > 0 && remain > r->dt_last && remain < 2 * r->dt_last) stop = ta + 0.5 * remain;
    sf_continuum_set_stop_time(r->solver, stop);
    sf_continuum_stats stats;
    sf_error step_err;
    sf_error_clear(&step_err);
    st = sf_continuum_step(r->solver, &stats, &step_err);
    if (st != SF_OK) {
      sf_progress_end(&progress, time_si(r, ta));
      sf_error ck;
      sf_status cs = write_checkpoint(r, sf_wall_time() - wall0, &ck);
      return sf_error_set(
          err, st, "the continuum solver failed at t = %.6g s (step %ld, %s): %s; %s",
          time_si(r, ta), sf_continuum_steps(r->solver) + 1, sf_status_name(st), step_err.message,
          cs == SF_OK ? "the last good state is in checkpoint.h5" : ck.message);
    }
    double tb = stats.t;
    r->dt_last = stats.dt;
    double inside = sf_continuum_grain_volume(r->solver);
    sf_balance_update(&r->balance, inside, stats.outflow, stats.outflow_boundary, stats.dilation);
    double q_i = stats.dt > 0 ? stats.outflow * r->sc.mass / (stats.dt * r->sc.time) : 0.0;
    st = record_flow_row(r, tb, inside, q_i, err);
    if (st != SF_OK) return st;
    accumulate(r, ta, tb);
    r->mg_viscous_cycles += stats.viscous.cycles;
    r->mg_pressure_cycles += stats.pressure.cycles;
    r->mg_solves_steps += 1;
    st = snapshots(r, tb, err);
    if (st != SF_OK) return st;
    char extra[96];
    snprintf(extra, sizeof extra, "step %ld  Q_i %.4g %s  drift %.1e", stats.step, q_i,
             r->c->model.dimension == SF_DIM_2D ? "kg/(m s)" : "kg/s", r->balance.max_drift);
    sf_progress_update(&progress, time_si(r, tb), extra);
    bool forced = stop_after > 0 && stats.step == stop_after;
    if (forced) {
      sf_log_info(env->log, "SILOFLOW_STOP_AFTER_STEPS=%ld: stopping as if interrupted",
                  stop_after);
      *env->stop_requested = 1;
    }
    double now = sf_wall_time();
    if (!forced && r->c->output.checkpoint_interval > 0 &&
        now - last_checkpoint >= r->c->output.checkpoint_interval) {
      st = write_checkpoint(r, now - wall0, err);
      if (st != SF_OK) return st;
      last_checkpoint = sf_wall_time();
    }
  }
  sf_progress_end(&progress, time_si(r, sf_continuum_time(r->solver)));
  return SF_OK;
}

sf_status sf_run_continuum(const sf_case *c, const sf_run_env *env, sf_error *err) {
  if (c->numerics.engine == SF_ENGINE_STAGGERED) return sf_run_stag(c, env, err);
  double wall0 = sf_wall_time();
  sf_cr run;
  memset(&run, 0, sizeof run);
  sf_cr *r = &run;
  r->c = c;
  r->env = env;
  sf_status st = sf_run_check_memory(c, err);
  if (st != SF_OK) return st;
  st = setup(r, err);
  if (st == SF_OK && env->resume) {
    st = read_checkpoint(r, err);
    if (st == SF_OK)
      sf_log_info(env->log, "resumed from checkpoint.h5 at t = %.6g s, step %ld",
                  time_si(r, sf_continuum_time(r->solver)), sf_continuum_steps(r->solver));
  } else if (st == SF_OK) {
    sf_balance_init(&r->balance, sf_continuum_grain_volume(r->solver));
  }
  if (st == SF_OK) st = sf_cr_open_writers(r, err);
  if (st == SF_OK) {
    sf_log_info(env->log,
                "continuum grid %d x %d cells (h = %.4g m), orifice faces %d, t_end %.6g s", r->nx,
                r->ny, r->h * r->sc.length, r->nof, c->numerics.t_end);
    if (!env->resume) {
      st = record_flow_row(r, 0.0, sf_continuum_grain_volume(r->solver), 0.0, err);
      if (st == SF_OK) st = snapshots(r, 0.0, err);
    }
  }
  if (st == SF_OK) st = run_loop(r, wall0, err);
  if (st == SF_OK) st = write_checkpoint(r, sf_wall_time() - wall0, err);
  if (st == SF_OK) {
    sf_log_info(env->log, "volume balance: largest relative drift %.3e over %ld steps",
                r->balance.max_drift, sf_continuum_steps(r->solver));
    st = sf_csv_close(&r->flow_csv, err);
    if (st == SF_OK) st = sf_csv_close(&r->surface_csv, err);
    if (st == SF_OK) st = sf_cr_write_results(r, r->wall_before + sf_wall_time() - wall0, err);
    if (st == SF_OK) st = sf_run_drop_checkpoint(c, env->dir, err);
  }
  close_all(r);
  return st;
}
