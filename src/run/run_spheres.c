/* run_spheres.c — the driver of the 3D discrete model: rigid spheres in the thin rectangular
 * or the cylindrical silo (sphere_silo.h; docs/discrete-3d.md, "The run"; the experiment is Zhou,
 * Lagrée, Popinet, Ruyer & Aussillous, J. Fluid Mech. 829 (2017) 459–485).
 *
 * Stages: deposition (or the packing cache, or the checkpoint on --resume) -> opening ->
 * time loop { silo step (world step, outlet count, re-insertion); a flow.csv row every
 * SF_ROW_EVERY steps; particle dumps every output.particle_interval; checkpoints every
 * output.checkpoint_interval wall seconds and on SIGINT/SIGTERM; clogging check } -> steady
 * window of the cumulative mass out (steady.h) -> summary.json (last).
 *
 * Definitions. Time t counts from the opening, t = step dt. Masses in kg, Q in kg/s: the
 * steady slope of the cumulative mass of the spheres that crossed the outlet plane x_out (the
 * outer face of the right wall). phi_b: the spheres' volume inside a box well inside the
 * deposited column (x in [2 d_M, L - 2 d_M], y in [H_c/4, 3 H_c/4] with H_c the column's top,
 * the whole thickness; exact sphere–box volumes, coarse_grain3d.h) over the box's volume,
 * measured once after deposition. Diagnostics (run_spheres_diag.h): slab fields every
 * output.field_interval, surface profiles every output.surface_interval, and the window sums
 * of the fields and of the outlet crossings, averaged over the steady window at the end.
 * In the cylindrical silo (geometry.shape = cyl) phi_b is the volume of the spheres whose
 * centre lies in the coaxial cylinder of radius L/2 - 2 d_M over the same heights
 * (run_spheres_cyl.h).
 * Clogging: no sphere out for max(0.5 s, 20 sqrt(D/g)) (as the 2D driver): the run ends with
 * status "clogged" (a result). Particle ids are the spheres' indices, which re-insertion
 * keeps. */
#define _POSIX_C_SOURCE 200809L
#include "run/run_spheres.h"

#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/progress.h"
#include "io/rundir.h"
#include "io/summary.h"
#include "run/packing_cache.h"
#include "run/run_rows.h"
#include "run/run_spheres_cyl.h"
#include "run/run_spheres_diag.h"
#include "siloflow/assert.h"
#include "siloflow/checkpoint.h"
#include "siloflow/csv.h"
#include "siloflow/sphere_silo.h"
#include "siloflow/steady.h"
#include "siloflow/vtk.h"

enum { SF_ROW_EVERY = 20, SF_NCOLS = 8 };

static const char *const flow_header =
    "t,mass_out,Q_i,spheres_out,mean_sweeps,max_true_residual,mean_contacts,capped";

typedef struct run_state {
  const sf_case *c;
  const sf_run_env *env;
  sf_sphere_silo *silo;
  sf_spheres *world;
  int64_t steps, step; /* target and done since the opening */
  double dt, phi_b, column_top;
  double wall0, wall_before; /* this process's start; wall seconds of the earlier segments */
  int64_t deposit_steps;
  bool deposit_cached;
  /* per-row accumulators */
  double row_sweeps, row_true, row_contacts;
  int64_t row_capped, row_steps;
  /* totals over the discharge */
  double sweeps_sum, true_sum, true_max, contacts_sum;
  int64_t capped;
  /* flow rows */
  int64_t nrows, rows_cap;
  double *rows;
  /* particle dumps */
  int64_t snap_index;
  double next_snap;
  int64_t *ids;
  double *buf; /* 9 per sphere: x y z vx vy vz wx wy wz, de-interleaved */
  sf_csv *flow_csv;
  sf_pvd *particles_pvd;
  sf_sphere_diag *diag; /* fields, outlet profiles, surface (run_spheres_diag.h) */
  char dir[SF_PATH_MAX];
} run_state;

static double run_time(const run_state *r, int64_t step) {
  return (double)step * r->dt;
}

static sf_status join(char *out, const run_state *r, const char *name, sf_error *err) {
  return sf_path_join(out, SF_PATH_MAX, r->dir, name, err);
}

/* The silo of the case: sphere_silo.h's parameters from the keys (docs/discrete-3d.md, "The
 * run": the true-residual tolerance is numerics.nlgs_residual, or numerics.nlgs_tolerance
 * when that is 0). */
static sf_status silo_params(const sf_case *c, sf_sphere_silo_params *p, sf_error *err) {
  *p = sf_sphere_silo_default_params();
  sf_status s = sf_geometry_from_case(c, &p->geometry, err);
  if (s != SF_OK) return s;
  p->d = c->material.d;
  p->dispersion = c->material.dispersion;
  p->rho_p = c->material.rho_p;
  p->friction_particle = c->material.friction_particle;
  p->friction_wall = c->material.friction_wall;
  p->dt = sf_case_discrete_dt(c);
  p->theta = c->numerics.theta;
  p->tolerance =
      c->numerics.nlgs_residual > 0.0 ? c->numerics.nlgs_residual : c->numerics.nlgs_tolerance;
  p->max_iterations = c->numerics.nlgs_max_iterations;
  p->threads = c->numerics.threads > 0 ? c->numerics.threads : omp_get_max_threads();
  p->particles = c->numerics.particles;
  p->seed = c->numerics.seed;
  return SF_OK;
}

/* phi_b (top of this file): the spheres' volume inside the box over its volume. */
static double measure_phi_b(run_state *r) {
  const sf_sphere_silo_params *p = sf_sphere_silo_get_params(r->silo);
  if (p->geometry.shape == SF_SILO_CYL) return sf_run_spheres_cyl_phi_b(r->world, p, r->column_top);
  const double d_M = p->d * (1.0 + 0.5 * p->dispersion);
  const double x0 = 2.0 * d_M, x1 = p->geometry.L - 2.0 * d_M;
  const double y0 = 0.25 * r->column_top, y1 = 0.75 * r->column_top;
  if (!(x1 > x0) || !(y1 > y0)) return NAN;
  return sf_sphere_diag_box_fraction(r->silo, x0, x1, y0, y1);
}

static double column_top(run_state *r) {
  sf_spheres_bodies b = sf_spheres_get_bodies(r->world);
  double top = 0.0;
  for (int k = 0; k < b.n; k++) top = fmax(top, b.x[3 * k + 1] + b.r[k]);
  return top;
}

/* ---- checkpoints ----------------------------------------------------------------------- */

static sf_status write_checkpoint(run_state *r, sf_error *err) {
  char path[SF_PATH_MAX];
  sf_status s = join(path, r, "checkpoint.h5", err);
  if (s != SF_OK) return s;
  if (r->flow_csv && (s = sf_csv_flush(r->flow_csv, err)) != SF_OK) return s;
  sf_checkpoint_writer *cw = NULL;
  if ((s = sf_checkpoint_create(&cw, path, err)) != SF_OK) return s;
  if ((s = sf_sphere_silo_write_state(r->silo, cw, err)) ||
      (s = sf_checkpoint_set_string(cw, "model", "discrete-3d", err)) ||
      (s = sf_checkpoint_set_int64(cw, "run_step", r->step, err)) ||
      (s = sf_checkpoint_set_double(cw, "run_dt", r->dt, err)) ||
      (s = sf_checkpoint_set_double(cw, "phi_b", r->phi_b, err)) ||
      (s = sf_checkpoint_set_double(cw, "column_top", r->column_top, err)) ||
      (s = sf_checkpoint_set_int64(cw, "deposit_steps", r->deposit_steps, err)) ||
      (s = sf_checkpoint_set_int64(cw, "deposit_cached", r->deposit_cached, err)) ||
      (s = sf_checkpoint_set_double(cw, "row_sweeps", r->row_sweeps, err)) ||
      (s = sf_checkpoint_set_double(cw, "row_true", r->row_true, err)) ||
      (s = sf_checkpoint_set_double(cw, "row_contacts", r->row_contacts, err)) ||
      (s = sf_checkpoint_set_int64(cw, "row_capped", r->row_capped, err)) ||
      (s = sf_checkpoint_set_int64(cw, "row_steps", r->row_steps, err)) ||
      (s = sf_checkpoint_set_double(cw, "sweeps_sum", r->sweeps_sum, err)) ||
      (s = sf_checkpoint_set_double(cw, "true_sum", r->true_sum, err)) ||
      (s = sf_checkpoint_set_double(cw, "true_max", r->true_max, err)) ||
      (s = sf_checkpoint_set_double(cw, "contacts_sum", r->contacts_sum, err)) ||
      (s = sf_checkpoint_set_int64(cw, "capped_steps", r->capped, err)) ||
      (s = sf_checkpoint_set_int64(cw, "snap_index", r->snap_index, err)) ||
      (s = sf_checkpoint_set_double(cw, "next_snap", r->next_snap, err)) ||
      (s = sf_checkpoint_set_double(cw, "wall_seconds", r->wall_before + sf_wall_time() - r->wall0,
                                    err)) ||
      (s = sf_checkpoint_write_double(cw, "flow_rows", r->rows, (size_t)r->nrows * SF_NCOLS,
                                      err)) ||
      (s = sf_sphere_diag_write_state(r->diag, cw, err))) {
    sf_checkpoint_abort(&cw);
    return s;
  }
  return sf_checkpoint_commit(&cw, err);
}

static sf_status read_checkpoint(run_state *r, sf_error *err) {
  char path[SF_PATH_MAX];
  sf_status s = join(path, r, "checkpoint.h5", err);
  if (s != SF_OK) return s;
  sf_checkpoint_reader *cr = NULL;
  if ((s = sf_checkpoint_open(&cr, path, err)) != SF_OK) return s;
  char model[32] = "";
  double ck_dt = NAN;
  int64_t cached = 0;
  size_t nrows_len = 0;
  if ((s = sf_checkpoint_get_string(cr, "model", model, sizeof model, err)) ||
      (strcmp(model, "discrete-3d") != 0 &&
       (s = sf_error_set(err, SF_ERR_IO,
                         "%s: a checkpoint of the %s model, not of this case's "
                         "discrete-3d",
                         path, model))) ||
      (s = sf_sphere_silo_read_state(r->silo, cr, err)) ||
      (s = sf_checkpoint_get_int64(cr, "run_step", &r->step, err)) ||
      (s = sf_checkpoint_get_double(cr, "run_dt", &ck_dt, err)) ||
      (s = sf_checkpoint_get_double(cr, "phi_b", &r->phi_b, err)) ||
      (s = sf_checkpoint_get_double(cr, "column_top", &r->column_top, err)) ||
      (s = sf_checkpoint_get_int64(cr, "deposit_steps", &r->deposit_steps, err)) ||
      (s = sf_checkpoint_get_int64(cr, "deposit_cached", &cached, err)) ||
      (s = sf_checkpoint_get_double(cr, "row_sweeps", &r->row_sweeps, err)) ||
      (s = sf_checkpoint_get_double(cr, "row_true", &r->row_true, err)) ||
      (s = sf_checkpoint_get_double(cr, "row_contacts", &r->row_contacts, err)) ||
      (s = sf_checkpoint_get_int64(cr, "row_capped", &r->row_capped, err)) ||
      (s = sf_checkpoint_get_int64(cr, "row_steps", &r->row_steps, err)) ||
      (s = sf_checkpoint_get_double(cr, "sweeps_sum", &r->sweeps_sum, err)) ||
      (s = sf_checkpoint_get_double(cr, "true_sum", &r->true_sum, err)) ||
      (s = sf_checkpoint_get_double(cr, "true_max", &r->true_max, err)) ||
      (s = sf_checkpoint_get_double(cr, "contacts_sum", &r->contacts_sum, err)) ||
      (s = sf_checkpoint_get_int64(cr, "capped_steps", &r->capped, err)) ||
      (s = sf_checkpoint_get_int64(cr, "snap_index", &r->snap_index, err)) ||
      (s = sf_checkpoint_get_double(cr, "next_snap", &r->next_snap, err)) ||
      (s = sf_checkpoint_get_double(cr, "wall_seconds", &r->wall_before, err)) ||
      (s = sf_checkpoint_length(cr, "flow_rows", &nrows_len, err))) {
    sf_checkpoint_close(&cr);
    return s;
  }
  r->deposit_cached = cached != 0;
  /* every counter against its range: a corrupt one is refused here, not used */
  const char *bad = NULL;
  if (!(isfinite(ck_dt) && ck_dt == r->dt))
    bad = "run_dt (the case's numerics.dt differs)";
  else if (r->step < 0 || r->step > r->steps)
    bad = "run_step";
  else if (!(isgreater(r->phi_b, 0.0) && islessequal(r->phi_b, 1.0)))
    bad = "phi_b";
  else if (!(isgreater(r->column_top, 0.0) && islessequal(r->column_top, r->c->geometry.H)))
    bad = "column_top";
  else if (r->deposit_steps < 0 || r->snap_index < 0 || r->snap_index > r->step + 1 ||
           r->capped < 0 || r->capped > r->step || r->row_capped < 0 || r->row_steps < 0 ||
           r->row_steps > SF_ROW_EVERY)
    bad = "a step counter";
  else if (!isfinite(r->next_snap) || !isgreaterequal(r->wall_before, 0.0) ||
           !isgreaterequal(r->sweeps_sum, 0.0) || !isgreaterequal(r->true_sum, 0.0) ||
           !isgreaterequal(r->true_max, 0.0) || !isgreaterequal(r->contacts_sum, 0.0) ||
           !isgreaterequal(r->row_sweeps, 0.0) || !isgreaterequal(r->row_true, 0.0) ||
           !isgreaterequal(r->row_contacts, 0.0))
    bad = "next_snap, wall_seconds or a sum";
  else if (nrows_len % SF_NCOLS != 0 || nrows_len / SF_NCOLS > (size_t)r->rows_cap)
    bad = "flow_rows (they do not fit this case)";
  if (bad) {
    sf_checkpoint_close(&cr);
    return sf_error_set(err, SF_ERR_IO,
                        "%s: %s out of range (corrupt checkpoint, or one of another case)", path,
                        bad);
  }
  r->nrows = (int64_t)(nrows_len / SF_NCOLS);
  s = sf_checkpoint_read_double(cr, "flow_rows", r->rows, nrows_len, err);
  sf_checkpoint_close(&cr);
  return s;
}

/* ---- particle dumps -------------------------------------------------------------------- */

/* particles/particles_N.vtp at time t: id, radius, velocity and spin (3 components each). */
static sf_status write_particles(run_state *r, double t, sf_error *err) {
  sf_spheres_bodies b = sf_spheres_get_bodies(r->world);
  const size_t n = (size_t)b.n;
  double *x = r->buf, *y = x + n, *z = y + n, *vx = z + n, *vy = vx + n, *vz = vy + n, *wx = vz + n,
         *wy = wx + n, *wz = wy + n;
  for (size_t k = 0; k < n; k++) {
    x[k] = b.x[3 * k];
    y[k] = b.x[3 * k + 1];
    z[k] = b.x[3 * k + 2];
    vx[k] = b.v[3 * k];
    vy[k] = b.v[3 * k + 1];
    vz[k] = b.v[3 * k + 2];
    wx[k] = b.w[3 * k];
    wy[k] = b.w[3 * k + 1];
    wz[k] = b.w[3 * k + 2];
  }
  sf_vtk_particles vp = {.n = n,
                         .x = x,
                         .y = y,
                         .z = z,
                         .radius = b.r,
                         .vx = vx,
                         .vy = vy,
                         .vz = vz,
                         .spin = wz,
                         .spin_x = wx,
                         .spin_y = wy,
                         .id = r->ids};
  char rel[96], path[SF_PATH_MAX];
  snprintf(rel, sizeof rel, "particles/particles_%06lld.vtp", (long long)r->snap_index);
  sf_status s = join(path, r, rel, err);
  if (s == SF_OK) s = sf_vtk_write_particles(path, &vp, SF_VTK_RAW, err);
  if (s == SF_OK) s = sf_pvd_add(r->particles_pvd, t, rel, err);
  if (s == SF_OK) r->snap_index++;
  return s;
}

/* ---- results --------------------------------------------------------------------------- */

static sf_status write_results(run_state *r, const char *status_text, double wall, sf_error *err) {
  const sf_case *c = r->c;
  sf_steady_result sr;
  sf_status s = sf_run_rows_steady(r->rows, r->nrows, SF_NCOLS, 0, 1, &sr, err);
  if (s != SF_OK) return s;
  char status[200];
  if (status_text)
    snprintf(status, sizeof status, "%s", status_text);
  else if (!sr.found)
    snprintf(status, sizeof status, "no steady discharge: %s", sr.reason);
  else
    snprintf(status, sizeof status, "ok");
  const sf_sphere_silo_counters *k = sf_sphere_silo_get_counters(r->silo);
  const sf_sphere_silo_params *p = sf_sphere_silo_get_params(r->silo);
  const double steps_done = (double)(r->step > 0 ? r->step : 1);
  const double w0 = sr.found ? sr.t_start : 0.0, w1 = sr.found ? sr.t_end : run_time(r, r->step);
  const double mean_true = r->step > 0 ? r->true_sum / (double)r->step : NAN;
  const double max_true = r->step > 0 ? r->true_max : NAN;
  cJSON *j = cJSON_CreateObject();
  if (!j) return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  if (sf_summary_add_case(j, c) || sf_json_set_number(j, "phi_b", r->phi_b) ||
      sf_summary_add_flow(j, c, r->phi_b, sr.found, sr.rate, sr.rate_stderr, sr.t_start,
                          sr.t_end) ||
      sf_json_set_string(j, "status", status) || sf_json_set_int(j, "steps", r->step) ||
      sf_json_set_number(j, "t_end", run_time(r, r->step)) ||
      sf_json_set_int(j, "particles", p->particles) ||
      sf_json_set_number(j, "wall_seconds", wall) ||
      sf_json_set_number(j, "wall_seconds_per_step", wall / steps_done) ||
      sf_summary_add_state_hash(j, sf_spheres_state_hash(r->world)) ||
      sf_json_set_number(j, "mass_out", k->mass_out) ||
      sf_json_set_int(j, "spheres_out", k->spheres_out) ||
      sf_json_set_int(j, "reinserted", k->reinserted) ||
      sf_json_set_number(j, "solver_tolerance", p->tolerance) ||
      sf_json_set_int(j, "solver_max_iterations", p->max_iterations) ||
      sf_json_set_number(j, "mean_iterations", r->sweeps_sum / steps_done) ||
      sf_json_set_int(j, "max_iterations_hit", r->capped) ||
      sf_json_set_number(j, "mean_true_residual", mean_true) ||
      sf_json_set_number(j, "max_true_residual", max_true) ||
      sf_json_set_number(j, "mean_contacts", r->contacts_sum / steps_done) ||
      sf_json_set_number(j, "theta", p->theta) || sf_json_set_number(j, "dt", r->dt) ||
      sf_json_set_number(j, "dt_star", r->dt / sqrt(p->d / p->geometry.g)) ||
      sf_json_set_int(j, "threads", sf_spheres_get_params(r->world)->threads) ||
      sf_json_set_int(j, "deposition_steps", r->deposit_steps) ||
      sf_json_set_bool(j, "packing_from_cache", r->deposit_cached) ||
      sf_json_set_number(j, "column_height", r->column_top) ||
      sf_json_set_number(j, "outlet_plane_x", sf_sphere_silo_x_out(r->silo))) {
    cJSON_Delete(j);
    return sf_error_set(err, SF_ERR_NOMEM, "out of memory building summary.json");
  }
  if ((s = sf_sphere_diag_results(r->diag, sr.found, w0, w1, j, err)) != SF_OK) {
    cJSON_Delete(j);
    return s;
  }
  char path[SF_PATH_MAX];
  if ((s = join(path, r, "summary.json", err)) == SF_OK) s = sf_json_write_file(j, path, err);
  cJSON_Delete(j);
  if (s != SF_OK) return s;
  if (sr.found)
    sf_log_info(r->env->log,
                "Q = %.5g +- %.2g kg/s, phi_b = %.4f, %.1f sweeps per step, %lld capped steps, "
                "true residual mean %.2g max %.2g (tolerance %.2g): %s",
                sr.rate, sr.rate_stderr, r->phi_b, r->sweeps_sum / steps_done, (long long)r->capped,
                mean_true, max_true, p->tolerance, status);
  else
    sf_log_info(r->env->log, "no flow rate, phi_b = %.4f, %.1f sweeps per step: %s", r->phi_b,
                r->sweeps_sum / steps_done, status);
  /* No success without a result (docs/outputs.md): neither a steady window nor a clog is
   * SF_ERR_NO_RESULT (exit status 3), the outputs kept. */
  if (!status_text && !sr.found)
    return sf_error_set(err, SF_ERR_NO_RESULT,
                        "%s; no flow rate (summary.json status says so, the outputs are kept in "
                        "%s; a longer numerics.t_end may reach one)",
                        status, r->env->dir);
  return SF_OK;
}

/* ---- the run --------------------------------------------------------------------------- */

static void run_free(run_state *r) {
  sf_error e;
  sf_csv_close(&r->flow_csv, &e);
  sf_pvd_destroy(&r->particles_pvd);
  sf_sphere_diag_destroy(&r->diag);
  free(r->ids);
  free(r->buf);
  free(r->rows);
  sf_sphere_silo_destroy(&r->silo);
}

/* The flow row after step r->step (flow.csv), and the reset of the row's accumulators. */
static sf_status write_row(run_state *r, sf_error *err) {
  const sf_sphere_silo_counters *k = sf_sphere_silo_get_counters(r->silo);
  const double t1 = run_time(r, r->step);
  const double prev_t = r->nrows > 0 ? r->rows[(r->nrows - 1) * SF_NCOLS] : 0.0;
  const double prev_out = r->nrows > 0 ? r->rows[(r->nrows - 1) * SF_NCOLS + 1] : 0.0;
  const double nstep = (double)(r->row_steps > 0 ? r->row_steps : 1);
  SF_ASSERT(r->nrows < r->rows_cap);
  double *row = r->rows + r->nrows * SF_NCOLS;
  row[0] = t1;
  row[1] = k->mass_out;
  row[2] = t1 > prev_t ? sf_sphere_silo_flow_rate(prev_out, prev_t, k->mass_out, t1) : 0.0;
  row[3] = (double)k->spheres_out;
  row[4] = r->row_sweeps / nstep;
  row[5] = r->row_true;
  row[6] = r->row_contacts / nstep;
  row[7] = (double)r->row_capped;
  sf_status s = sf_csv_write_row(r->flow_csv, row, SF_NCOLS, err);
  if (s != SF_OK) return s;
  r->nrows++;
  r->row_sweeps = r->row_true = r->row_contacts = 0.0;
  r->row_capped = r->row_steps = 0;
  return SF_OK;
}

/* Deposition through the packing cache, the column's top and phi_b, then the opening. */
static sf_status deposit(run_state *r, sf_error *err) {
  char cache[SF_PATH_MAX];
  sf_error ce;
  const char *cache_dir = NULL;
  if (sf_packing_cache_dir(cache, sizeof cache, &ce) == SF_OK)
    cache_dir = cache;
  else
    sf_log_warn(r->env->log, "no packing cache: %s", ce.message);
  sf_sphere_deposit_info di;
  sf_status s = sf_sphere_silo_deposit_cached(r->silo, cache_dir, r->env->log,
                                              r->env->stop_requested, &di, &r->deposit_cached, err);
  if (s != SF_OK) return s;
  if (!di.settled)
    sf_log_warn(r->env->log,
                "the deposit did not settle in %d steps (kinetic energy per sphere %.3g m g d): "
                "opening it anyway",
                di.steps, di.energy);
  r->deposit_steps = di.steps;
  r->column_top = column_top(r);
  r->phi_b = measure_phi_b(r);
  const double o_top = r->c->orifice.y0 + r->c->orifice.D;
  /* quiet comparisons: phi_b is NaN when the box is empty (Debug builds trap ordered ones) */
  if (!(isgreater(r->phi_b, 0.0) && islessequal(r->phi_b, 1.0)) || !(r->column_top > o_top))
    return sf_error_set(err, SF_ERR_NO_RESULT,
                        "the deposit's column reaches %.4g m (phi_b = %.3g): too low to measure "
                        "phi_b or to cover the window's top at %.4g m; more numerics.particles",
                        r->column_top, r->phi_b, o_top);
  sf_log_info(r->env->log, "deposit: %d spheres, column top %.4g m, phi_b = %.4f%s",
              r->c->numerics.particles, r->column_top, r->phi_b,
              r->deposit_cached ? " (from the packing cache)" : "");
  sf_sphere_silo_open(r->silo);
  return SF_OK;
}

sf_status sf_run_spheres_until(const sf_case *c, const sf_run_env *env, int64_t stop_at_step,
                               sf_error *err) {
  run_state r;
  memset(&r, 0, sizeof r);
  r.wall0 = sf_wall_time();
  r.c = c;
  r.env = env;
  snprintf(r.dir, sizeof r.dir, "%s", env->dir);
  sf_status s = sf_run_check_memory(c, err);
  if (s != SF_OK) return s;
  sf_sphere_silo_params sp;
  if ((s = silo_params(c, &sp, err)) != SF_OK ||
      (s = sf_sphere_silo_create(&sp, &r.silo, err)) != SF_OK)
    return s;
  r.world = sf_sphere_silo_world(r.silo);
  r.dt = sp.dt;
  r.steps = c->numerics.steps > 0 ? c->numerics.steps : llround(c->numerics.t_end / r.dt);
  r.rows_cap = r.steps / SF_ROW_EVERY + 2;
  const size_t n = (size_t)sp.particles;
  r.rows = calloc((size_t)r.rows_cap * SF_NCOLS, sizeof(double));
  r.ids = malloc((n + 1) * sizeof *r.ids);
  r.buf = malloc((9 * n + 1) * sizeof(double));
  if (!r.rows || !r.ids || !r.buf) {
    run_free(&r);
    return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  }
  /* a sphere's id is its index: re-insertion moves a sphere and keeps its index */
  for (size_t k = 0; k < n; k++) r.ids[k] = (int64_t)k;
  const double particle_interval = c->output.particle_interval;
  if (env->resume) {
    if ((s = read_checkpoint(&r, err)) != SF_OK) {
      run_free(&r);
      return s;
    }
    sf_log_info(env->log, "resumed at step %lld of %lld (t = %.4g s)", (long long)r.step,
                (long long)r.steps, run_time(&r, r.step));
  } else {
    if ((s = deposit(&r, err)) != SF_OK) {
      run_free(&r);
      return s;
    }
    r.next_snap = 0.0;
  }
  char path[SF_PATH_MAX];
  if ((s = join(path, &r, "checkpoint.h5", err)) != SF_OK ||
      (s = sf_sphere_diag_create(&r.diag, c, r.silo, r.dir, r.column_top, r.phi_b, r.steps,
                                 run_time(&r, r.steps), env->resume ? path : NULL, err)) != SF_OK) {
    run_free(&r);
    return s;
  }
  if ((particle_interval > 0.0 &&
       ((s = sf_rundir_subdir(r.dir, "particles", NULL, 0, err)) != SF_OK ||
        (s = join(path, &r, "particles.pvd", err)) != SF_OK ||
        (s = sf_pvd_open(&r.particles_pvd, path, env->resume, err)) != SF_OK)) ||
      (s = sf_run_rows_rewrite(r.dir, "flow.csv", flow_header, r.rows, r.nrows, SF_NCOLS,
                               &r.flow_csv, err)) != SF_OK) {
    run_free(&r);
    return s;
  }
  const double t_clog = fmax(0.5, 20.0 * sqrt(c->orifice.D / c->geometry.g));
  if (!env->resume)
    sf_log_info(env->log,
                "sphere silo: %d spheres, L = %g m, W = %g m, H = %g m, D = %g m, y0 = %g m, "
                "outlet plane x = %g m, %lld steps of %g s, theta = %g, true-residual tolerance "
                "%g (cap %d), %d thread(s); clogged after %.3g s without a sphere out",
                sp.particles, sp.geometry.L, sp.geometry.W, sp.geometry.H, sp.geometry.orifice.D,
                sp.geometry.orifice.y0, sf_sphere_silo_x_out(r.silo), (long long)r.steps, r.dt,
                sp.theta, sp.tolerance, sp.max_iterations, sp.threads, t_clog);
  const double ck_interval = c->output.checkpoint_interval;
  double last_ck = sf_wall_time();
  sf_progress prog;
  sf_progress_begin(&prog, NULL, "discrete-3d", (double)r.step, (double)r.steps, env->quiet);
  sf_progress_set_status_file(&prog, env->progress_file, (double)r.step);
  const char *status_text = NULL;
  for (;;) {
    /* the dump due at this step's time (t = 0: the opening) */
    const double t = run_time(&r, r.step);
    if (particle_interval > 0.0 && t >= r.next_snap - 1e-9 * r.dt) {
      if ((s = write_particles(&r, t, err)) != SF_OK) break;
      r.next_snap += particle_interval;
    }
    if ((s = sf_sphere_diag_outputs_due(r.diag, t, r.dt, err)) != SF_OK) break;
    if (r.step >= r.steps) break;
    if (sf_sphere_silo_clogged(r.silo, t_clog)) {
      status_text = "clogged";
      sf_log_info(env->log, "clogged: no sphere crossed the outlet for %.3g s (t = %.4g s)", t_clog,
                  t);
      break;
    }
    if (*env->stop_requested || r.step == stop_at_step) {
      sf_progress_end(&prog, (double)r.step);
      s = write_checkpoint(&r, err);
      if (s == SF_OK)
        s = sf_error_set(err, SF_ERR_INTERRUPTED,
                         "interrupted at t = %.4g s (step %lld of %lld); checkpoint written", t,
                         (long long)r.step, (long long)r.steps);
      run_free(&r);
      return s;
    }
    sf_sphere_silo_step_info si;
    if ((s = sf_sphere_silo_step(r.silo, &si, err)) != SF_OK) {
      /* a failed re-insertion may have moved spheres: the last state saved stays the last
       * periodic checkpoint, if any */
      sf_progress_end(&prog, (double)r.step);
      char msg[sizeof err->message];
      snprintf(msg, sizeof msg, "%s", err->message);
      sf_error_set(err, s, "%s (step %lld, t = %.6g s)", msg, (long long)r.step, t);
      run_free(&r);
      return s;
    }
    r.step++;
    r.row_steps++;
    sf_sphere_diag_after_step(r.diag, &si, t, run_time(&r, r.step), r.step);
    const double sweeps = si.world.solve.iterations, truth = si.world.solve.residual;
    r.sweeps_sum += sweeps;
    r.row_sweeps += sweeps;
    r.contacts_sum += si.world.contacts;
    r.row_contacts += si.world.contacts;
    r.true_sum += truth;
    r.true_max = fmax(r.true_max, truth);
    r.row_true = fmax(r.row_true, truth);
    if (!si.world.solve.converged) {
      r.capped++;
      r.row_capped++;
    }
    const bool last = r.step == r.steps || sf_sphere_silo_clogged(r.silo, t_clog);
    if (r.step % SF_ROW_EVERY == 0 || last) {
      if ((s = write_row(&r, err)) != SF_OK) break;
      char extra[96];
      snprintf(extra, sizeof extra, "Q_i = %.3g g/s, %.0f sweeps/step",
               1e3 * r.rows[(r.nrows - 1) * SF_NCOLS + 2], r.rows[(r.nrows - 1) * SF_NCOLS + 4]);
      sf_progress_update(&prog, (double)r.step, extra);
    }
    if (ck_interval > 0.0 && sf_wall_time() - last_ck > ck_interval) {
      if ((s = write_checkpoint(&r, err)) != SF_OK) break;
      last_ck = sf_wall_time();
    }
  }
  sf_progress_end(&prog, (double)r.step);
  if (s != SF_OK) {
    run_free(&r);
    return s;
  }
  if (r.capped > 0)
    sf_log_warn(env->log,
                "%lld of %lld steps stopped at the cap of %d sweeps without reaching the "
                "true-residual tolerance %g (docs/discrete-3d.md, \"Stopping rule\")",
                (long long)r.capped, (long long)r.step, sp.max_iterations, sp.tolerance);
  if ((s = write_checkpoint(&r, err)) != SF_OK || (s = sf_csv_close(&r.flow_csv, err)) != SF_OK) {
    run_free(&r);
    return s;
  }
  s = write_results(&r, status_text, r.wall_before + sf_wall_time() - r.wall0, err);
  if (s == SF_OK) s = sf_run_drop_checkpoint(c, env->dir, err);
  run_free(&r);
  return s;
}
