/* run_stag.c — the continuum silo run on the staggered engine (numerics.engine = staggered;
 * docs/continuum-staggered.md, "Running it"): the granular flow of stag_flow.h (the model of
 * Zhou, Lagrée, Popinet, Ruyer & Aussillous, J. Fluid Mech. 829 (2017) 459–485) on one or N
 * MPI ranks, with the outputs of the collocated run (run_continuum.c) where they apply.
 *
 * Every rank steps the flow (collective); rank 0 holds the run directory's files: after each
 * step the face velocities and the fraction are gathered to it in the natural order of stag.h,
 * and it keeps flow.csv, surface.csv, the window accumulators and the results exactly as the
 * collocated driver does (continuum_results.c: steady window, outlet profiles, mean fields,
 * figures, summary.json). Snapshots are parallel VTK files (fields/fields_NNNNNN.pvti and one
 * .vti piece per rank, stag_vtk.h) listed in fields.pvd; values in SI units, coordinates in
 * units of L. checkpoint.h5 holds the flow's fields gathered in the natural order
 * (stag_checkpoint.h), its clock and the driver's state (continuum_checkpoint.c), so a run
 * resumes at any rank count and, at the same count, bit for bit.
 *
 * Decisions every rank must take alike are taken together: a stop (SIGINT/SIGTERM reaches the
 * ranks at different moments) is honoured after the first step at which any rank saw it, and
 * rank 0's clock decides when a checkpoint is due. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/progress.h"
#include "io/rundir.h"
#include "run/continuum_run.h"
#include "run/stag_checkpoint.h"
#include "run/stag_vtk.h"
#include "siloflow/hash.h"
#include "siloflow/stag_flow.h"

#define SF_SR_FORMAT "siloflow-continuum-stag-run-1"
enum { SF_SR_OUTLET_INTERVALS = 64, SF_SR_CLOCK = 9 };

typedef struct stag_run {
  sf_cr cr; /* the series, accumulators, writers and results of the collocated driver */
  sf_stag_flow *flow;
  bool root;
  long nfaces, ncells;
  double *faces, *cells; /* rank 0: gathered u (natural order) and f */
  double *pressure;      /* rank 0: gathered p, at the end (the state hash) */
  sf_real *ghosted;      /* rank 0: f in the VOF layout, for the surface heights */
  sf_stag_field *u_si, *p_si;
  bool driver_read; /* the checkpoint's driver part was reached (read_more ran) */
} stag_run;

static double time_si(const stag_run *r, double t) {
  return t * r->cr.sc.time;
}
static bool reached(double t, double target) {
  return t >= target - 1e-9 * fmax(1.0, fabs(target));
}
static double interval(const stag_run *r, double seconds) {
  return seconds / r->cr.sc.time;
}

/* ---- set-up ---------------------------------------------------------------------------- */

static sf_status setup_root(stag_run *r, sf_error *err) {
  sf_cr *cr = &r->cr;
  cr->arena = sf_arena_create((size_t)1 << 20);
  if (!cr->arena) return sf_error_set(err, SF_ERR_NOMEM, "cannot create the run's arena");
  sf_vof_def def = sf_vof_default_def(cr->nx, cr->ny, cr->h);
  sf_status st = sf_vof_create(&def, cr->arena, &cr->probe, err);
  if (st != SF_OK) return st;
  const size_t ncells = (size_t)r->ncells;
  st = sf_window_acc_create(&cr->fields, sf_cr_field_intervals((double)ncells), 0.0, cr->t_end,
                            SF_CR_MEAN_COUNT * ncells, err);
  if (st == SF_OK && cr->nof > 0)
    st = sf_window_acc_create(&cr->outlet, SF_SR_OUTLET_INTERVALS, 0.0, cr->t_end,
                              SF_CR_OUT_COUNT * (size_t)cr->nof, err);
  if (st != SF_OK) return st;
  size_t nscratch = SF_CR_MEAN_COUNT * ncells;
  if (SF_CR_OUT_COUNT * (size_t)cr->nof > nscratch) nscratch = SF_CR_OUT_COUNT * (size_t)cr->nof;
  cr->step_values = sf_arena_doubles(cr->arena, nscratch);
  cr->heights = sf_arena_doubles(cr->arena, (size_t)cr->nx);
  r->faces = sf_arena_doubles(cr->arena, (size_t)r->nfaces);
  r->cells = sf_arena_doubles(cr->arena, ncells);
  r->pressure = sf_arena_doubles(cr->arena, ncells);
  r->ghosted = sf_arena_doubles(cr->arena, sf_vof_field_size(cr->probe));
  if (!cr->step_values || !cr->heights || !r->faces || !r->cells || !r->pressure || !r->ghosted)
    return sf_error_set(err, SF_ERR_NOMEM, "cannot allocate the driver's arrays");
  return SF_OK;
}

static sf_status setup(stag_run *r, sf_error *err) {
  sf_cr *cr = &r->cr;
  sf_status st = sf_continuum_params_from_case(cr->c, &cr->p, err);
  if (st != SF_OK) return st;
  sf_cr_set_scales(cr);
  const sf_stag_flow_def def = sf_stag_flow_default_def(&cr->p);
  st = sf_stag_flow_create(&def, &r->flow, err);
  if (st != SF_OK) return st;
  sf_stag *g = sf_stag_flow_grid(r->flow);
  int n[3];
  sf_stag_cells(g, n);
  cr->nx = n[0];
  cr->ny = n[1];
  cr->h = sf_stag_h(g, 0);
  sf_stag_flow_set_stop_time(r->flow, cr->t_end);
  r->nfaces = sf_stag_count(g, SF_STAG_FACE);
  r->ncells = sf_stag_count(g, SF_STAG_CELL);
  cr->j_lo = -1;
  for (int j = 0; j < cr->ny; j++) { /* the faces the flow opens (stag_flow.c, is_open) */
    if (!sf_geometry_is_open(&cr->p.silo, SF_WALL_RIGHT, (j + 0.5) * cr->h)) continue;
    if (cr->j_lo < 0) cr->j_lo = j;
    cr->nof = j - cr->j_lo + 1;
  }
  if (cr->j_lo < 0) cr->j_lo = 0;
  cr->flow.width = 4;
  cr->surface.width = 1 + (size_t)cr->nx;
  st = sf_stag_field_create(g, SF_STAG_FACE, &r->u_si, err);
  if (st == SF_OK) st = sf_stag_field_create(g, SF_STAG_CELL, &r->p_si, err);
  if (st == SF_OK && r->root) st = setup_root(r, err);
  return sf_parallel_share_status(st, err);
}

/* ---- per-step diagnostics (rank 0, on the gathered fields) ------------------------------ */

static sf_status gather(stag_run *r, sf_error *err) {
  sf_status st = sf_stag_field_gather(sf_stag_flow_velocity(r->flow), r->faces, err);
  if (st == SF_OK) st = sf_stag_field_gather(sf_stag_flow_fraction(r->flow), r->cells, err);
  return st;
}

/* Natural-order index of the face normal to x (d = 0) or y (d = 1) at the low side of (i, j). */
static size_t face(const stag_run *r, int d, int i, int j) {
  const size_t nx = (size_t)r->cr.nx, ny = (size_t)r->cr.ny;
  return d == 0 ? (size_t)i + (nx + 1) * (size_t)j : (nx + 1) * ny + (size_t)i + nx * (size_t)j;
}
static double cell_u(const stag_run *r, int d, int i, int j) {
  return 0.5 * (r->faces[face(r, d, i, j)] + r->faces[face(r, d, i + (d == 0), j + (d == 1))]);
}

/* The outlet values and the mean fields of the step (as run_continuum.c: u the face velocity
 * of the orifice face, v and f those of the last column of cells). */
static void accumulate(stag_run *r, double ta, double tb) {
  sf_cr *cr = &r->cr;
  const int nx = cr->nx;
  if (cr->outlet) {
    for (int k = 0; k < cr->nof; k++) {
      const int j = cr->j_lo + k;
      const double uu = r->faces[face(r, 0, nx, j)], vv = cell_u(r, 1, nx - 1, j);
      double *row = cr->step_values + (size_t)k * SF_CR_OUT_COUNT;
      row[SF_CR_OUT_PHI] = r->cells[(size_t)j * (size_t)nx + (size_t)(nx - 1)];
      row[SF_CR_OUT_U] = uu;
      row[SF_CR_OUT_V] = vv;
      row[SF_CR_OUT_SPEED] = sqrt(uu * uu + vv * vv);
    }
    sf_window_acc_add(cr->outlet, ta, tb, cr->step_values);
  }
  for (int j = 0; j < cr->ny; j++)
    for (int i = 0; i < nx; i++) {
      const size_t c = (size_t)j * (size_t)nx + (size_t)i;
      double *row = cr->step_values + c * SF_CR_MEAN_COUNT;
      row[SF_CR_MEAN_U] = cell_u(r, 0, i, j);
      row[SF_CR_MEAN_V] = cell_u(r, 1, i, j);
      row[SF_CR_MEAN_F] = r->cells[c];
    }
  sf_window_acc_add(cr->fields, ta, tb, cr->step_values);
}

static sf_status record_flow_row(stag_run *r, double t, double inside, double q_i, sf_error *err) {
  sf_cr *cr = &r->cr;
  const double row[4] = {time_si(r, t), inside * cr->sc.mass, cr->balance.out_orifice * cr->sc.mass,
                         q_i};
  sf_status st = sf_cr_series_push(&cr->flow, row, err);
  if (st == SF_OK && cr->flow_csv) st = sf_csv_write_row(cr->flow_csv, row, 4, err);
  return st;
}

static sf_status write_surface(stag_run *r, double t, sf_error *err) {
  sf_cr *cr = &r->cr;
  for (int j = 0; j < cr->ny; j++)
    for (int i = 0; i < cr->nx; i++)
      r->ghosted[sf_vof_index(cr->nx, i, j)] = r->cells[(size_t)j * (size_t)cr->nx + (size_t)i];
  sf_vof_fill_ghosts(cr->probe, r->ghosted);
  sf_vof_surface_height(cr->probe, r->ghosted, cr->heights);
  double *row = cr->step_values; /* free between steps */
  row[0] = time_si(r, t);
  for (int i = 0; i < cr->nx; i++) row[1 + i] = cr->heights[i] * cr->sc.length;
  sf_status st = sf_cr_series_push(&cr->surface, row, err);
  for (int i = 0; st == SF_OK && i < cr->nx; i++) {
    const double line[3] = {row[0], (i + 0.5) * cr->h * cr->sc.length, row[1 + i]};
    st = sf_csv_write_row(cr->surface_csv, line, 3, err);
  }
  if (st == SF_OK) cr->surface_index++;
  return st;
}

/* A parallel snapshot: SI velocity and pressure, the fraction (collective). */
static sf_status write_fields(stag_run *r, double t, sf_error *err) {
  sf_cr *cr = &r->cr;
  char dir[SF_PATH_MAX] = "", stem[64], rel[96];
  sf_status st = r->root ? sf_rundir_subdir(cr->env->dir, "fields", dir, sizeof dir, err) : SF_OK;
  st = sf_parallel_share_status(st, err); /* the folder exists before any piece is written */
  if (st != SF_OK) return st;
  sf_parallel_broadcast(dir, sizeof dir);
  sf_stag_field_axpby(r->u_si, 0.0, cr->sc.velocity, sf_stag_flow_velocity(r->flow));
  sf_stag_field_axpby(r->p_si, 0.0, cr->sc.pressure, sf_stag_flow_pressure(r->flow));
  snprintf(stem, sizeof stem, "fields_%06ld", cr->field_index);
  st = sf_stag_vtk_write(dir, stem, r->u_si, r->p_si, sf_stag_flow_fraction(r->flow), time_si(r, t),
                         NULL, err);
  snprintf(rel, sizeof rel, "fields/%s.pvti", stem);
  if (st == SF_OK && r->root) st = sf_pvd_add(cr->pvd, time_si(r, t), rel, err);
  st = sf_parallel_share_status(st, err);
  if (st == SF_OK) cr->field_index++;
  return st;
}

/* Snapshots due at time t (the fields gathered on rank 0). */
static sf_status snapshots(stag_run *r, double t, sf_error *err) {
  sf_cr *cr = &r->cr;
  const sf_output_params *o = &cr->c->output;
  sf_status st = SF_OK;
  if (o->field_interval > 0 && reached(t, cr->field_index * interval(r, o->field_interval)))
    st = write_fields(r, t, err);
  const bool surface =
      o->surface_interval > 0 && reached(t, cr->surface_index * interval(r, o->surface_interval));
  if (st == SF_OK && surface) st = r->root ? write_surface(r, t, err) : SF_OK;
  if (surface && !r->root) cr->surface_index++;
  return sf_parallel_share_status(st, err);
}

static double next_stop(const stag_run *r) {
  const sf_cr *cr = &r->cr;
  const sf_output_params *o = &cr->c->output;
  double stop = cr->t_end;
  if (o->field_interval > 0) stop = fmin(stop, cr->field_index * interval(r, o->field_interval));
  if (o->surface_interval > 0)
    stop = fmin(stop, cr->surface_index * interval(r, o->surface_interval));
  return stop;
}

/* ---- checkpoints ----------------------------------------------------------------------- */

typedef struct checkpoint_ctx {
  stag_run *r;
  double wall_seconds;
} checkpoint_ctx;

static sf_status write_more(sf_checkpoint_writer *w, void *ctx, sf_error *err) {
  const checkpoint_ctx *k = ctx;
  const sf_stag_flow_clock c = sf_stag_flow_get_clock(k->r->flow);
  const double clock[SF_SR_CLOCK] = {(double)c.step, c.t,           c.dt_prev,
                                     c.out[0],       c.out[1],      c.boundary[0],
                                     c.boundary[1],  c.dilation[0], c.dilation[1]};
  sf_status st = sf_checkpoint_write_double(w, "stag/clock", clock, SF_SR_CLOCK, err);
  if (st == SF_OK) st = sf_checkpoint_set_int64(w, "ranks", sf_parallel_size(), err);
  if (st == SF_OK) st = sf_cr_checkpoint_put(w, &k->r->cr, SF_SR_FORMAT, k->wall_seconds, err);
  return st;
}

static sf_status load_clock(sf_checkpoint_reader *cr, void *ctx, sf_error *err) {
  stag_run *r = ctx;
  double clock[SF_SR_CLOCK];
  sf_status st = sf_checkpoint_read_double(cr, "stag/clock", clock, SF_SR_CLOCK, err);
  if (st != SF_OK) return st;
  const sf_stag_flow_clock c = {.step = (long)clock[0],
                                .t = clock[1],
                                .dt_prev = clock[2],
                                .out = {clock[3], clock[4]},
                                .boundary = {clock[5], clock[6]},
                                .dilation = {clock[7], clock[8]}};
  sf_stag_flow_set_clock(r->flow, &c);
  return SF_OK;
}

static sf_status read_more(sf_checkpoint_reader *cr, void *ctx, sf_error *err) {
  stag_run *r = ((checkpoint_ctx *)ctx)->r;
  char path[SF_PATH_MAX];
  r->driver_read = true;
  sf_status st = sf_path_join(path, sizeof path, r->cr.env->dir, "checkpoint.h5", err);
  if (st == SF_OK) st = sf_cr_checkpoint_get(cr, &r->cr, path, SF_SR_FORMAT, load_clock, r, err);
  return st;
}

static void checkpoint_state(stag_run *r, checkpoint_ctx *k, sf_stag_field *cells[2],
                             sf_stag_state *s) {
  static const char *const names[2] = {"f", "phi"};
  cells[0] = sf_stag_flow_fraction(r->flow);
  cells[1] = sf_stag_flow_increment(r->flow);
  const sf_stag_flow_clock c = sf_stag_flow_get_clock(r->flow);
  *s = (sf_stag_state){.u = sf_stag_flow_velocity(r->flow),
                       .p = sf_stag_flow_pressure(r->flow),
                       .ncells = 2,
                       .cells = cells,
                       .names = names,
                       .time = c.t,
                       .step = c.step,
                       .write_more = write_more,
                       .read_more = read_more,
                       .more_ctx = k};
}

static sf_status write_checkpoint(stag_run *r, double wall_now, sf_error *err) {
  char path[SF_PATH_MAX];
  sf_status st = sf_path_join(path, sizeof path, r->cr.env->dir, "checkpoint.h5", err);
  st = sf_parallel_share_status(st, err);
  if (st != SF_OK) return st;
  if (r->cr.flow_csv) sf_csv_flush(r->cr.flow_csv, NULL);
  if (r->cr.surface_csv) sf_csv_flush(r->cr.surface_csv, NULL);
  checkpoint_ctx k = {r, r->cr.wall_before + wall_now};
  sf_stag_field *cells[2];
  sf_stag_state s;
  checkpoint_state(r, &k, cells, &s);
  return sf_stag_checkpoint_write(path, &s, err);
}

/* The schedule, balance and counts that rank 0 read, on every rank. */
static void share_driver_state(stag_run *r) {
  sf_cr *cr = &r->cr;
  double v[13] = {(double)cr->field_index,
                  (double)cr->surface_index,
                  cr->wall_before,
                  cr->dt_last,
                  cr->balance.inside0,
                  cr->balance.out_orifice,
                  cr->balance.out_boundary,
                  cr->balance.dilation,
                  cr->balance.last_imbalance,
                  cr->balance.max_drift,
                  cr->mg_viscous_cycles,
                  cr->mg_pressure_cycles,
                  cr->mg_solves_steps};
  sf_parallel_broadcast(v, sizeof v);
  cr->field_index = (long)v[0];
  cr->surface_index = (long)v[1];
  cr->wall_before = v[2];
  cr->dt_last = v[3];
  cr->balance = (sf_balance){.inside0 = v[4],
                             .out_orifice = v[5],
                             .out_boundary = v[6],
                             .dilation = v[7],
                             .last_imbalance = v[8],
                             .max_drift = v[9]};
  cr->mg_viscous_cycles = v[10];
  cr->mg_pressure_cycles = v[11];
  cr->mg_solves_steps = v[12];
  sf_stag_flow_clock c = sf_stag_flow_get_clock(r->flow);
  sf_parallel_broadcast(&c, sizeof c);
  sf_stag_flow_set_clock(r->flow, &c);
}

static sf_status read_checkpoint(stag_run *r, sf_error *err) {
  char path[SF_PATH_MAX];
  sf_status st = sf_path_join(path, sizeof path, r->cr.env->dir, "checkpoint.h5", err);
  if (st != SF_OK) return st;
  checkpoint_ctx k = {r, 0.0};
  sf_stag_field *cells[2];
  sf_stag_state s;
  checkpoint_state(r, &k, cells, &s);
  r->driver_read = false;
  st = sf_stag_checkpoint_read(path, &s, err);
  /* a checkpoint of another grid is the file's fault (exit 4), as for the collocated run; the
   * driver part already says whose fault its errors are */
  bool driver_read = r->driver_read;
  sf_parallel_broadcast(&driver_read, sizeof driver_read);
  if (st == SF_ERR_INPUT && !driver_read) {
    if (err) err->status = SF_ERR_IO;
    st = SF_ERR_IO;
  }
  if (st != SF_OK) return st;
  share_driver_state(r);
  sf_stag_flow_fields_changed(r->flow);
  return SF_OK;
}

/* ---- the run --------------------------------------------------------------------------- */

static uint64_t state_hash(const stag_run *r) {
  uint64_t h = sf_hash_bytes(SF_HASH_SEED, r->faces, (size_t)r->nfaces * sizeof *r->faces);
  h = sf_hash_bytes(h, r->pressure, (size_t)r->ncells * sizeof *r->pressure);
  return sf_hash_bytes(h, r->cells, (size_t)r->ncells * sizeof *r->cells);
}

static sf_status step_once(stag_run *r, sf_progress *progress, sf_error *err) {
  sf_cr *cr = &r->cr;
  const double ta = sf_stag_flow_time(r->flow);
  /* Landing on a stop time: a remainder between one and two steps is split into two equal
   * steps (as run_continuum.c). The second half of a split leaves a remainder equal to the
   * last step up to round-off; the margin keeps that tie from being decided by the last bits
   * (which differ between rank counts: the solves agree to their tolerance, not bit for bit). */
  double stop = next_stop(r), remain = stop - ta;
  if (cr->dt_last > 0 && remain > (1.0 + 1e-6) * cr->dt_last && remain < 2 * cr->dt_last)
    stop = ta + 0.5 * remain;
  sf_stag_flow_set_stop_time(r->flow, stop);
  sf_stag_flow_info info;
  sf_error step_err;
  sf_error_clear(&step_err);
  sf_status st = sf_stag_flow_step(r->flow, &info, &step_err);
  if (st != SF_OK)
    return sf_error_set(err, st,
                        "the staggered continuum flow failed at t = %.6g s (step %ld, %s): %s; the "
                        "last checkpoint.h5 written, if any, holds an earlier state",
                        time_si(r, ta), info.step + 1, sf_status_name(st), step_err.message);
  cr->dt_last = info.dt;
  const double inside = sf_stag_flow_volume(r->flow);
  sf_balance_update(&cr->balance, inside, info.outflow, info.boundary, info.dilation);
  cr->mg_viscous_cycles += info.viscous.iterations;
  cr->mg_pressure_cycles += info.projection.iterations;
  cr->mg_solves_steps += 1;
  st = gather(r, err);
  const double q_i = info.dt > 0 ? info.outflow * cr->sc.mass / (info.dt * cr->sc.time) : 0.0;
  if (st == SF_OK && r->root) {
    st = record_flow_row(r, info.t, inside, q_i, err);
    if (st == SF_OK) accumulate(r, ta, info.t);
  }
  st = sf_parallel_share_status(st, err);
  if (st == SF_OK) st = snapshots(r, info.t, err);
  if (st == SF_OK && r->root) {
    char extra[96];
    snprintf(extra, sizeof extra, "step %ld  Q_i %.4g %s  drift %.1e", info.step, q_i,
             cr->c->model.dimension == SF_DIM_2D ? "kg/(m s)" : "kg/s", cr->balance.max_drift);
    sf_progress_update(progress, time_si(r, info.t), extra);
  }
  return st;
}

static sf_status run_loop(stag_run *r, double wall0, sf_error *err) {
  sf_cr *cr = &r->cr;
  const sf_run_env *env = cr->env;
  const long stop_after = sf_cr_stop_after_steps();
  double last_checkpoint = sf_wall_time();
  sf_progress progress;
  const double t0 = time_si(r, sf_stag_flow_time(r->flow));
  sf_progress_begin(&progress, NULL, cr->c->info.name, t0, time_si(r, cr->t_end),
                    env->quiet || !r->root);
  if (r->root) sf_progress_set_status_file(&progress, env->progress_file, t0);
  sf_status st = SF_OK;
  bool stop = false;
  while (!reached(sf_stag_flow_time(r->flow), cr->t_end)) {
    /* a stop any rank saw, on every rank */
    stop = stop || *env->stop_requested;
    sf_error ignored;
    stop = sf_parallel_share_status(stop ? SF_ERR_INTERRUPTED : SF_OK, &ignored) != SF_OK;
    if (stop) {
      sf_progress_end(&progress, time_si(r, sf_stag_flow_time(r->flow)));
      st = write_checkpoint(r, sf_wall_time() - wall0, err);
      if (st != SF_OK) return st;
      const sf_stag_flow_clock c = sf_stag_flow_get_clock(r->flow);
      return sf_error_set(err, SF_ERR_INTERRUPTED,
                          "interrupted at t = %.6g s (step %ld); the state is in %s/checkpoint.h5",
                          time_si(r, c.t), c.step, env->dir);
    }
    st = step_once(r, &progress, err);
    if (st != SF_OK) {
      sf_progress_end(&progress, time_si(r, sf_stag_flow_time(r->flow)));
      return st;
    }
    const long step = sf_stag_flow_get_clock(r->flow).step;
    if (stop_after > 0 && step == stop_after) {
      sf_log_info(env->log, "SILOFLOW_STOP_AFTER_STEPS=%ld: stopping as if interrupted",
                  stop_after);
      stop = true;
      continue;
    }
    int due = cr->c->output.checkpoint_interval > 0 &&
              sf_wall_time() - last_checkpoint >= cr->c->output.checkpoint_interval;
    sf_parallel_broadcast(&due, sizeof due); /* rank 0's clock */
    if (due) {
      st = write_checkpoint(r, sf_wall_time() - wall0, err);
      if (st != SF_OK) return st;
      last_checkpoint = sf_wall_time();
    }
  }
  sf_progress_end(&progress, time_si(r, sf_stag_flow_time(r->flow)));
  return SF_OK;
}

static sf_status finish(stag_run *r, double wall0, sf_error *err) {
  sf_cr *cr = &r->cr;
  sf_status st = write_checkpoint(r, sf_wall_time() - wall0, err);
  if (st == SF_OK) st = gather(r, err);
  if (st == SF_OK) st = sf_stag_field_gather(sf_stag_flow_pressure(r->flow), r->pressure, err);
  if (st != SF_OK || !r->root) return st; /* sf_run_stag shares the status */
  const sf_stag_flow_clock c = sf_stag_flow_get_clock(r->flow);
  sf_log_info(cr->env->log, "volume balance: largest relative drift %.3e over %ld steps",
              cr->balance.max_drift, c.step);
  cr->steps = c.step;
  cr->state_hash = state_hash(r);
  cr->engine = "staggered";
  st = sf_csv_close(&cr->flow_csv, err);
  if (st == SF_OK) st = sf_csv_close(&cr->surface_csv, err);
  if (st == SF_OK) st = sf_cr_write_results(cr, cr->wall_before + sf_wall_time() - wall0, err);
  if (st == SF_OK) st = sf_run_drop_checkpoint(cr->c, cr->env->dir, err);
  return st;
}

static void close_all(stag_run *r) {
  sf_cr *cr = &r->cr;
  sf_cr_close_outputs(cr);
  sf_stag_field_destroy(&r->u_si);
  sf_stag_field_destroy(&r->p_si);
  sf_stag_flow_destroy(&r->flow);
  sf_arena_destroy(&cr->arena);
}

sf_status sf_run_stag(const sf_case *c, const sf_run_env *env, sf_error *err) {
  const double wall0 = sf_wall_time();
  stag_run run;
  memset(&run, 0, sizeof run);
  stag_run *r = &run;
  r->cr.c = c;
  r->cr.env = env;
  r->root = sf_parallel_rank() == 0;
  sf_status st = sf_run_check_memory(c, err);
  if (st == SF_OK) st = setup(r, err);
  if (st == SF_OK && env->resume) {
    st = read_checkpoint(r, err);
    if (st == SF_OK)
      sf_log_info(env->log, "resumed from checkpoint.h5 at t = %.6g s, step %ld on %d rank(s)",
                  time_si(r, sf_stag_flow_time(r->flow)), sf_stag_flow_get_clock(r->flow).step,
                  sf_parallel_size());
  } else if (st == SF_OK) {
    sf_balance_init(&r->cr.balance, sf_stag_flow_volume(r->flow));
  }
  if (st == SF_OK) {
    st = r->root ? sf_cr_open_writers(&r->cr, err) : SF_OK;
    st = sf_parallel_share_status(st, err);
  }
  if (st == SF_OK) {
    sf_log_info(env->log,
                "staggered continuum grid %d x %d cells (h = %.4g m) on %d MPI rank(s), orifice "
                "faces %d, t_end %.6g s",
                r->cr.nx, r->cr.ny, r->cr.h * r->cr.sc.length, sf_parallel_size(), r->cr.nof,
                c->numerics.t_end);
    if (!env->resume) {
      const double inside = sf_stag_flow_volume(r->flow); /* collective */
      st = gather(r, err);
      if (st == SF_OK && r->root) st = record_flow_row(r, 0.0, inside, 0.0, err);
      st = sf_parallel_share_status(st, err);
      if (st == SF_OK) st = snapshots(r, 0.0, err);
    }
  }
  if (st == SF_OK) st = run_loop(r, wall0, err);
  if (st == SF_OK) st = finish(r, wall0, err);
  close_all(r);
  return sf_parallel_share_status(st, err);
}
