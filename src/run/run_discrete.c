/* run_discrete.c — the driver of the discrete model: 2D contact dynamics of disks in the
 * lateral-orifice silo (solver: src/discrete; set-up and rules: silo_discrete.h).
 *
 * Stages: deposition (or the packing cache, or the checkpoint on --resume) -> opening ->
 * time loop { silo step (world step, outlet crossings, re-insertion, count and mass check);
 * outlet profile sample (every step) and coarse-grained field sample (every
 * SF_FIELD_EVERY steps) into window accumulators (diagnostics.h); a flow.csv row every
 * SF_ROW_EVERY steps; snapshots every output.field_interval (particles with ids and contact
 * forces, force chains, coarse-grained fields); free-surface profiles every
 * output.surface_interval; checkpoints every output.checkpoint_interval wall seconds and on
 * SIGINT/SIGTERM; clogging check } -> steady window of the cumulative outflow (steady.h) ->
 * outlet.csv, mean fields (.vti, the continuum's format), figures, summary.json (last).
 *
 * Definitions. Time t counts from the opening. Masses are per metre of thickness (rho_p
 * times disk area, kg/m); Q is the steady slope of the cumulative net mass that crossed the
 * outlet line x_out, in kg/(m s); Q_hb = Q / (rho_p phi_b sqrt(g) D^1.5) with phi_b measured
 * after deposition. Outlet profiles on x = x_out in bins of y/R (R = D/2, y from the outlet
 * centre): phi = time-mean covered fraction, u, v, |u| = coverage-weighted means; phi_mean =
 * mean of phi over the bins, u_mean, v_mean = coverage-weighted means over the whole outlet
 * (so that Q ~ rho_p phi_mean u_mean D). Clogging: no disk has crossed for
 * max(0.5 s, 20 sqrt(D/g)): the run ends with status "clogged" (a result).
 * Coarse-grained fields (coarse_grain.h): cells of size d over [0, L] x [0, H] (H: top of the
 * deposited column); solid fraction = exact disk area in the cell / cell area; velocity =
 * mass-weighted mean; Cauchy stress (tension positive) = kinetic + contact part, the branch
 * vectors split between cells by length; snapshots and the mean over the steady window.
 * Particle ids are the disks' indices, which re-insertion keeps. Streamlines and the stagnant zone
 * (speed below 1 % of the coverage-weighted mean outlet speed) of those mean fields, with
 * the continuum's analysis (flow_field.h; cells with phi >= phi_b / 2 hold grains). */
#define _POSIX_C_SOURCE 200809L
#include "run/run_discrete.h"

#include <limits.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "core/progress.h"
#include "io/rundir.h"
#include "io/summary.h"
#include "run/flow_field.h"
#include "run/packing_cache.h"
#include "run/run_rows.h"
#include "run/run_spheres.h"
#include "siloflow/assert.h"
#include "siloflow/checkpoint.h"
#include "siloflow/coarse_grain.h"
#include "siloflow/csv.h"
#include "siloflow/diagnostics.h"
#include "siloflow/figure.h"
#include "siloflow/silo_discrete.h"
#include "siloflow/steady.h"
#include "siloflow/vtk.h"

enum { SF_ROW_EVERY = 20, SF_FIELD_EVERY = 10, SF_INTERVALS = 40, SF_NCOLS = 12 };
/* flow rows of a checkpoint written before the max_true_residual column */
enum { SF_NCOLS_OLD = 11 };

/* The time step in the model's own time unit sqrt(d/g) (summary.json `dt_star`), and the value
 * up to which the discharge was measured to be converged in dt (docs/discrete.md, "Froude
 * scaling and the time step": dt* = 0.020 and 0.010 agree within the statistics, 0.035 does not).
 */
#define DT_STAR_RESOLVED 0.021
static double dt_star(const sf_case *c, double dt) {
  return dt / sqrt(c->material.d / c->geometry.g);
}

/* The contact solver's stopping rule, for the log. */
static const char *stop_rule_name(double residual) {
  return residual > 0.0 ? "true residual" : "impulse change";
}
static double stop_rule_value(double residual, double tolerance) {
  return residual > 0.0 ? residual : tolerance;
}

static const char *const flow_header =
    "t,inside,outflow,Q_i,column_height,disks_inside,mean_iterations,max_residual,mean_contacts,"
    "unconverged,reinserted,max_true_residual";

typedef struct run_state {
  const sf_case *c;
  const sf_run_env *env;
  sf_silo *silo;
  sf_dem *world;
  int64_t steps, step; /* target and done since opening */
  double dt, phi_b, column_top;
  /* the time of step n is t_base + (n - step_base) dt: 0 and 0 unless a --resume changed dt
   * (then the checkpoint's time and step) */
  double t_base;
  int64_t step_base;
  double window_end; /* end of the accumulators' time window (fixed by the first segment) */
  double wall0,
      wall_before; /* this process's start; wall seconds of the earlier segments (--resume) */
  int deposit_steps;
  bool deposit_cached;
  /* per-row accumulators */
  double row_it, row_res, row_contacts;
  int64_t row_unconverged, row_reinserted, row_steps;
  /* totals */
  double it_sum, contacts_sum;
  double res_sum; /* final e_k summed over res_steps steps (all of them, unless resumed from an
                   * older checkpoint without it) */
  int64_t res_steps;
  /* the true residual (contact.h) of the final iterates: the row's maximum, the sum and the
   * maximum over true_steps steps, and the residual checks */
  double row_true, true_sum, true_max, checks_sum;
  int64_t true_steps;
  int64_t capped;
  double t_last_flux;
  /* flow rows */
  int64_t nrows, rows_cap;
  double *rows;
  /* window accumulators */
  int bins, fnx, fny;
  double fH;
  sf_window_acc *outlet_acc, *field_acc;
  double *outlet_buf, *field_buf;
  /* snapshots */
  int64_t snap_index;
  double next_snap;
  int png_index;
  /* per-disk and per-contact buffers of the snapshots: ids, resultant contact forces and
   * active contacts per disk (n each); force-chain segments (contact capacity each) */
  int64_t *ids;
  double *force_x, *force_y, *coordination;
  double *seg; /* 10 arrays of the contact capacity: x0 y0 x1 y1 f_n f_t fx fy id_i id_j */
  int seg_cap;
  /* free-surface profiles: rows of SF_SURFACE_COLS, one per strip and profile */
  int64_t surface_index, nsurface, surface_cap;
  double *surface_rows;
  double *surface_top, *surface_fill; /* fnx each */
  /* outputs */
  sf_csv *flow_csv, *surface_csv;
  sf_pvd *particles_pvd, *fields_pvd, *chains_pvd;
  sf_plotter *plotter;
  char dir[SF_PATH_MAX];
} run_state;

static double run_time(const run_state *r, int64_t step) {
  return r->t_base + (double)(step - r->step_base) * r->dt;
}

static sf_status join(char *out, const run_state *r, const char *name, sf_error *err) {
  return sf_path_join(out, SF_PATH_MAX, r->dir, name, err);
}

/* ---- checkpoints ----------------------------------------------------------------------- */

static sf_status write_checkpoint(run_state *r, sf_error *err) {
  char path[SF_PATH_MAX];
  sf_status s = join(path, r, "checkpoint.h5", err);
  if (s != SF_OK) return s;
  if (r->flow_csv && (s = sf_csv_flush(r->flow_csv, err)) != SF_OK) return s;
  if (r->surface_csv && (s = sf_csv_flush(r->surface_csv, err)) != SF_OK) return s;
  sf_checkpoint_writer *cw = NULL;
  if ((s = sf_checkpoint_create(&cw, path, err)) != SF_OK) return s;
  sf_silo_counters *k = sf_silo_get_counters(r->silo);
  size_t nin = (size_t)SF_INTERVALS;
  if ((s = sf_silo_write_state(r->silo, cw, err)) ||
      (s = sf_checkpoint_set_string(cw, "model", "discrete", err)) ||
      (s = sf_checkpoint_set_int64(cw, "run_step", r->step, err)) ||
      (s = sf_checkpoint_set_double(cw, "run_t", run_time(r, r->step), err)) ||
      (s = sf_checkpoint_set_double(cw, "run_dt", r->dt, err)) ||
      (s = sf_checkpoint_set_double(cw, "time_base_t", r->t_base, err)) ||
      (s = sf_checkpoint_set_int64(cw, "time_base_step", r->step_base, err)) ||
      (s = sf_checkpoint_set_double(cw, "window_end", r->window_end, err)) ||
      (s = sf_checkpoint_set_int64(cw, "row_steps", r->row_steps, err)) ||
      (s = sf_checkpoint_set_double(cw, "mass_out", k->mass_out, err)) ||
      (s = sf_checkpoint_set_int64(cw, "disks_out", k->disks_out, err)) ||
      (s = sf_checkpoint_set_int64(cw, "reinserted", k->reinserted, err)) ||
      (s = sf_checkpoint_set_double(cw, "phi_b", r->phi_b, err)) ||
      (s = sf_checkpoint_set_double(cw, "column_top", r->column_top, err)) ||
      (s = sf_checkpoint_set_int64(cw, "deposit_steps", r->deposit_steps, err)) ||
      (s = sf_checkpoint_set_int64(cw, "deposit_cached", r->deposit_cached, err)) ||
      (s = sf_checkpoint_set_double(cw, "row_it", r->row_it, err)) ||
      (s = sf_checkpoint_set_double(cw, "row_res", r->row_res, err)) ||
      (s = sf_checkpoint_set_double(cw, "row_contacts", r->row_contacts, err)) ||
      (s = sf_checkpoint_set_int64(cw, "row_unconverged", r->row_unconverged, err)) ||
      (s = sf_checkpoint_set_int64(cw, "row_reinserted", r->row_reinserted, err)) ||
      (s = sf_checkpoint_set_double(cw, "it_sum", r->it_sum, err)) ||
      (s = sf_checkpoint_set_double(cw, "contacts_sum", r->contacts_sum, err)) ||
      (s = sf_checkpoint_set_int64(cw, "capped", r->capped, err)) ||
      (s = sf_checkpoint_set_double(cw, "res_sum", r->res_sum, err)) ||
      (s = sf_checkpoint_set_int64(cw, "res_steps", r->res_steps, err)) ||
      (s = sf_checkpoint_set_double(cw, "row_true", r->row_true, err)) ||
      (s = sf_checkpoint_set_double(cw, "true_sum", r->true_sum, err)) ||
      (s = sf_checkpoint_set_double(cw, "true_max", r->true_max, err)) ||
      (s = sf_checkpoint_set_double(cw, "checks_sum", r->checks_sum, err)) ||
      (s = sf_checkpoint_set_int64(cw, "true_steps", r->true_steps, err)) ||
      (s = sf_checkpoint_set_int64(cw, "flow_cols", SF_NCOLS, err)) ||
      (s = sf_checkpoint_set_double(cw, "t_last_flux", r->t_last_flux, err)) ||
      (s = sf_checkpoint_set_int64(cw, "snap_index", r->snap_index, err)) ||
      (s = sf_checkpoint_set_double(cw, "next_snap", r->next_snap, err)) ||
      (s = sf_checkpoint_set_int64(cw, "png_index", r->png_index, err)) ||
      (s = sf_checkpoint_set_int64(cw, "surface_index", r->surface_index, err)) ||
      (s = sf_checkpoint_write_double(cw, "surface_rows", r->surface_rows,
                                      (size_t)r->nsurface * SF_SURFACE_COLS, err)) ||
      (s = sf_checkpoint_set_double(cw, "wall_seconds", r->wall_before + sf_wall_time() - r->wall0,
                                    err)) ||
      (s = sf_checkpoint_write_double(cw, "flow_rows", r->rows, (size_t)r->nrows * SF_NCOLS,
                                      err)) ||
      (s = sf_checkpoint_write_double(cw, "outlet/sums", r->outlet_acc->sums,
                                      nin * r->outlet_acc->width, err)) ||
      (s = sf_checkpoint_write_double(cw, "outlet/covered", r->outlet_acc->covered, nin, err)) ||
      (s = sf_checkpoint_write_double(cw, "fields/sums", r->field_acc->sums,
                                      nin * r->field_acc->width, err)) ||
      (s = sf_checkpoint_write_double(cw, "fields/covered", r->field_acc->covered, nin, err))) {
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
  sf_silo_counters *k = sf_silo_get_counters(r->silo);
  int64_t dep = 0, cached = 0, png = 0;
  size_t nrows_len = 0, nin = (size_t)SF_INTERVALS;
  if ((s = sf_silo_read_state(r->silo, cr, err)) ||
      (s = sf_checkpoint_get_int64(cr, "run_step", &r->step, err)) ||
      (s = sf_checkpoint_get_double(cr, "mass_out", &k->mass_out, err)) ||
      (s = sf_checkpoint_get_int64(cr, "disks_out", &k->disks_out, err)) ||
      (s = sf_checkpoint_get_int64(cr, "reinserted", &k->reinserted, err)) ||
      (s = sf_checkpoint_get_double(cr, "phi_b", &r->phi_b, err)) ||
      (s = sf_checkpoint_get_double(cr, "column_top", &r->column_top, err)) ||
      (s = sf_checkpoint_get_int64(cr, "deposit_steps", &dep, err)) ||
      (s = sf_checkpoint_get_int64(cr, "deposit_cached", &cached, err)) ||
      (s = sf_checkpoint_get_double(cr, "row_it", &r->row_it, err)) ||
      (s = sf_checkpoint_get_double(cr, "row_res", &r->row_res, err)) ||
      (s = sf_checkpoint_get_double(cr, "row_contacts", &r->row_contacts, err)) ||
      (s = sf_checkpoint_get_int64(cr, "row_unconverged", &r->row_unconverged, err)) ||
      (s = sf_checkpoint_get_int64(cr, "row_reinserted", &r->row_reinserted, err)) ||
      (s = sf_checkpoint_get_double(cr, "it_sum", &r->it_sum, err)) ||
      (s = sf_checkpoint_get_double(cr, "contacts_sum", &r->contacts_sum, err)) ||
      (s = sf_checkpoint_get_int64(cr, "capped", &r->capped, err)) ||
      (s = sf_checkpoint_get_double(cr, "t_last_flux", &r->t_last_flux, err)) ||
      (s = sf_checkpoint_get_int64(cr, "snap_index", &r->snap_index, err)) ||
      (s = sf_checkpoint_get_double(cr, "next_snap", &r->next_snap, err)) ||
      (s = sf_checkpoint_get_int64(cr, "png_index", &png, err)) ||
      (s = sf_checkpoint_length(cr, "flow_rows", &nrows_len, err))) {
    sf_checkpoint_close(&cr);
    return s;
  }
  /* the wall time of the earlier segments; a checkpoint written before siloflow kept it has none
   * (summary.json then counts this segment only, and says so in the log) */
  if (sf_checkpoint_get_double(cr, "wall_seconds", &r->wall_before, NULL) != SF_OK ||
      !(r->wall_before >= 0.0)) {
    r->wall_before = 0.0;
    sf_log_warn(r->env->log,
                "%s has no wall_seconds (an older siloflow wrote it): the run's wall_seconds "
                "will count the time from this resume only",
                path);
  }
  /* likewise the final residuals: then the mean covers the steps from this resume on */
  if (sf_checkpoint_get_double(cr, "res_sum", &r->res_sum, NULL) != SF_OK ||
      sf_checkpoint_get_int64(cr, "res_steps", &r->res_steps, NULL) != SF_OK) {
    r->res_sum = 0.0;
    r->res_steps = 0;
    sf_log_warn(r->env->log,
                "%s has no res_sum (an older siloflow wrote it): mean_final_residual "
                "will cover the steps from this resume only",
                path);
  }
  /* the free-surface profiles; a checkpoint of an older siloflow has none (then they start
   * at this resume) */
  size_t nsurf_len = 0;
  if (sf_checkpoint_get_int64(cr, "surface_index", &r->surface_index, NULL) != SF_OK ||
      sf_checkpoint_length(cr, "surface_rows", &nsurf_len, NULL) != SF_OK) {
    r->surface_index = -1; /* the next profile is the first due after this resume */
    nsurf_len = 0;
  }
  if (nsurf_len % SF_SURFACE_COLS != 0 || nsurf_len / SF_SURFACE_COLS > (size_t)r->surface_cap ||
      r->surface_index < -1 || r->surface_index > r->step + 1) {
    sf_checkpoint_close(&cr);
    return sf_error_set(err, SF_ERR_IO,
                        "%s: surface_rows (%zu values) or surface_index out of range (corrupt "
                        "checkpoint, or one of another case)",
                        path, nsurf_len);
  }
  r->nsurface = (int64_t)(nsurf_len / SF_SURFACE_COLS);
  if (nsurf_len > 0 && (s = sf_checkpoint_read_double(cr, "surface_rows", r->surface_rows,
                                                      nsurf_len, err)) != SF_OK) {
    sf_checkpoint_close(&cr);
    return s;
  }
  /* likewise the true residuals */
  if (sf_checkpoint_get_double(cr, "true_sum", &r->true_sum, NULL) != SF_OK ||
      sf_checkpoint_get_double(cr, "true_max", &r->true_max, NULL) != SF_OK ||
      sf_checkpoint_get_double(cr, "row_true", &r->row_true, NULL) != SF_OK ||
      sf_checkpoint_get_double(cr, "checks_sum", &r->checks_sum, NULL) != SF_OK ||
      sf_checkpoint_get_int64(cr, "true_steps", &r->true_steps, NULL) != SF_OK) {
    r->true_sum = r->true_max = r->row_true = r->checks_sum = 0.0;
    r->true_steps = 0;
    sf_log_warn(r->env->log,
                "%s has no true residuals (an older siloflow wrote it): mean_true_residual "
                "will cover the steps from this resume only",
                path);
  }
  int64_t flow_cols = SF_NCOLS_OLD;
  if (sf_checkpoint_get_int64(cr, "flow_cols", &flow_cols, NULL) != SF_OK) flow_cols = SF_NCOLS_OLD;
  /* steps since the last flow row; an older checkpoint has none: from the rows' times */
  bool have_row_steps = sf_checkpoint_get_int64(cr, "row_steps", &r->row_steps, NULL) == SF_OK;
  r->deposit_steps = (int)dep;
  r->deposit_cached = cached != 0;
  r->png_index = (int)png;
  /* every counter against its range: a corrupt one is refused here, not used */
  const char *bad = NULL;
  if (r->step < 0 || r->step > r->steps)
    bad = "run_step";
  else if (!(isfinite(k->mass_out) && k->mass_out >= 0.0))
    bad = "mass_out";
  else if (k->disks_out < 0)
    bad = "disks_out";
  else if (k->reinserted < 0)
    bad = "reinserted";
  else if (!(r->phi_b > 0.0 && r->phi_b <= 1.0))
    bad = "phi_b";
  else if (dep < 0 || dep > INT_MAX)
    bad = "deposit_steps";
  else if (r->snap_index < 0 || r->snap_index > r->step + 1)
    bad = "snap_index";
  else if (png < 0 || png > INT_MAX || png > r->step + 1)
    bad = "png_index";
  else if (!isfinite(r->next_snap) || !isfinite(r->t_last_flux))
    bad = "next_snap or t_last_flux";
  else if (r->capped < 0 || r->row_unconverged < 0 || r->row_reinserted < 0)
    bad = "a step counter";
  if (bad) {
    sf_checkpoint_close(&cr);
    return sf_error_set(err, SF_ERR_IO,
                        "%s: %s out of range (corrupt checkpoint, or one of another case)", path,
                        bad);
  }
  const size_t ncols = (size_t)flow_cols;
  if ((flow_cols != SF_NCOLS && flow_cols != SF_NCOLS_OLD) || nrows_len % ncols != 0 ||
      nrows_len / ncols > (size_t)r->rows_cap) {
    sf_checkpoint_close(&cr);
    return sf_error_set(err, SF_ERR_IO, "%s: flow rows do not fit this case", path);
  }
  r->nrows = (int64_t)(nrows_len / ncols);
  if (!have_row_steps) r->row_steps = -1; /* set below, from the last row */
  if ((s = sf_checkpoint_read_double(cr, "flow_rows", r->rows, nrows_len, err)) ||
      (s = sf_checkpoint_read_double(cr, "outlet/sums", r->outlet_acc->sums,
                                     nin * r->outlet_acc->width, err)) ||
      (s = sf_checkpoint_read_double(cr, "outlet/covered", r->outlet_acc->covered, nin, err)) ||
      (s = sf_checkpoint_read_double(cr, "fields/sums", r->field_acc->sums,
                                     nin * r->field_acc->width, err)) ||
      (s = sf_checkpoint_read_double(cr, "fields/covered", r->field_acc->covered, nin, err))) {
    sf_checkpoint_close(&cr);
    return s;
  }
  sf_checkpoint_close(&cr);
  if (ncols == SF_NCOLS_OLD) /* spread the old rows out, the new column unknown */
    for (int64_t row = r->nrows - 1; row >= 0; row--) {
      memmove(r->rows + row * SF_NCOLS, r->rows + row * SF_NCOLS_OLD,
              SF_NCOLS_OLD * sizeof(double));
      r->rows[row * SF_NCOLS + SF_NCOLS_OLD] = NAN;
    }
  if (r->row_steps < 0)
    r->row_steps =
        r->step - (r->nrows > 0 ? llround(r->rows[(r->nrows - 1) * SF_NCOLS] / r->dt) : 0);
  if (r->row_steps < 0 || r->row_steps > r->step)
    return sf_error_set(err, SF_ERR_IO, "%s: row_steps out of range (corrupt checkpoint)", path);
  k->open = 1;
  sf_silo_open(r->silo);
  return SF_OK;
}

/* ---- snapshots ----------------------------------------------------------------------- */

/* The grid of the coarse-grained fields: cells of size L / fnx over [0, L] x [0, fH]. */
static sf_cg_grid field_grid(const run_state *r) {
  return (sf_cg_grid){r->fnx, r->fny, 0.0, 0.0, r->c->geometry.L / r->fnx, r->fH / r->fny};
}

/* The fields of coarse-graining sums (coarse_grain.h) and the arrays of a .vti: 15 arrays of
 * the cells, and a zero array for the tensors' out-of-plane components. */
typedef struct cg_arrays {
  double *mem, *zero;
  sf_cg_fields f;
} cg_arrays;

static sf_status cg_arrays_make(cg_arrays *a, const run_state *r, const double *sums,
                                sf_error *err) {
  const size_t nc = (size_t)r->fnx * r->fny;
  a->mem = calloc(16 * nc, sizeof(double));
  if (!a->mem) return sf_error_set(err, SF_ERR_NOMEM, "out of memory for the fields");
  double *m = a->mem;
  a->f = (sf_cg_fields){m,           m + nc,      m + 2 * nc,  m + 3 * nc, m + 4 * nc,
                        m + 5 * nc,  m + 6 * nc,  m + 7 * nc,  m + 8 * nc, m + 9 * nc,
                        m + 10 * nc, m + 11 * nc, m + 12 * nc, m + 13 * nc};
  a->zero = m + 14 * nc; /* calloc: zeros */
  const sf_cg_grid g = field_grid(r);
  sf_cg_fields_from_sums(&g, r->c->material.rho_p, sums, &a->f);
  return SF_OK;
}

static void cg_arrays_free(cg_arrays *a) {
  free(a->mem);
  a->mem = NULL;
}

/* A 2D symmetric tensor as VTK's 9 components (row by row; xz, yz, zx, zy, zz are 0). */
static sf_vtk_field tensor_field(const char *name, const double *xx, const double *xy,
                                 const double *yy, const double *zero) {
  return (sf_vtk_field){name, 9, {xx, xy, zero, xy, yy, zero, zero, zero, zero}};
}

/* Writes the fields of a to rel (a path in the run directory), .vti. */
static sf_status write_cg_vti(run_state *r, const char *rel, const cg_arrays *a, sf_error *err) {
  const sf_cg_grid g = field_grid(r);
  const sf_cg_fields *f = &a->f;
  sf_vtk_grid grid = {g.nx, g.ny, g.x0, g.y0, g.dx, g.dy};
  sf_vtk_field fields[] = {
      {"phi", 1, {f->phi}},
      {"f", 1, {f->phi}},
      {"velocity", 2, {f->u, f->v}},
      {"u", 1, {f->u}},
      {"v", 1, {f->v}},
      {"speed", 1, {f->speed}},
      {"p", 1, {f->p}},
      tensor_field("stress", f->stress_xx, f->stress_xy, f->stress_yy, a->zero),
      tensor_field("stress_kinetic", f->kin_xx, f->kin_xy, f->kin_yy, a->zero),
      tensor_field("stress_contact", f->con_xx, f->con_xy, f->con_yy, a->zero),
  };
  char path[SF_PATH_MAX];
  sf_status s = join(path, r, rel, err);
  if (s == SF_OK)
    s = sf_vtk_write_image(path, &grid, fields, sizeof fields / sizeof fields[0], SF_VTK_RAW, err);
  return s;
}

/* The contacts of the world's last step. A world restored from a packing-cache entry has taken
 * no step yet and keeps only its warm-start list (pairs and impulses of the last deposition
 * step): then the contacts are that list with its normals and gaps at the current positions
 * (a disk pair: along the line of centres; a wall: sf_dem_wall_distance), so that the
 * snapshot at the opening has the same contacts and impulses whether the packing was
 * deposited or read (the normals of a deposited one are those at the start of its last
 * step, which the settled disks hardly change). The
 * arrays are in *mem (free it; NULL when the world's own contacts are returned). */
static sf_status current_contacts(run_state *r, sf_dem_contacts *out, void **mem, sf_error *err) {
  *mem = NULL;
  *out = sf_dem_get_contacts(r->world);
  sf_dem_state_view v = sf_dem_state(r->world);
  if (out->n > 0 || v.ncontacts == 0) return SF_OK;
  const size_t n = (size_t)v.ncontacts;
  double *d = malloc(3 * n * sizeof(double));
  if (!d) return sf_error_set(err, SF_ERR_NOMEM, "out of memory for the contacts");
  double *nx = d, *ny = d + n, *gap = d + 2 * n;
  for (size_t q = 0; q < n; q++) {
    const int i = v.body_i[q], j = v.body_j[q];
    if (j >= 0) {
      const double ex = v.x[i] - v.x[j], ey = v.y[i] - v.y[j], len = hypot(ex, ey);
      nx[q] = len > 0.0 ? ex / len : 0.0;
      ny[q] = len > 0.0 ? ey / len : 1.0;
      gap[q] = len - v.r[i] - v.r[j];
    } else {
      gap[q] = sf_dem_wall_distance(r->world, -1 - j, v.x[i], v.y[i], &nx[q], &ny[q]) - v.r[i];
    }
  }
  *out = (sf_dem_contacts){v.ncontacts, v.body_i, v.body_j, nx, ny, gap, v.rn, v.rt};
  *mem = d;
  return SF_OK;
}

/* The particles with their ids, resultant contact forces and active contacts
 * (particles/particles_N.vtp), the force chains (particles/force_chains_N.vtp: one segment
 * per contact with r_n > 0) and the coarse-grained fields of this configuration
 * (fields/fields_N.vti), at time t. */
static sf_status write_snapshot(run_state *r, double t, sf_error *err) {
  sf_dem_bodies b = sf_dem_get_bodies(r->world);
  sf_dem_contacts c;
  void *cmem = NULL;
  sf_status s = current_contacts(r, &c, &cmem, err);
  if (s != SF_OK) return s;
  const double dt = sf_dem_get_params(r->world)->dt;
  SF_ASSERT(b.n <= r->c->numerics.particles && c.n <= r->seg_cap);
  for (int k = 0; k < b.n; k++) r->force_x[k] = r->force_y[k] = r->coordination[k] = 0.0;
  double *sx0 = r->seg, *sy0 = sx0 + r->seg_cap, *sx1 = sy0 + r->seg_cap, *sy1 = sx1 + r->seg_cap,
         *sfn = sy1 + r->seg_cap, *sft = sfn + r->seg_cap, *sfx = sft + r->seg_cap,
         *sfy = sfx + r->seg_cap, *sid_i = sfy + r->seg_cap, *sid_j = sid_i + r->seg_cap;
  size_t nseg = 0;
  for (int q = 0; q < c.n; q++) {
    if (!(c.rn[q] > 0.0)) continue;
    const int i = c.body_i[q], j = c.body_j[q];
    const double nx = c.nx[q], ny = c.ny[q];
    /* the force on i (N/m); j feels the opposite */
    const double fx = (c.rn[q] * nx - c.rt[q] * ny) / dt, fy = (c.rn[q] * ny + c.rt[q] * nx) / dt;
    r->force_x[i] += fx;
    r->force_y[i] += fy;
    r->coordination[i] += 1.0;
    double xj, yj;
    if (j >= 0) {
      r->force_x[j] -= fx;
      r->force_y[j] -= fy;
      r->coordination[j] += 1.0;
      xj = b.x[j];
      yj = b.y[j];
    } else { /* the contact point on the wall */
      xj = b.x[i] - (b.r[i] + c.gap[q]) * nx;
      yj = b.y[i] - (b.r[i] + c.gap[q]) * ny;
    }
    sx0[nseg] = b.x[i];
    sy0[nseg] = b.y[i];
    sx1[nseg] = xj;
    sy1[nseg] = yj;
    sfn[nseg] = c.rn[q] / dt;
    sft[nseg] = fabs(c.rt[q]) / dt;
    sfx[nseg] = fx;
    sfy[nseg] = fy;
    sid_i[nseg] = i;
    sid_j[nseg] = j;
    nseg++;
  }
  char rel[96], path[SF_PATH_MAX];
  const long long idx = (long long)r->snap_index;
  const sf_vtk_field extra[] = {{"force", 2, {r->force_x, r->force_y}},
                                {"contacts", 1, {r->coordination}}};
  sf_vtk_particles vp = {.n = (size_t)b.n,
                         .x = b.x,
                         .y = b.y,
                         .radius = b.r,
                         .vx = b.vx,
                         .vy = b.vy,
                         .spin = b.w,
                         .extra = extra,
                         .nextra = 2,
                         .id = r->ids};
  snprintf(rel, sizeof rel, "particles/particles_%06lld.vtp", idx);
  s = join(path, r, rel, err);
  if (s == SF_OK) s = sf_vtk_write_particles(path, &vp, SF_VTK_RAW, err);
  if (s == SF_OK) s = sf_pvd_add(r->particles_pvd, t, rel, err);
  const sf_vtk_field cell[] = {{"normal_force", 1, {sfn}},
                               {"tangential_force", 1, {sft}},
                               {"force", 2, {sfx, sfy}},
                               {"id_i", 1, {sid_i}},
                               {"id_j", 1, {sid_j}}};
  sf_vtk_segments vs = {nseg, sx0, sy0, sx1, sy1, cell, 5};
  snprintf(rel, sizeof rel, "particles/force_chains_%06lld.vtp", idx);
  if (s == SF_OK) s = join(path, r, rel, err);
  if (s == SF_OK) s = sf_vtk_write_segments(path, &vs, SF_VTK_RAW, err);
  if (s == SF_OK) s = sf_pvd_add(r->chains_pvd, t, rel, err);
  /* the fields of this configuration (field_buf is free between the window samples) */
  if (s == SF_OK) {
    const sf_cg_grid g = field_grid(r);
    sf_cg_sample(&g, &b, &c, dt, r->field_buf);
    cg_arrays a = {0};
    snprintf(rel, sizeof rel, "fields/fields_%06lld.vti", idx);
    if ((s = cg_arrays_make(&a, r, r->field_buf, err)) == SF_OK &&
        (s = write_cg_vti(r, rel, &a, err)) == SF_OK)
      s = sf_pvd_add(r->fields_pvd, t, rel, err);
    cg_arrays_free(&a);
  }
  free(cmem);
  if (s == SF_OK) r->snap_index++;
  return s;
}

/* A free-surface profile at time t (surface.csv; coarse_grain.h): per strip of the field grid
 * the top of the loaded grains and the fill height at phi_b, in m and in units of d. */
static sf_status write_surface(run_state *r, double t, sf_error *err) {
  sf_dem_bodies b = sf_dem_get_bodies(r->world);
  sf_dem_contacts c;
  void *cmem = NULL;
  sf_status s = current_contacts(r, &c, &cmem, err);
  if (s != SF_OK) return s;
  const sf_cg_grid g = field_grid(r);
  const double d = r->c->material.d;
  sf_cg_surface(&b, &c, g.nx, g.x0, g.dx, r->phi_b, r->surface_top, r->surface_fill);
  free(cmem);
  s = sf_run_rows_surface(t, g.nx, g.x0, g.dx, d, r->surface_top, r->surface_fill, r->surface_rows,
                          &r->nsurface, r->surface_cap, r->surface_csv, err);
  if (s == SF_OK) r->surface_index++;
  return s;
}

/* A PNG of the silo with disks coloured by speed (figure.h disks, the walls as grey
 * rectangles), the bottom of a tall column only (flow_field.h, sf_flow_field_view_height). */
static void write_png_snapshot(run_state *r, double t) {
  if (!r->c->output.figures || !r->plotter || !sf_plotter_can_render(r->plotter)) return;
  char png[SF_PATH_MAX], name[64];
  sf_error e;
  int idx = r->png_index++;
  snprintf(name, sizeof name, "figures/snapshot_%02d.png", idx);
  if (join(png, r, name, &e) != SF_OK) return;
  sf_dem_bodies b = sf_dem_get_bodies(r->world);
  const sf_silo_layout *g = sf_silo_get_layout(r->silo);
  double *speed = malloc((size_t)(b.n > 0 ? b.n : 1) * sizeof *speed);
  if (!speed) return;
  for (int k = 0; k < b.n; k++) speed[k] = hypot(b.vx[k], b.vy[k]);
  const double L = g->silo->L, dm = g->d_M, o0 = g->silo->orifice.y0;
  const double o1 = o0 + g->silo->orifice.D;
  const double x0 = -dm, x1 = L + 6 * dm, top = fmin(g->wall_top, r->column_top * 1.1);
  char title[128], what[64];
  snprintf(what, sizeof what, "disks coloured by speed, t = %.3f s", t);
  const double shown = sf_flow_field_view_title(title, sizeof title, what, x1 - x0, top + dm);
  const sf_rect walls[] = {{-dm, -dm, 0.0, g->wall_top},
                           {-dm, -dm, L + dm, 0.0},
                           {L, -dm, L + dm, o0 - 0.5 * dm},
                           {L, o1 + 0.5 * dm, L + dm, g->wall_top}};
  const sf_disks disks = {b.x, b.y, b.r, speed, (size_t)(b.n > 0 ? b.n : 0), 0.0, "speed (m/s)"};
  const sf_figure fig = {.title = title,
                         .xlabel = "x (m)",
                         .ylabel = "y (m)",
                         .equal_axes = true,
                         .xmin = x0,
                         .xmax = x1,
                         .ymin = -dm,
                         .ymax = -dm + shown,
                         .disks = &disks,
                         .rects = walls,
                         .nrects = sizeof walls / sizeof walls[0]};
  if (sf_figure_write(r->plotter, &fig, png, &e) != SF_OK)
    sf_log_warn(r->env->log, "snapshot figure: %s", e.message);
  free(speed);
}

/* ---- results ------------------------------------------------------------------------- */

static sf_status write_figure(run_state *r, const char *name, const char *title, const char *xl,
                              const char *yl, const sf_series *series, size_t n, sf_error *err) {
  if (!r->c->output.figures || !r->plotter) return SF_OK;
  char path[SF_PATH_MAX];
  sf_status s = join(path, r, name, err);
  if (s != SF_OK) return s;
  sf_figure fig = {.title = title, .xlabel = xl, .ylabel = yl, .series = series, .nseries = n};
  /* A figure with no finite point is left out and the run goes on: e.g. the outlet profiles of
   * a run in which no disk reached the outlet line (clogged from the start, or a few steps). */
  if (!sf_figure_has_data(&fig)) {
    sf_log_warn(r->env->log, "%s not drawn: no finite data to plot in the window", name);
    return SF_OK;
  }
  return sf_figure_write(r->plotter, &fig, path, err);
}

/* The coarse-grained fields over [t0, t1] (fields/fields_steady.vti, figures/fields_speed.png)
 * and, when stagnant_threshold > 0, the streamlines and the stagnant zone (flow_field.h:
 * figures/speed_streamlines.png, stagnant.csv), with the continuum's analysis. */
/* The mean fields over [t0, t1]: the steady window, or the whole run when it has none
 * (`steady` false, said in the figure's title). */
static sf_status write_fields(run_state *r, double t0, double t1, bool steady,
                              double stagnant_threshold, sf_error *err) {
  const sf_cg_grid g = field_grid(r);
  const size_t nc = (size_t)g.nx * g.ny;
  double *mean = malloc(nc * SF_CG_WIDTH * sizeof(double));
  if (!mean) return sf_error_set(err, SF_ERR_NOMEM, "out of memory for the fields");
  if (!sf_window_acc_mean(r->field_acc, t0, t1, mean, NULL, NULL)) {
    sf_log_warn(r->env->log, "no field samples in the steady window: fields not written");
    free(mean);
    return SF_OK;
  }
  cg_arrays a = {0};
  sf_status s = cg_arrays_make(&a, r, mean, err);
  free(mean);
  if (s == SF_OK) s = sf_rundir_subdir(r->dir, "fields", NULL, 0, err);
  if (s == SF_OK) s = write_cg_vti(r, "fields/fields_steady.vti", &a, err);
  char path[SF_PATH_MAX];
  if (s == SF_OK && r->c->output.figures && r->plotter) {
    sf_heatmap hm = {a.f.speed, g.nx, g.ny, 0.0, 0.0, g.dx, g.dy, "speed (m/s)", false};
    char title[128];
    const double L = g.nx * g.dx, shown = sf_flow_field_view_title(
                                      title, sizeof title,
                                      steady ? "Coarse-grained speed, steady window"
                                             : "Coarse-grained speed, whole run (no steady window)",
                                      L, g.ny * g.dy);
    sf_figure fig = {.title = title,
                     .xlabel = "x (m)",
                     .ylabel = "y (m)",
                     .equal_axes = true,
                     .xmin = 0.0,
                     .xmax = L,
                     .ymin = 0.0,
                     .ymax = shown,
                     .heatmap = &hm};
    if ((s = join(path, r, "figures/fields_speed.png", err)) == SF_OK)
      s = sf_figure_write(r->plotter, &fig, path, err);
  }
  if (s == SF_OK && isgreater(stagnant_threshold, 0.0)) { /* NaN when no steady window: quiet */
    const sf_silo_layout *geo = sf_silo_get_layout(r->silo);
    const sf_flow_field ff = {.nx = g.nx,
                              .ny = g.ny,
                              .dx = g.dx,
                              .dy = g.dy,
                              .u = a.f.u,
                              .v = a.f.v,
                              .speed = a.f.speed,
                              .fraction = a.f.phi,
                              .fraction_min = sf_flow_field_fraction_min(true, r->phi_b),
                              .seed_x = (g.nx - 0.5) * g.dx,
                              .seed_y0 = geo->silo->orifice.y0,
                              .seed_y1 = geo->silo->orifice.y0 + geo->silo->orifice.D,
                              .nlines = 14,
                              .stagnant_threshold = stagnant_threshold};
    s = sf_flow_field_write(&ff, r->dir, r->c->output.figures ? r->plotter : NULL, err);
  }
  cg_arrays_free(&a);
  return s;
}

static sf_status write_results(run_state *r, const char *status_text, double wall, sf_error *err) {
  const sf_case *c = r->c;
  const int64_t n = r->nrows;
  double *t = malloc(((size_t)n + 1) * sizeof(double)),
         *out = malloc(((size_t)n + 1) * sizeof(double));
  double *qi = malloc(((size_t)n + 1) * sizeof(double)),
         *h = malloc(((size_t)n + 1) * sizeof(double));
  if (!t || !out || !qi || !h) {
    free(t);
    free(out);
    free(qi);
    free(h);
    return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  }
  for (int64_t k = 0; k < n; k++) {
    t[k] = r->rows[k * SF_NCOLS];
    out[k] = r->rows[k * SF_NCOLS + 2];
    qi[k] = r->rows[k * SF_NCOLS + 3];
    h[k] = r->rows[k * SF_NCOLS + 4];
  }
  sf_steady_result sr;
  sf_status s = sf_run_rows_steady(r->rows, n, SF_NCOLS, 0, 2, &sr, err);
  if (s != SF_OK) goto done;
  char status[200];
  if (status_text)
    snprintf(status, sizeof status, "%s", status_text);
  else if (!sr.found)
    snprintf(status, sizeof status, "no steady discharge: %s", sr.reason);
  else
    snprintf(status, sizeof status, "ok");

  /* outlet profiles over the steady window (or the whole run when none) */
  const int nb = r->bins;
  double *om = malloc(4 * (size_t)nb * sizeof(double));
  double y_over_R[4096], phi[4096], u[4096], v[4096], sp[4096];
  if (!om || nb > 4096) {
    free(om);
    s = sf_error_set(err, SF_ERR_NOMEM, "outlet profiles: too many bins");
    goto done;
  }
  double w0 = sr.found ? sr.t_start : 0.0, w1 = sr.found ? sr.t_end : run_time(r, r->step);
  bool have = sf_window_acc_mean(r->outlet_acc, w0, w1, om, NULL, NULL);
  double cov_sum = 0.0, u_sum = 0.0, v_sum = 0.0, phi_sum = 0.0, sp_sum = 0.0;
  sf_geometry_outlet_bins(nb, y_over_R);
  for (int k = 0; k < nb; k++) {
    double cov = have ? om[4 * k] : NAN;
    phi[k] = cov;
    u[k] = cov > 0.0 ? om[4 * k + 1] / cov : NAN;
    v[k] = cov > 0.0 ? om[4 * k + 2] / cov : NAN;
    sp[k] = cov > 0.0 ? om[4 * k + 3] / cov : NAN;
    if (have) {
      cov_sum += om[4 * k];
      u_sum += om[4 * k + 1];
      v_sum += om[4 * k + 2];
      sp_sum += om[4 * k + 3];
      phi_sum += om[4 * k];
    }
  }
  double phi_mean = have ? phi_sum / nb : NAN;
  double u_mean = cov_sum > 0.0 ? u_sum / cov_sum : NAN,
         v_mean = cov_sum > 0.0 ? v_sum / cov_sum : NAN;
  /* stagnant zone: mean speed below 1 % of the mean outlet speed (coverage-weighted), as in the
   * continuum; only over a steady window */
  double stagnant_threshold = sr.found && cov_sum > 0.0 ? 0.01 * sp_sum / cov_sum : NAN;
  /* centre: the middle bin, or the mean of the two middle bins */
  int m0 = (nb - 1) / 2, m1 = nb / 2;
  double uc = 0.5 * (u[m0] + u[m1]), vc = 0.5 * (v[m0] + v[m1]);
  double speed_center = hypot(uc, vc), theta_center = sf_flow_angle_from_vertical_deg(uc, vc);
  char path[SF_PATH_MAX];
  sf_csv *csv = NULL;
  if ((s = join(path, r, "outlet.csv", err)) != SF_OK ||
      (s = sf_csv_open(&csv, path, "y_over_R,phi,u,v,speed", SF_CSV_CREATE, err)) != SF_OK) {
    free(om);
    goto done;
  }
  for (int k = 0; k < nb && s == SF_OK; k++) {
    double row[5] = {y_over_R[k], phi[k], u[k], v[k], sp[k]};
    s = sf_csv_write_row(csv, row, 5, err);
  }
  sf_status s2 = sf_csv_close(&csv, err);
  free(om);
  if (s == SF_OK) s = s2;
  if (s != SF_OK) goto done;

  /* fields */
  if ((s = write_fields(r, w0, w1, sr.found, stagnant_threshold, err)) != SF_OK) goto done;

  /* figures */
  if (c->output.figures && r->plotter) {
    double qx[2] = {w0, w1}, qy[2] = {sr.found ? sr.rate : NAN, sr.found ? sr.rate : NAN};
    sf_series qs[2] = {{"Q_i(t)", t, qi, NULL, (size_t)n, SF_SERIES_LINES},
                       {"steady mean Q", qx, qy, NULL, sr.found ? 2 : 0, SF_SERIES_LINES}};
    if ((s = write_figure(r, "figures/flow_rate.png",
                          "Instantaneous mass flow rate (per metre of thickness)", "t (s)",
                          "Q_i (kg/(m s))", qs, sr.found ? 2 : 1, err)) != SF_OK)
      goto done;
    sf_series hs[1] = {{"column height", t, h, NULL, (size_t)n, SF_SERIES_LINES}};
    if ((s = write_figure(r, "figures/column_height.png", "Column height (area inside / (phi_b L))",
                          "t (s)", "h (m)", hs, 1, err)) != SF_OK)
      goto done;
    sf_series ps[1] = {{"phi(y)", y_over_R, phi, NULL, (size_t)nb, SF_SERIES_LINESPOINTS}};
    if ((s = write_figure(r, "figures/outlet_phi.png",
                          "Solid fraction on the outlet line (steady window)", "y/R", "phi", ps, 1,
                          err)) != SF_OK)
      goto done;
    sf_series vs[3] = {{"u(y)", y_over_R, u, NULL, (size_t)nb, SF_SERIES_LINESPOINTS},
                       {"v(y)", y_over_R, v, NULL, (size_t)nb, SF_SERIES_LINESPOINTS},
                       {"|u|(y)", y_over_R, sp, NULL, (size_t)nb, SF_SERIES_LINESPOINTS}};
    if ((s = write_figure(r, "figures/outlet_velocity.png",
                          "Velocity on the outlet line (steady window)", "y/R", "velocity (m/s)",
                          vs, 3, err)) != SF_OK)
      goto done;
  }

  /* summary.json, last */
  cJSON *j = cJSON_CreateObject();
  if (!j) {
    s = sf_error_set(err, SF_ERR_NOMEM, "out of memory");
    goto done;
  }
  double steps_done = (double)(r->step > 0 ? r->step : 1);
  const double mean_res = r->res_steps > 0 ? r->res_sum / (double)r->res_steps : NAN;
  const double mean_true = r->true_steps > 0 ? r->true_sum / (double)r->true_steps : NAN;
  const double max_true = r->true_steps > 0 ? r->true_max : NAN;
  if (sf_summary_add_case(j, c) || sf_json_set_number(j, "phi_b", r->phi_b) ||
      sf_summary_add_flow(j, c, r->phi_b, sr.found, sr.rate, sr.rate_stderr, sr.t_start,
                          sr.t_end) ||
      sf_json_set_number(j, "u_mean", u_mean) || sf_json_set_number(j, "v_mean", v_mean) ||
      sf_json_set_number(j, "phi_mean", phi_mean) ||
      sf_json_set_number(j, "speed_center", speed_center) ||
      sf_json_set_number(j, "theta_center_deg", theta_center) ||
      sf_json_set_int(j, "steps", r->step) ||
      sf_json_set_number(j, "stagnant_threshold", stagnant_threshold) ||
      sf_json_set_int(j, "particles", c->numerics.particles) ||
      sf_json_set_number(j, "wall_seconds", wall) ||
      sf_summary_add_state_hash(j, sf_dem_state_hash(r->world)) ||
      sf_json_set_string(j, "status", status) ||
      sf_json_set_number(j, "solver_tolerance", c->numerics.nlgs_tolerance) ||
      sf_json_set_int(j, "solver_max_iterations", c->numerics.nlgs_max_iterations) ||
      sf_json_set_number(j, "mean_iterations", r->it_sum / steps_done) ||
      sf_json_set_int(j, "max_iterations_hit", r->capped) ||
      sf_json_set_number(j, "mean_final_residual", mean_res) ||
      sf_json_set_number(j, "solver_residual_tolerance", c->numerics.nlgs_residual) ||
      sf_json_set_int(j, "solver_residual_interval", c->numerics.nlgs_residual_interval) ||
      sf_json_set_number(j, "mean_true_residual", mean_true) ||
      sf_json_set_number(j, "max_true_residual", max_true) ||
      sf_json_set_number(j, "mean_residual_checks",
                         r->true_steps > 0 ? r->checks_sum / (double)r->true_steps : NAN) ||
      sf_json_set_number(j, "mean_contacts", r->contacts_sum / steps_done) ||
      sf_json_set_number(j, "theta", c->numerics.theta) || sf_json_set_number(j, "dt", r->dt) ||
      sf_json_set_number(j, "dt_star", dt_star(c, r->dt)) ||
      sf_json_set_int(j, "threads", sf_dem_get_params(r->world)->threads) ||
      sf_json_set_int(j, "deposition_steps", r->deposit_steps) ||
      sf_json_set_bool(j, "packing_from_cache", r->deposit_cached) ||
      sf_json_set_int(j, "reinserted", sf_silo_get_counters(r->silo)->reinserted) ||
      sf_json_set_int(j, "disks_out", sf_silo_get_counters(r->silo)->disks_out) ||
      sf_json_set_number(j, "outlet_line_x", sf_silo_get_layout(r->silo)->x_out)) {
    cJSON_Delete(j);
    s = sf_error_set(err, SF_ERR_NOMEM, "out of memory building summary.json");
    goto done;
  }
  if ((s = join(path, r, "summary.json", err)) == SF_OK) s = sf_json_write_file(j, path, err);
  cJSON_Delete(j);
  const char *rule = stop_rule_name(c->numerics.nlgs_residual);
  const double rule_value = stop_rule_value(c->numerics.nlgs_residual, c->numerics.nlgs_tolerance);
  if (s == SF_OK && !sr.found)
    sf_log_info(
        r->env->log,
        "no flow rate, phi_b = %.4f, %.1f NLGS sweeps per step, %lld capped steps, "
        "mean final e_k %.2g, true residual mean %.2g max %.2g (stopping rule: %s %.2g): %s",
        r->phi_b, r->it_sum / steps_done, (long long)r->capped, mean_res, mean_true, max_true, rule,
        rule_value, status);
  else if (s == SF_OK)
    sf_log_info(
        r->env->log,
        "Q = %.5g +- %.2g kg/(m s), Q_hb = %.4g, phi_b = %.4f, phi_mean = %.3f, "
        "u_mean = %.3g m/s, v_mean = %.3g m/s, %.1f NLGS sweeps per step, %lld capped steps, "
        "mean final e_k %.2g, true residual mean %.2g max %.2g (stopping rule: %s %.2g): %s",
        sr.found ? sr.rate : NAN, sr.found ? sr.rate_stderr : NAN,
        sr.found ? sr.rate /
                       (c->material.rho_p * r->phi_b * sqrt(c->geometry.g) * pow(c->orifice.D, 1.5))
                 : NAN,
        r->phi_b, phi_mean, u_mean, v_mean, r->it_sum / steps_done, (long long)r->capped, mean_res,
        mean_true, max_true, rule, rule_value, status);
  /* No success without a result (docs/outputs.md): a run that neither found a steady
   * window nor clogged keeps its outputs and ends with SF_ERR_NO_RESULT (exit status 3). */
  if (s == SF_OK && !status_text && !sr.found)
    s = sf_error_set(err, SF_ERR_NO_RESULT,
                     "%s; no flow rate (summary.json status says so, the outputs are kept in %s; "
                     "a longer numerics.t_end may reach one)",
                     status, r->env->dir);
done:
  free(t);
  free(out);
  free(qi);
  free(h);
  return s;
}

/* ---- the run ------------------------------------------------------------------------- */

static void run_free(run_state *r) {
  sf_error e;
  sf_csv_close(&r->flow_csv, &e);
  sf_csv_close(&r->surface_csv, &e);
  sf_pvd_destroy(&r->particles_pvd);
  sf_pvd_destroy(&r->fields_pvd);
  sf_pvd_destroy(&r->chains_pvd);
  free(r->ids);
  free(r->force_x);
  free(r->force_y);
  free(r->coordination);
  free(r->seg);
  free(r->surface_rows);
  free(r->surface_top);
  free(r->surface_fill);
  sf_plotter_destroy(&r->plotter);
  sf_window_acc_destroy(&r->outlet_acc);
  sf_window_acc_destroy(&r->field_acc);
  free(r->rows);
  free(r->outlet_buf);
  free(r->field_buf);
  sf_silo_destroy(&r->silo);
}

sf_status sf_run_discrete_until(const sf_case *c, const sf_run_env *env, int64_t stop_at_step,
                                sf_error *err) {
  if (c->model.dimension == SF_DIM_3D) return sf_run_spheres_until(c, env, stop_at_step, err);
  const double wall0 = sf_wall_time();
  if (c->model.dimension != SF_DIM_2D)
    return sf_error_set(err, SF_ERR_UNSUPPORTED,
                        "the discrete model is 2D (disks) or 3D (spheres), not pseudo-3d");
  run_state r;
  memset(&r, 0, sizeof r);
  r.c = c;
  r.env = env;
  r.wall0 = wall0;
  snprintf(r.dir, sizeof r.dir, "%s", env->dir);
  sf_status s = sf_run_check_memory(c, err);
  if (s != SF_OK) return s;
  sf_silo_params sp = sf_silo_params_from_case(c);
  sp.threads = omp_get_max_threads();
  r.dt = sf_case_discrete_dt(c);
  s = sf_silo_create(&sp, &r.silo, err);
  if (s != SF_OK) return s;
  r.world = sf_silo_world(r.silo);
  r.window_end = NAN;
  if (env->resume) {
    /* column_top (sizes the field accumulator), the time base and the window come from the
     * checkpoint: read them before anything is sized */
    char path[SF_PATH_MAX];
    sf_checkpoint_reader *cr = NULL;
    if ((s = join(path, &r, "checkpoint.h5", err)) != SF_OK ||
        (s = sf_checkpoint_open(&cr, path, err)) != SF_OK ||
        (s = sf_checkpoint_get_double(cr, "column_top", &r.column_top, err)) != SF_OK) {
      sf_checkpoint_close(&cr);
      run_free(&r);
      return s;
    }
    /* all optional: a checkpoint of an older siloflow has none (same dt assumed) */
    double ck_dt = NAN, ck_t = NAN;
    int64_t ck_step = -1;
    if (sf_checkpoint_get_double(cr, "time_base_t", &r.t_base, NULL) != SF_OK ||
        sf_checkpoint_get_int64(cr, "time_base_step", &r.step_base, NULL) != SF_OK) {
      r.t_base = 0.0;
      r.step_base = 0;
    }
    if (sf_checkpoint_get_double(cr, "window_end", &r.window_end, NULL) != SF_OK)
      r.window_end = NAN;
    if (sf_checkpoint_get_double(cr, "run_dt", &ck_dt, NULL) != SF_OK) ck_dt = NAN;
    if (sf_checkpoint_get_double(cr, "run_t", &ck_t, NULL) != SF_OK) ck_t = NAN;
    if (sf_checkpoint_get_int64(cr, "run_step", &ck_step, NULL) != SF_OK) ck_step = -1;
    sf_checkpoint_close(&cr);
    const double wall_top = sf_silo_get_layout(r.silo)->wall_top;
    if (!(r.column_top > 0.0 && r.column_top <= wall_top)) {
      run_free(&r);
      return sf_error_set(err, SF_ERR_IO,
                          "%s: column_top = %g m, not in (0, %g] m (the silo's walls): "
                          "corrupt checkpoint",
                          path, r.column_top, wall_top);
    }
    if (!(isfinite(r.t_base) && r.t_base >= 0.0) || r.step_base < 0 ||
        !(isnan(r.window_end) || r.window_end > 0.0)) {
      run_free(&r);
      return sf_error_set(err, SF_ERR_IO,
                          "%s: time_base_t, time_base_step or window_end out of range "
                          "(corrupt checkpoint)",
                          path);
    }
    if (isfinite(ck_dt) && ck_dt != r.dt) {
      if (!(isfinite(ck_t) && ck_t >= 0.0) || ck_step < 0) {
        run_free(&r);
        return sf_error_set(err, SF_ERR_IO,
                            "%s: run_t or run_step out of range (corrupt checkpoint)", path);
      }
      r.t_base = ck_t;
      r.step_base = ck_step;
      sf_log_info(env->log,
                  "numerics.dt changed from %g s to %g s: the run continues from step %lld "
                  "(t = %.6g s) with the new time step",
                  ck_dt, r.dt, (long long)ck_step, ck_t);
    }
  }
  /* numerics.steps counts steps; t_end counts time, whatever time steps came before */
  r.steps = c->numerics.steps > 0
                ? c->numerics.steps
                : r.step_base + (int64_t)llround((c->numerics.t_end - r.t_base) / r.dt);
  if (r.steps < r.step_base) r.steps = r.step_base;
  r.plotter = c->output.figures ? sf_plotter_create(env->log) : NULL;
  r.bins = c->output.outlet_bins;
  r.rows_cap = r.steps / SF_ROW_EVERY + 2;
  r.rows = calloc((size_t)r.rows_cap * SF_NCOLS, sizeof(double));
  r.outlet_buf = malloc(4 * (size_t)r.bins * sizeof(double));
  if (!r.rows || !r.outlet_buf) {
    run_free(&r);
    return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  }
  const double T_case = run_time(&r, r.steps);
  if (isnan(r.window_end))
    r.window_end = T_case;
  else if (fabs(r.window_end - T_case) > 1e-9 * T_case)
    sf_log_warn(env->log,
                "the run now ends at t = %.6g s, its first part planned %.6g s: the outlet "
                "profiles and fields average over [0, %.6g] s only",
                T_case, r.window_end, r.window_end);
  const double T = r.window_end;
  const sf_silo_layout *geo = sf_silo_get_layout(r.silo);

  /* state: checkpoint, or deposition (cache) and opening */
  sf_deposit_info di;
  memset(&di, 0, sizeof di);
  if (!env->resume) {
    char cache[SF_PATH_MAX];
    sf_error ce;
    const char *cache_dir = NULL;
    if (sf_packing_cache_dir(cache, sizeof cache, &ce) == SF_OK)
      cache_dir = cache;
    else
      sf_log_warn(env->log, "no packing cache: %s", ce.message);
    if ((s = sf_silo_deposit_until(r.silo, cache_dir, env->log, env->stop_requested, &di, err)) !=
        SF_OK) {
      run_free(&r);
      return s;
    }
    r.phi_b = di.phi_b;
    r.column_top = di.column_height;
    r.deposit_steps = di.steps;
    r.deposit_cached = di.from_cache;
    sf_silo_open(r.silo);
  }
  /* field grid: cells of size d over [0, L] x [0, H] */
  r.fnx = (int)fmax(2.0, round(c->geometry.L / c->material.d));
  double dxf = c->geometry.L / r.fnx;
  r.fny = (int)fmax(2.0, ceil(r.column_top * 1.05 / dxf));
  r.fH = r.fny * dxf;
  r.field_buf = malloc((size_t)SF_CG_WIDTH * r.fnx * r.fny * sizeof(double));
  /* snapshot buffers: per disk, per contact, and the free-surface profiles (one per
   * output.surface_interval, at most one per step) */
  const int n_disks = sp.particles; /* the world holds them once deposited or restored */
  r.seg_cap = sf_dem_contact_capacity(r.world);
  const double s_int = c->output.surface_interval;
  const int64_t profiles =
      s_int > 0.0 ? (int64_t)fmin((double)(r.steps + 1), floor(T_case / s_int) + 2.0) : 0;
  r.surface_cap = profiles * r.fnx;
  r.ids = malloc(((size_t)n_disks + 1) * sizeof *r.ids);
  r.force_x = malloc(((size_t)n_disks + 1) * sizeof(double));
  r.force_y = malloc(((size_t)n_disks + 1) * sizeof(double));
  r.coordination = malloc(((size_t)n_disks + 1) * sizeof(double));
  r.seg = malloc((10 * (size_t)r.seg_cap + 1) * sizeof(double));
  r.surface_rows = malloc(((size_t)r.surface_cap * SF_SURFACE_COLS + 1) * sizeof(double));
  r.surface_top = malloc((size_t)r.fnx * sizeof(double));
  r.surface_fill = malloc((size_t)r.fnx * sizeof(double));
  if (!r.ids || !r.force_x || !r.force_y || !r.coordination || !r.seg || !r.surface_rows ||
      !r.surface_top || !r.surface_fill) {
    run_free(&r);
    return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  }
  /* a disk's id is its index: re-insertion moves a disk and keeps its index */
  for (int k = 0; k < n_disks; k++) r.ids[k] = k;
  if (!r.field_buf ||
      (s = sf_window_acc_create(&r.outlet_acc, SF_INTERVALS, 0.0, T, 4 * (size_t)r.bins, err)) !=
          SF_OK ||
      (s = sf_window_acc_create(&r.field_acc, SF_INTERVALS, 0.0, T,
                                (size_t)SF_CG_WIDTH * r.fnx * r.fny, err)) != SF_OK) {
    run_free(&r);
    return r.field_buf ? s : sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  }
  if (env->resume) {
    if ((s = read_checkpoint(&r, err)) != SF_OK) {
      run_free(&r);
      return s;
    }
    sf_log_info(env->log, "resumed at step %lld of %lld (t = %.4g s)", (long long)r.step,
                (long long)r.steps, run_time(&r, r.step));
    if (r.surface_index < 0) /* an older checkpoint: profiles from the next one due on */
      r.surface_index = s_int > 0.0 ? (int64_t)ceil(run_time(&r, r.step) / s_int - 1e-9) : 0;
  }
  char path[SF_PATH_MAX];
  if ((s = sf_rundir_subdir(r.dir, "particles", NULL, 0, err)) != SF_OK ||
      (c->output.field_interval > 0.0 &&
       (s = sf_rundir_subdir(r.dir, "fields", NULL, 0, err)) != SF_OK) ||
      (c->output.figures && (s = sf_rundir_subdir(r.dir, "figures", NULL, 0, err)) != SF_OK) ||
      (s = join(path, &r, "particles.pvd", err)) != SF_OK ||
      (s = sf_pvd_open(&r.particles_pvd, path, env->resume, err)) != SF_OK ||
      (s = join(path, &r, "force_chains.pvd", err)) != SF_OK ||
      (s = sf_pvd_open(&r.chains_pvd, path, env->resume, err)) != SF_OK ||
      (s = join(path, &r, "fields.pvd", err)) != SF_OK ||
      (s = sf_pvd_open(&r.fields_pvd, path, env->resume, err)) != SF_OK ||
      (s = sf_run_rows_rewrite(r.dir, "flow.csv", flow_header, r.rows, r.nrows, SF_NCOLS,
                               &r.flow_csv, err)) != SF_OK ||
      (s = sf_run_rows_rewrite(r.dir, "surface.csv", sf_surface_header, r.surface_rows, r.nsurface,
                               SF_SURFACE_COLS, &r.surface_csv, err)) != SF_OK) {
    run_free(&r);
    return s;
  }
  const double dts = dt_star(c, r.dt);
  if (dts > DT_STAR_RESOLVED)
    sf_log_warn(env->log,
                "dt = %g s is %.3f sqrt(d/g): above %.2f the packing and the flow rate depend on "
                "the time step (docs/discrete.md, \"Froude scaling and the time step\")",
                r.dt, dts, DT_STAR_RESOLVED);
  const double field_interval = c->output.field_interval;
  const double t_clog = fmax(0.5, 20.0 * sqrt(c->orifice.D / c->geometry.g));
  const double ck_interval = c->output.checkpoint_interval;
  double last_ck = sf_wall_time();
  if (!env->resume) {
    sf_log_info(env->log,
                "discrete silo: %d disks, L = %g m, D = %g m, y0 = %g m, d_M = %g m, outlet line "
                "x = %g m, %lld steps of %g s, theta = %g, NLGS stopping rule: %s %g (cap %d), %d "
                "thread(s)",
                sp.particles, geo->silo->L, geo->silo->orifice.D, geo->silo->orifice.y0, geo->d_M,
                geo->x_out, (long long)r.steps, r.dt, sp.theta, stop_rule_name(sp.nlgs_residual),
                stop_rule_value(sp.nlgs_residual, sp.nlgs_tolerance), sp.nlgs_max_iterations,
                sp.threads);
    if ((field_interval > 0.0 && (s = write_snapshot(&r, 0.0, err)) != SF_OK) ||
        (s_int > 0.0 && (s = write_surface(&r, 0.0, err)) != SF_OK)) {
      run_free(&r);
      return s;
    }
    r.next_snap = field_interval;
    write_png_snapshot(&r, 0.0);
  }
  sf_progress prog;
  sf_progress_begin(&prog, NULL, "discrete", (double)r.step, (double)r.steps, env->quiet);
  sf_progress_set_status_file(&prog, env->progress_file, (double)r.step);
  const char *status_text = NULL;
  sf_silo_step_info si;
  while (r.step < r.steps) {
    if (*env->stop_requested || r.step == stop_at_step) {
      sf_progress_end(&prog, (double)r.step);
      s = write_checkpoint(&r, err);
      if (s == SF_OK)
        s = sf_error_set(err, SF_ERR_INTERRUPTED,
                         "interrupted at t = %.4g s (step %lld of %lld); checkpoint "
                         "written",
                         run_time(&r, r.step), (long long)r.step, (long long)r.steps);
      run_free(&r);
      return s;
    }
    const double t0 = run_time(&r, r.step);
    s = sf_silo_step(r.silo, &si, err);
    if (s != SF_OK) {
      /* the silo is back at the state before the failed step: the last good state, saved as
       * the continuum driver does, so that --resume (with a smaller dt) continues from it */
      sf_progress_end(&prog, (double)r.step);
      char msg[sizeof err->message];
      snprintf(msg, sizeof msg, "%s", err->message);
      sf_error ck;
      sf_status cs = write_checkpoint(&r, &ck);
      if (cs == SF_OK)
        sf_error_set(err, s, "%s; the last good state (step %lld, t = %.6g s) is in checkpoint.h5",
                     msg, (long long)r.step, run_time(&r, r.step));
      else
        sf_error_set(err, s, "%s; the last good state (step %lld) could not be saved: %s", msg,
                     (long long)r.step, ck.message);
      run_free(&r);
      return s;
    }
    r.step++;
    r.row_steps++;
    const double t1 = run_time(&r, r.step);
    r.it_sum += si.dem.nlgs.iterations;
    r.contacts_sum += si.dem.contacts;
    r.row_it += si.dem.nlgs.iterations;
    r.row_contacts += si.dem.contacts;
    r.row_res = fmax(r.row_res, si.dem.nlgs.residual);
    r.res_sum += si.dem.nlgs.residual;
    r.res_steps++;
    const double truth = si.dem.nlgs.true_residual.quad;
    r.row_true = fmax(r.row_true, truth);
    r.true_max = fmax(r.true_max, truth);
    r.true_sum += truth;
    r.checks_sum += si.dem.nlgs.residual_checks;
    r.true_steps++;
    r.row_reinserted += si.reinserted;
    if (!si.dem.nlgs.converged) {
      r.capped++;
      r.row_unconverged++;
    }
    if (si.disks_crossed > 0) r.t_last_flux = t1;
    sf_silo_outlet_sample(r.silo, r.bins, r.outlet_buf);
    sf_window_acc_add(r.outlet_acc, t0, t1, r.outlet_buf);
    if (r.step % SF_FIELD_EVERY == 0) {
      const sf_cg_grid fg = field_grid(&r);
      const sf_dem_bodies fb = sf_dem_get_bodies(r.world);
      const sf_dem_contacts fc = sf_dem_get_contacts(r.world);
      sf_cg_sample(&fg, &fb, &fc, sf_dem_get_params(r.world)->dt, r.field_buf);
      sf_window_acc_add(r.field_acc, t1 - SF_FIELD_EVERY * r.dt, t1, r.field_buf);
    }
    bool clogged = t1 - r.t_last_flux > t_clog;
    if (r.step % SF_ROW_EVERY == 0 || r.step == r.steps || clogged) {
      int inside_n = 0;
      double hcol = 0.0;
      double inside = sf_silo_mass_inside(r.silo, &inside_n, r.phi_b, &hcol);
      double out = sf_silo_get_counters(r.silo)->mass_out;
      double prev_t = r.nrows > 0 ? r.rows[(r.nrows - 1) * SF_NCOLS] : 0.0;
      double prev_out = r.nrows > 0 ? r.rows[(r.nrows - 1) * SF_NCOLS + 2] : 0.0;
      int64_t nstep = r.row_steps;
      double *row = r.rows + r.nrows * SF_NCOLS;
      row[0] = t1;
      row[1] = inside;
      row[2] = out;
      row[3] = t1 > prev_t ? (out - prev_out) / (t1 - prev_t) : 0.0;
      row[4] = hcol;
      row[5] = inside_n;
      row[6] = nstep > 0 ? r.row_it / nstep : 0.0;
      row[7] = r.row_res;
      row[8] = nstep > 0 ? r.row_contacts / nstep : 0.0;
      row[9] = (double)r.row_unconverged;
      row[10] = (double)r.row_reinserted;
      row[11] = r.row_true;
      if ((s = sf_csv_write_row(r.flow_csv, row, SF_NCOLS, err)) != SF_OK) {
        run_free(&r);
        return s;
      }
      r.nrows++;
      r.row_it = r.row_contacts = r.row_res = r.row_true = 0.0;
      r.row_unconverged = r.row_reinserted = r.row_steps = 0;
      char extra[96];
      snprintf(extra, sizeof extra, "Q_i = %.3g kg/(m s), %.0f sweeps/step", row[3], row[6]);
      sf_progress_update(&prog, (double)r.step, extra);
    }
    if (field_interval > 0.0 && t1 >= r.next_snap - 1e-9 * r.dt) {
      if ((s = write_snapshot(&r, t1, err)) != SF_OK) {
        run_free(&r);
        return s;
      }
      r.next_snap += field_interval;
    }
    if (s_int > 0.0 && t1 >= (double)r.surface_index * s_int - 1e-9 * r.dt &&
        (s = write_surface(&r, t1, err)) != SF_OK) {
      run_free(&r);
      return s;
    }
    if (r.step == r.steps / 2) write_png_snapshot(&r, t1);
    if (clogged) {
      status_text = "clogged";
      sf_log_info(env->log, "clogged: no disk crossed the outlet for %.3g s (t = %.4g s)", t_clog,
                  t1);
      break;
    }
    if (ck_interval > 0.0 && sf_wall_time() - last_ck > ck_interval) {
      if ((s = write_checkpoint(&r, err)) != SF_OK) {
        run_free(&r);
        return s;
      }
      last_ck = sf_wall_time();
    }
  }
  sf_progress_end(&prog, (double)r.step);
  write_png_snapshot(&r, run_time(&r, r.step));
  if (r.capped > 0)
    sf_log_warn(
        env->log,
        "%lld of %lld steps stopped at the NLGS cap of %d sweeps without reaching the "
        "%s %g: the flow rate can depend on the cap (docs/discrete.md, \"Convergence of the "
        "Gauss–Seidel in the silo\")",
        (long long)r.capped, (long long)r.step, sp.nlgs_max_iterations,
        stop_rule_name(sp.nlgs_residual), stop_rule_value(sp.nlgs_residual, sp.nlgs_tolerance));
  if ((s = write_checkpoint(&r, err)) != SF_OK || (s = sf_csv_close(&r.flow_csv, err)) != SF_OK ||
      (s = sf_csv_close(&r.surface_csv, err)) != SF_OK) {
    run_free(&r);
    return s;
  }
  double wall = r.wall_before + sf_wall_time() - wall0;
  s = write_results(&r, status_text, wall, err);
  if (s == SF_OK) s = sf_run_drop_checkpoint(c, env->dir, err);
  run_free(&r);
  return s;
}

sf_status sf_run_discrete(const sf_case *c, const sf_run_env *env, sf_error *err) {
  return sf_run_discrete_until(c, env, -1, err);
}
