/* test_continuum_run.c — the continuum run driver end to end (`siloflow run`) on the quick
 * built-in case continuum-2d-quick (16 cells across L, a few seconds), plus the volume
 * balance of the solver's own face fluxes.
 *
 * Usage: test_continuum_run SILOFLOW_EXECUTABLE WORK_DIR [TEST]
 *
 *   run_directory_complete  every file of docs/outputs.md exists with sane content: the summary
 *                           keys, a steady discharge with status "ok", flow.csv monotone and
 *                           balanced, outlet profiles inside the opening, surface profiles
 *                           starting flat at the fill height, ParaView fields with the
 *                           hydrostatic pressure at t = 0, the figures;
 *   volume_balance          the solver's outflow and dilation balance the grain area to
 *                           round-off in a discharging silo (summed here independently);
 *   resume_bit_identical    SILOFLOW_STOP_AFTER_STEPS=40 interrupts (exit status 130, state
 *                           in checkpoint.h5, no summary.json), --resume finishes, and every
 *                           number of flow.csv, surface.csv, outlet.csv and summary.json
 *                           (except wall_seconds) equals the uninterrupted run's bit for bit;
 *   closed_silo_at_rest     a closed silo (orifice_D = 0) stays at rest with a flat surface;
 *   unsteady_run_reports_reason  a run that ends while the discharge still accelerates
 *                           reports "no steady discharge: <reason>" and no flow rate;
 *   numerical_failure_exit_3  a solve that cannot converge stops the run with exit status 3,
 *                           a message with time and step, the last good state checkpointed;
 *   finished_run_checkpoint  a finished run removes checkpoint.h5 unless
 *                           output.keep_checkpoint = true; --resume of such a run says why
 *                           there is nothing to resume (exit 2);
 *   finished_run_extended   a kept checkpoint lets --resume --set numerics.t_end=LATER extend a
 *                           finished run (same flow rate as the straight run to 1e-3); a
 *                           shorter t_end, a removed checkpoint, a discrete run are refused;
 *   memory_refused_and_setup_interruptible  a case whose memory estimate exceeds
 *                           numerics.max_memory or the machine's memory is refused (exit 2)
 *                           before anything is made; a stop requested before the set-up ends
 *                           the driver before its first step. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include "io/summary.h"
#include "run/run_env.h"
#include "sf_test.h"
#include "siloflow/case.h"
#include "siloflow/checkpoint.h"
#include "siloflow/continuum.h"
#include "siloflow/csv.h"
#include "siloflow/figure.h"
#include "siloflow/table.h"
#include "siloflow/vof.h"
#include "siloflow/vtk.h"

static const char *cli_path = NULL;
static const char *work_dir = NULL;

/* Runs `siloflow ARGS` (stdout and stderr into WORK_DIR/NAME.out); returns the exit status. */
static int run_cli(const char *name, const char *env, const char *args) {
  char cmd[4096];
  snprintf(cmd, sizeof cmd, "%s%s'%s' %s > '%s/%s.out' 2>&1", env ? env : "", env ? " " : "",
           cli_path, args, work_dir, name);
  int status = system(cmd);
  if (status == -1 || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

/* Whether WORK_DIR/NAME.out (run_cli's output) holds text; prints the output when not. */
static bool output_has(const char *name, const char *text) {
  char path[2048], buf[4096] = "";
  snprintf(path, sizeof path, "%s/%s.out", work_dir, name);
  FILE *f = fopen(path, "r");
  if (f) {
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    buf[n] = '\0';
    fclose(f);
  }
  if (!strstr(buf, text)) fprintf(stderr, "  %s.out lacks '%s':\n%s\n", name, text, buf);
  return strstr(buf, text) != NULL;
}

static void path_in(char *out, size_t n, const char *run, const char *file) {
  snprintf(out, n, "%s/%s/%s", work_dir, run, file);
}

static bool file_exists(const char *run, const char *file) {
  char path[2048];
  path_in(path, sizeof path, run, file);
  struct stat st;
  return stat(path, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0;
}

static sf_table *read_table(sf_test *t, const char *run, const char *file) {
  char path[2048];
  path_in(path, sizeof path, run, file);
  sf_table *tab = NULL;
  sf_error err;
  if (sf_table_read(path, &tab, &err) != SF_OK) {
    fprintf(stderr, "  %s\n", err.message);
    SF_CHECK(t, tab != NULL);
  }
  return tab;
}

static cJSON *read_summary(sf_test *t, const char *run) {
  char path[2048];
  path_in(path, sizeof path, run, "summary.json");
  cJSON *j = NULL;
  sf_error err;
  if (sf_json_read_file(path, &j, &err) != SF_OK) {
    fprintf(stderr, "  %s\n", err.message);
    SF_CHECK(t, j != NULL);
  }
  return j;
}

/* The uninterrupted quick run, shared by several tests (run once). */
static bool quick_run_done = false;
static bool quick_run(sf_test *t) {
  if (quick_run_done) return true;
  char args[2048];
  snprintf(args, sizeof args, "run continuum-2d-quick -o '%s/full' --force --quiet --threads 1",
           work_dir);
  int code = run_cli("full", NULL, args);
  SF_CHECK_INT(t, code, 0);
  quick_run_done = code == 0;
  return quick_run_done;
}

static void run_directory_complete(sf_test *t) {
  if (!quick_run(t)) return;
  static const char *const files[] = {"case.ini",
                                      "summary.json",
                                      "flow.csv",
                                      "outlet.csv",
                                      "surface.csv",
                                      "fields.pvd",
                                      "fields/fields_000000.vti",
                                      "log.txt"};
  for (size_t k = 0; k < sizeof files / sizeof files[0]; k++) {
    bool ok = file_exists("full", files[k]);
    if (!ok) fprintf(stderr, "  missing %s\n", files[k]);
    SF_CHECK(t, ok);
  }
  /* a finished run's checkpoint is removed (output.keep_checkpoint = false) */
  SF_CHECK(t, !file_exists("full", "checkpoint.h5"));
  static const char *const figures[] = {"flow_rate", "speed_streamlines", "surfaces",
                                        "outlet_profiles"};
  sf_plotter *plotter = sf_plotter_create(NULL);
  bool render = plotter && sf_plotter_can_render(plotter);
  sf_plotter_destroy(&plotter);
  for (size_t k = 0; k < sizeof figures / sizeof figures[0]; k++) {
    char name[128];
    snprintf(name, sizeof name, "figures/%s.dat", figures[k]);
    SF_CHECK(t, file_exists("full", name));
    snprintf(name, sizeof name, "figures/%s.gp", figures[k]);
    SF_CHECK(t, file_exists("full", name));
    snprintf(name, sizeof name, "figures/%s.png", figures[k]);
    if (render) SF_CHECK(t, file_exists("full", name));
  }

  /* The case: rho_p 1500, g 9.81, L 1, fill 1.9, H 2, 16 cells, t_end 0.958 s. */
  sf_case c;
  sf_error err;
  SF_CHECK(t, sf_case_load(&c, "continuum-2d-quick", &err) == SF_OK);
  double rho = c.material.rho_p, g = c.geometry.g, hp = c.geometry.fill_height, L = c.geometry.L;
  double h = L / c.numerics.cells;

  /* summary.json: every key of docs/outputs.md, a steady discharge. */
  cJSON *j = read_summary(t, "full");
  if (j) {
    static const char *const keys[] = {"model",
                                       "dimension",
                                       "L",
                                       "W",
                                       "D",
                                       "d",
                                       "y0",
                                       "g",
                                       "rho_p",
                                       "phi_b",
                                       "mass_flow_rate",
                                       "mass_flow_rate_stderr",
                                       "steady_window",
                                       "Q_hb",
                                       "Q_A",
                                       "u_mean",
                                       "v_mean",
                                       "phi_mean",
                                       "speed_center",
                                       "theta_center_deg",
                                       "steps",
                                       "cells",
                                       "wall_seconds",
                                       "status",
                                       "balance_drift",
                                       "mg_cycles_mean"};
    for (size_t k = 0; k < sizeof keys / sizeof keys[0]; k++) {
      bool has = cJSON_GetObjectItemCaseSensitive(j, keys[k]) != NULL;
      if (!has) fprintf(stderr, "  summary.json lacks %s\n", keys[k]);
      SF_CHECK(t, has);
    }
    const char *status = sf_json_string(j, "status");
    SF_CHECK(t, status && strcmp(status, "ok") == 0);
    SF_CHECK(t, strcmp(sf_json_string(j, "model"), "continuum") == 0);
    SF_CHECK_INT(t, (long)sf_json_number(j, "cells"), 16 * 32);
    double Q = sf_json_number(j, "mass_flow_rate"), Q_hb = sf_json_number(j, "Q_hb");
    /* Q_hb = Q / (rho sqrt(g) D^1.5) by definition (phi_b = 1). */
    SF_CHECK_REL(t, Q_hb, Q / (rho * sqrt(g) * pow(c.orifice.D, 1.5)), 1e-12);
    /* A mu(I) silo discharges with Q_hb of order one (0.78 at 64 cells; the 16-cell grid
     * differs by tens of percent): a loose sanity range, not a validation. */
    SF_CHECK(t, Q_hb > 0.3 && Q_hb < 1.5);
    SF_CHECK(t, sf_json_number(j, "mass_flow_rate_stderr") > 0);
    SF_CHECK(t, sf_json_number(j, "mass_flow_rate_stderr") < 0.1 * Q);
    SF_CHECK(t, isnan(sf_json_number(j, "Q_A")));
    cJSON *w = cJSON_GetObjectItemCaseSensitive(j, "steady_window");
    SF_CHECK(t, cJSON_IsArray(w) && cJSON_GetArraySize(w) == 2);
    if (cJSON_IsArray(w) && cJSON_GetArraySize(w) == 2) {
      double a = cJSON_GetArrayItem(w, 0)->valuedouble, b = cJSON_GetArrayItem(w, 1)->valuedouble;
      SF_CHECK(t, a >= 0 && a < b && b <= c.numerics.t_end * (1 + 1e-12));
    }
    /* The flow leaves outwards and downwards through the right wall. */
    SF_CHECK(t, sf_json_number(j, "u_mean") > 0);
    SF_CHECK(t, sf_json_number(j, "v_mean") < 0);
    double theta = sf_json_number(j, "theta_center_deg");
    SF_CHECK(t, theta > 0 && theta < 90);
    double phi = sf_json_number(j, "phi_mean");
    SF_CHECK(t, phi > 0.5 && phi <= 1 + 1e-12);
    SF_CHECK(t, sf_json_number(j, "balance_drift") < 1e-12);
    SF_CHECK(t, sf_json_number(j, "steps") > 10);
    cJSON_Delete(j);
  }

  /* flow.csv: t increasing from 0, outflow growing, inside falling by what flowed out. The
   * CSV has no dilation column: inside + outflow differs from inside(0) by the cumulative
   * VOF dilation term c div(u) dt, set by the projection's residual tolerance (1e-6 per
   * solve, relative), far below 1e-6 of the content; summary.json's balance_drift, which
   * includes the term, is checked to round-off above. */
  sf_table *flow = read_table(t, "full", "flow.csv");
  if (flow) {
    const double *tt = sf_table_column(flow, "t"), *in = sf_table_column(flow, "inside"),
                 *out = sf_table_column(flow, "outflow"), *q = sf_table_column(flow, "Q_i");
    SF_CHECK(t, tt && in && out && q && flow->nrows > 10);
    if (tt && in && out && q) {
      size_t n = flow->nrows;
      SF_CHECK_CLOSE(t, tt[0], 0, 0);
      SF_CHECK_CLOSE(t, tt[n - 1], c.numerics.t_end, 1e-12 * c.numerics.t_end);
      /* initial content rho h_p L (kg per m), exact cut fractions */
      SF_CHECK_REL(t, in[0], rho * hp * L, 1e-12);
      double worst = 0;
      bool monotone = true;
      for (size_t k = 1; k < n; k++) {
        monotone = monotone && tt[k] > tt[k - 1] && out[k] >= out[k - 1] && q[k] >= 0;
        worst = fmax(worst, fabs(in[k] + out[k] - in[0]) / in[0]);
      }
      SF_CHECK(t, monotone);
      SF_CHECK(t, worst < 1e-6);
      SF_CHECK(t, out[n - 1] > 0.1 * in[0]);
    }
    sf_table_destroy(&flow);
  }

  /* outlet.csv: outlet_bins rows over y/R in (-1, 1), phi in [0, 1], outward flow. */
  sf_table *outlet = read_table(t, "full", "outlet.csv");
  if (outlet) {
    const double *y = sf_table_column(outlet, "y_over_R"), *phi = sf_table_column(outlet, "phi"),
                 *u = sf_table_column(outlet, "u"), *v = sf_table_column(outlet, "v"),
                 *sp = sf_table_column(outlet, "speed");
    SF_CHECK(t, y && phi && u && v && sp);
    SF_CHECK_INT(t, outlet->nrows, c.output.outlet_bins);
    for (size_t k = 0; y && phi && u && v && sp && k < outlet->nrows; k++) {
      SF_CHECK(t, y[k] > -1 && y[k] < 1);
      SF_CHECK(t, phi[k] >= 0 && phi[k] <= 1 + 1e-12);
      SF_CHECK(t, u[k] > 0);
      /* the mean of |u| is at least the norm of the mean velocity (Jensen) */
      SF_CHECK(t, sp[k] >= hypot(u[k], v[k]) * (1 - 1e-12));
    }
    sf_table_destroy(&outlet);
  }

  /* surface.csv: nx columns per time; flat at h_p at t = 0 (exact cut cells: the height
   * function gives the plane's height to round-off), below h_p and above 0 later. */
  sf_table *surf = read_table(t, "full", "surface.csv");
  if (surf) {
    const double *tt = sf_table_column(surf, "t"), *x = sf_table_column(surf, "x"),
                 *hh = sf_table_column(surf, "h");
    SF_CHECK(t, tt && x && hh && surf->nrows % 16 == 0 && surf->nrows >= 32);
    for (size_t k = 0; tt && x && hh && k < surf->nrows; k++) {
      if (tt[k] == 0) SF_CHECK_CLOSE(t, hh[k], hp, 1e-12);
      SF_CHECK(t, hh[k] > 0 && hh[k] <= hp + 1e-12);
      SF_CHECK(t, x[k] > 0 && x[k] < L);
    }
    sf_table_destroy(&surf);
  }

  /* fields/fields_000000.vti: the arrays for ParaView; at t = 0 the fluid is at rest and
   * the pressure hydrostatic: in the bottom cell p = rho g (h_p - h/2) up to the light fluid
   * above h_p (density 1e-3 rho over 0.1 m: 1e-4 relative) and the discrete hydrostatic
   * integration of the cut cell (at most h/2 of the column of 1.9 m: 2 %). */
  char path[2048];
  path_in(path, sizeof path, "full", "fields/fields_000000.vti");
  sf_vtk_dataset *ds = NULL;
  SF_CHECK(t, sf_vtk_read(path, &ds, &err) == SF_OK);
  if (ds) {
    static const char *const arrays[] = {"u", "v", "p", "f", "eta", "I", "speed"};
    for (size_t k = 0; k < sizeof arrays / sizeof arrays[0]; k++) {
      const sf_vtk_array *a = sf_vtk_dataset_array(ds, arrays[k]);
      SF_CHECK(t, a != NULL && a->ntuples == 16 * 32);
    }
    const sf_vtk_array *p = sf_vtk_dataset_array(ds, "p"), *u = sf_vtk_dataset_array(ds, "speed");
    if (p && u) {
      SF_CHECK_REL(t, p->values[0], rho * g * (hp - 0.5 * h), 0.02);
      double umax = 0;
      for (size_t k = 0; k < u->ntuples; k++) umax = fmax(umax, fabs(u->values[k]));
      SF_CHECK_CLOSE(t, umax, 0, 0);
    }
    sf_vtk_dataset_destroy(&ds);
  }
}

/* The solver's fluxes balance the grain area to round-off while the silo discharges. The
 * VOF update conserves sum f h^2 exactly up to rounding of the boundary fluxes and of the
 * dilation term; the content (512 cells) is re-summed each step (relative rounding about
 * 512 x 1.1e-16) and the cumulative sums gather about one rounding per step (60 steps):
 * 1e-12 relative is a bound with a wide margin, six orders below any physical leak. */
static void volume_balance(sf_test *t) {
  sf_case c;
  sf_error err;
  SF_CHECK(t, sf_case_load(&c, "continuum-2d-quick", &err) == SF_OK);
  sf_continuum_params p;
  SF_CHECK(t, sf_continuum_params_from_case(&c, &p, &err) == SF_OK);
  sf_arena *arena = sf_arena_create((size_t)1 << 20);
  sf_continuum *s = NULL;
  SF_CHECK(t, arena && sf_continuum_create(&p, arena, NULL, &s, &err) == SF_OK);
  if (!s) {
    sf_arena_destroy(&arena);
    return;
  }
  double v0 = sf_continuum_grain_volume(s), out = 0, out_orifice = 0, dil = 0, worst = 0;
  /* 0.6 s: past the start-up, about 20 % of the content has left */
  double t_end = 0.6 / sqrt(c.geometry.L / c.geometry.g);
  sf_continuum_set_stop_time(s, t_end);
  while (sf_continuum_time(s) < t_end * (1 - 1e-12)) {
    sf_continuum_stats st;
    if (sf_continuum_step(s, &st, &err) != SF_OK) {
      fprintf(stderr, "  %s\n", err.message);
      SF_CHECK(t, false);
      break;
    }
    out += st.outflow_boundary;
    out_orifice += st.outflow;
    dil += st.dilation;
    worst = fmax(worst, fabs(sf_continuum_grain_volume(s) + out - dil - v0) / v0);
  }
  SF_CHECK(t, worst < 1e-12);
  SF_CHECK(t, out_orifice > 0.1 * v0);          /* it did discharge */
  SF_CHECK(t, out - out_orifice <= 1e-12 * v0); /* and only through the orifice */
  sf_continuum_destroy(&s);
  sf_arena_destroy(&arena);
}

static void compare_tables(sf_test *t, const char *file) {
  sf_table *a = read_table(t, "full", file), *b = read_table(t, "resumed", file);
  if (a && b) {
    SF_CHECK_INT(t, a->ncols, b->ncols);
    SF_CHECK_INT(t, a->nrows, b->nrows);
    if (a->ncols == b->ncols && a->nrows == b->nrows) {
      size_t differ = 0;
      for (size_t k = 0; k < a->ncols * a->nrows; k++)
        if (memcmp(&a->values[k], &b->values[k], sizeof(double)) != 0) differ++;
      if (differ) fprintf(stderr, "  %s: %zu values differ\n", file, differ);
      SF_CHECK_INT(t, differ, 0);
    }
  }
  sf_table_destroy(&a);
  sf_table_destroy(&b);
}

static void resume_bit_identical(sf_test *t) {
  if (!quick_run(t)) return;
  char args[2048];
  snprintf(args, sizeof args, "run continuum-2d-quick -o '%s/resumed' --force --quiet --threads 1",
           work_dir);
  SF_CHECK_INT(t, run_cli("interrupted", "SILOFLOW_STOP_AFTER_STEPS=40", args), 130);
  SF_CHECK(t, file_exists("resumed", "checkpoint.h5"));
  SF_CHECK(t, !file_exists("resumed", "summary.json"));
  snprintf(args, sizeof args, "run --resume -o '%s/resumed' --quiet --threads 1", work_dir);
  SF_CHECK_INT(t, run_cli("resume", NULL, args), 0);
  compare_tables(t, "flow.csv");
  compare_tables(t, "surface.csv");
  compare_tables(t, "outlet.csv");
  compare_tables(t, "stagnant.csv");
  cJSON *a = read_summary(t, "full"), *b = read_summary(t, "resumed");
  if (a && b) {
    int compared = 0;
    for (cJSON *item = a->child; item; item = item->next) {
      if (strcmp(item->string, "wall_seconds") == 0) continue;
      cJSON *other = cJSON_GetObjectItemCaseSensitive(b, item->string);
      SF_CHECK(t, other != NULL);
      if (!other) continue;
      char *ta = cJSON_PrintUnformatted(item), *tb = cJSON_PrintUnformatted(other);
      /* summary.h writes numbers with the digits that read back to the same double, so
       * equal printed values are equal doubles. */
      bool same = ta && tb && strcmp(ta, tb) == 0;
      if (!same) fprintf(stderr, "  summary %s: %s vs %s\n", item->string, ta, tb);
      SF_CHECK(t, same);
      free(ta);
      free(tb);
      compared++;
    }
    SF_CHECK(t, compared > 20);
  }
  cJSON_Delete(a);
  cJSON_Delete(b);
}

/* A run that has its result removes its checkpoint.h5 unless output.keep_checkpoint = true;
 * resuming it once the checkpoint is gone says so (exit status 2). A run that ends without a
 * result (exit status 3) keeps it, to be extended. */
static void finished_run_checkpoint(sf_test *t) {
  char args[2048];
  snprintf(args, sizeof args, "run continuum-2d-quick -o '%s/dropped' --force --quiet", work_dir);
  SF_CHECK_INT(t, run_cli("dropped", NULL, args), 0);
  SF_CHECK(t, file_exists("dropped", "summary.json"));
  SF_CHECK(t, !file_exists("dropped", "checkpoint.h5"));
  snprintf(args, sizeof args, "run --resume -o '%s/dropped' --quiet", work_dir);
  SF_CHECK_INT(t, run_cli("dropped_resume", NULL, args), 2);
  SF_CHECK(t, output_has("dropped_resume",
                         "has finished (summary.json) and its checkpoint.h5 was removed"));
  SF_CHECK(t, output_has("dropped_resume", "output.keep_checkpoint = true"));
  snprintf(args, sizeof args,
           "run continuum-2d-quick -o '%s/kept' --force --quiet --set output.keep_checkpoint=true",
           work_dir);
  SF_CHECK_INT(t, run_cli("kept", NULL, args), 0);
  SF_CHECK(t, file_exists("kept", "summary.json"));
  SF_CHECK(t, file_exists("kept", "checkpoint.h5"));
  snprintf(args, sizeof args,
           "run continuum-2d-quick -o '%s/no_result' --force --quiet --set numerics.t_end=0.1",
           work_dir);
  SF_CHECK_INT(t, run_cli("no_result", NULL, args), 3);
  SF_CHECK(t, file_exists("no_result", "summary.json"));
  SF_CHECK(t, file_exists("no_result", "checkpoint.h5"));
}

/* A run with its checkpoint is extended by --resume --set numerics.t_end=LATER: the quick
 * case run to 0.5 s (too short for a steady window: no result, exit status 3, checkpoint
 * kept) and extended to its own t_end (0.958 s) discharges like the run straight to 0.958 s (not
 * bit for bit: the first run's last step lands on 0.5 s); case.ini gets the new t_end. A shorter
 * t_end, a finished run whose checkpoint was removed and a discrete run are refused (exit status
 * 2). */
static void finished_run_extended(sf_test *t) {
  if (!quick_run(t)) return;
  char args[2048];
  snprintf(args, sizeof args,
           "run continuum-2d-quick -o '%s/extended' --force --quiet --threads 1 --set "
           "numerics.t_end=0.5 --set output.keep_checkpoint=true",
           work_dir);
  SF_CHECK_INT(t, run_cli("extended_first", NULL, args), 3);
  snprintf(args, sizeof args,
           "run --resume -o '%s/extended' --threads 1 --set numerics.t_end=0.958", work_dir);
  SF_CHECK_INT(t, run_cli("extended", NULL, args), 0);
  SF_CHECK(t, output_has("extended", "extending the run from numerics.t_end = 0.5 s to 0.958 s"));
  cJSON *a = read_summary(t, "full"), *b = read_summary(t, "extended");
  if (a && b) {
    SF_CHECK(t, sf_json_number(b, "t_end") == 0.958);
    SF_CHECK(t, strcmp(sf_json_string(b, "status"), "ok") == 0);
    double qa = sf_json_number(a, "mass_flow_rate"), qb = sf_json_number(b, "mass_flow_rate");
    printf("  extended run: Q = %.6g kg/s per m, straight run %.6g\n", qb, qa);
    SF_CHECK(t, fabs(qb - qa) < 1e-3 * qa);
  }
  cJSON_Delete(a);
  cJSON_Delete(b);
  sf_table *flow = NULL;
  char path[2048];
  path_in(path, sizeof path, "extended", "flow.csv");
  SF_CHECK(t, sf_table_read(path, &flow, NULL) == SF_OK);
  if (flow) {
    const double *time = sf_table_column(flow, "t");
    SF_CHECK(t, time && time[flow->nrows - 1] == 0.958);
    sf_table_destroy(&flow);
  }
  /* the outlet profiles average the accumulated integrals over the steady window: the
   * checkpoint's intervals merged into the longer run's (5e-4 from the straight run's;
   * read into the old layout they would be 10 % off) */
  sf_table *pa = NULL, *pb = NULL;
  path_in(path, sizeof path, "full", "outlet.csv");
  SF_CHECK(t, sf_table_read(path, &pa, NULL) == SF_OK);
  path_in(path, sizeof path, "extended", "outlet.csv");
  SF_CHECK(t, sf_table_read(path, &pb, NULL) == SF_OK);
  if (pa && pb) {
    const double *ua = sf_table_column(pa, "u"), *ub = sf_table_column(pb, "u");
    SF_CHECK(t, ua && ub && pa->nrows == pb->nrows && pa->nrows > 0);
    double worst = 0.0;
    for (size_t k = 0; ua && ub && k < pa->nrows && k < pb->nrows; k++)
      worst = fmax(worst, fabs(ub[k] - ua[k]) / fmax(fabs(ua[k]), 1e-3));
    printf("  extended run: outlet u within %.2e of the straight run's\n", worst);
    SF_CHECK(t, worst < 1e-2);
  }
  sf_table_destroy(&pa);
  sf_table_destroy(&pb);
  sf_case c;
  path_in(path, sizeof path, "extended", "case.ini");
  SF_CHECK(t, sf_case_load_file(&c, path, NULL) == SF_OK && c.numerics.t_end == 0.958);
  /* refused: shorter, removed checkpoint, discrete */
  snprintf(args, sizeof args, "run --resume -o '%s/extended' --quiet --set numerics.t_end=0.7",
           work_dir);
  SF_CHECK_INT(t, run_cli("shortened", NULL, args), 2);
  SF_CHECK(t, output_has("shortened", "can lengthen a run, not shorten it"));
  snprintf(args, sizeof args, "run continuum-2d-quick -o '%s/extend_dropped' --force --quiet",
           work_dir);
  SF_CHECK_INT(t, run_cli("extend_dropped_first", NULL, args), 0);
  snprintf(args, sizeof args,
           "run --resume -o '%s/extend_dropped' --quiet --set numerics.t_end=1.2", work_dir);
  SF_CHECK_INT(t, run_cli("extend_dropped", NULL, args), 2);
  SF_CHECK(t, output_has("extend_dropped", "its checkpoint.h5 was removed"));
  char cmd[4096];
  snprintf(
      cmd, sizeof cmd,
      "rm -rf '%s/extend_discrete' && mkdir '%s/extend_discrete' && '%s' cases --show "
      "discrete-2d-quick > '%s/extend_discrete/case.ini' && : > '%s/extend_discrete/checkpoint.h5'",
      work_dir, work_dir, cli_path, work_dir, work_dir);
  SF_CHECK(t, system(cmd) == 0);
  snprintf(args, sizeof args, "run --resume -o '%s/extend_discrete' --quiet --set numerics.t_end=1",
           work_dir);
  SF_CHECK_INT(t, run_cli("extend_discrete", NULL, args), 2);
  SF_CHECK(t, output_has("extend_discrete", "only a continuum run can be extended"));
}

/* A closed silo (orifice_D = 0: every wall no-slip, p = 0 only on the open top) starts at
 * rest with the discrete hydrostatic pressure, which balances gravity face by face, so it
 * must stay at rest: no flow, the surface flat at h_p, the content unchanged. With no net
 * force on any face the momentum right-hand sides are rounding errors of the hydrostatic
 * balance (order 1e-16 of rho g L), so the speed stays at round-off (3e-18 sqrt(g L)
 * observed); 1e-10 sqrt(g L) leaves a wide margin and still fails for any real motion
 * (a discharge moves at order 1). The surface heights are exact cut-cell sums: they stay at
 * h_p to round-off unless f moves, by at most u dt / h per step. */
static void closed_silo_at_rest(sf_test *t) {
  sf_case c;
  sf_error err;
  SF_CHECK(t, sf_case_load(&c, "continuum-2d-quick", &err) == SF_OK);
  sf_continuum_params p;
  SF_CHECK(t, sf_continuum_params_from_case(&c, &p, &err) == SF_OK);
  p.silo.orifice.D = 0;
  sf_arena *arena = sf_arena_create((size_t)1 << 20);
  sf_continuum *s = NULL;
  SF_CHECK(t, arena && sf_continuum_create(&p, arena, NULL, &s, &err) == SF_OK);
  if (!s) {
    sf_arena_destroy(&arena);
    return;
  }
  int nx = sf_continuum_nx(s), ny = sf_continuum_ny(s);
  for (int j = 0; j < ny; j++) SF_CHECK(t, !sf_continuum_is_orifice_face(s, j));
  double v0 = sf_continuum_grain_volume(s), umax = 0, out = 0;
  sf_continuum_set_stop_time(s, 2.0);
  while (sf_continuum_time(s) < 2.0 * (1 - 1e-12)) {
    sf_continuum_stats st;
    if (sf_continuum_step(s, &st, &err) != SF_OK) {
      fprintf(stderr, "  %s\n", err.message);
      SF_CHECK(t, false);
      break;
    }
    umax = fmax(umax, st.u_max);
    out += st.outflow_boundary;
  }
  SF_CHECK(t, umax < 1e-10);
  SF_CHECK_CLOSE(t, out, 0, 1e-14);
  SF_CHECK_REL(t, sf_continuum_grain_volume(s), v0, 1e-13);
  sf_vof_def def = sf_vof_default_def(nx, ny, sf_continuum_h(s));
  sf_vof *vof = NULL;
  SF_CHECK(t, sf_vof_create(&def, arena, &vof, &err) == SF_OK);
  double heights[64];
  if (vof && nx <= 64) {
    sf_vof_surface_height(vof, sf_continuum_field(s, SF_FIELD_F), heights);
    double hp = c.geometry.fill_height / c.geometry.L, worst = 0;
    for (int i = 0; i < nx; i++) worst = fmax(worst, fabs(heights[i] - hp));
    fprintf(stderr, "  closed silo: max speed %.3g sqrt(gL), surface deviation %.3g L\n", umax,
            worst);
    SF_CHECK(t, worst < 1e-9);
  }
  sf_vof_destroy(&vof);
  sf_continuum_destroy(&s);
  sf_arena_destroy(&arena);
}

/* A run that ends while the discharge is still accelerating must say so in status and
 * report no flow rate (docs/outputs.md: "ok" or a short reason, never a number it cannot
 * support). It keeps its outputs, but it is not reported as a success: exit status 3 (as the
 * sweep runner counts it), and the last line of its output says that no steady discharge
 * was found. */
static void unsteady_run_reports_reason(sf_test *t) {
  char args[2048];
  snprintf(args, sizeof args,
           "run continuum-2d-quick -o '%s/unsteady' --force --quiet --threads 1 --set "
           "numerics.t_end=0.2 "
           "--set numerics.dt_max=2ms",
           work_dir);
  SF_CHECK_INT(t, run_cli("unsteady", NULL, args), 3);
  char out_path[2048], text[8192] = "";
  snprintf(out_path, sizeof out_path, "%s/unsteady.out", work_dir);
  FILE *f = fopen(out_path, "r");
  size_t got = f ? fread(text, 1, sizeof text - 1, f) : 0;
  if (f) fclose(f);
  text[got] = '\0';
  while (got > 0 && text[got - 1] == '\n') text[--got] = '\0';
  const char *last = strrchr(text, '\n');
  last = last ? last + 1 : text;
  fprintf(stderr, "  unsteady run, last line: %s\n", last);
  SF_CHECK(t, strstr(last, "no steady discharge") != NULL);
  SF_CHECK(t, strstr(text, "done: results") == NULL);
  SF_CHECK(t, file_exists("unsteady", "flow.csv") && file_exists("unsteady", "outlet.csv"));
  cJSON *j = read_summary(t, "unsteady");
  if (j) {
    const char *status = sf_json_string(j, "status");
    SF_CHECK(t, status && strncmp(status, "no steady discharge: ", 21) == 0);
    SF_CHECK(t, isnan(sf_json_number(j, "mass_flow_rate")));
    SF_CHECK(t, isnan(sf_json_number(j, "Q_hb")));
    SF_CHECK(t, isnan(sf_json_number(j, "u_mean")));
    SF_CHECK(t, sf_json_number(j, "outflow_total") > 0); /* it had started to flow */
    cJSON_Delete(j);
  }
}

/* Shared machines: without OMP_WAIT_POLICY in the environment the program runs with the
 * passive wait policy (it executes itself once more with the variable set, since libgomp reads
 * it before main); a policy the user set is kept. The run's log says which one it had. */
static bool log_has(const char *run, const char *needle) {
  char path[2048], text[16384];
  path_in(path, sizeof path, run, "log.txt");
  FILE *f = fopen(path, "r");
  if (!f) return false;
  size_t got = fread(text, 1, sizeof text - 1, f);
  fclose(f);
  text[got] = '\0';
  return strstr(text, needle) != NULL;
}

static void wait_policy_defaults_to_passive(sf_test *t) {
  char args[2048];
  snprintf(args, sizeof args,
           "run continuum-2d-quick -o '%s/policy_default' --force --quiet --threads 2 --set "
           "numerics.t_end=0.02",
           work_dir);
  int rc = run_cli("policy_default", "env -u OMP_WAIT_POLICY", args);
  SF_CHECK(t, rc == 0 || rc == 3); /* too short for a steady window: no result, exit 3 */
  SF_CHECK(t, log_has("policy_default", "OpenMP wait policy passive"));
  snprintf(args, sizeof args,
           "run continuum-2d-quick -o '%s/policy_user' --force --quiet --threads 2 --set "
           "numerics.t_end=0.02",
           work_dir);
  rc = run_cli("policy_user", "OMP_WAIT_POLICY=active", args);
  SF_CHECK(t, rc == 0 || rc == 3);
  SF_CHECK(t, log_has("policy_user", "OpenMP wait policy active"));
}

/* A genuine numerical failure: one preconditioned iteration per solve cannot reach a
 * relative residual of 1e-14, a miss far beyond the solver's factor 1e3 of grace, so the
 * step fails with SF_ERR_NOT_CONVERGED. The run must stop with exit status 3, say when and
 * where, keep the last good state (here the initial one) in checkpoint.h5 and write no
 * summary.json (no result is reported as a success). */
static void numerical_failure_exit_3(sf_test *t) {
  char args[2048];
  snprintf(args, sizeof args,
           "run continuum-2d-quick -o '%s/failed' --force --quiet --threads 1 --set "
           "numerics.mg_max_cycles=1 "
           "--set numerics.mg_tolerance=1e-14",
           work_dir);
  SF_CHECK_INT(t, run_cli("failed", NULL, args), 3);
  SF_CHECK(t, !file_exists("failed", "summary.json"));
  char path[2048];
  snprintf(path, sizeof path, "%s/failed.out", work_dir);
  FILE *f = fopen(path, "r");
  char text[4096] = "";
  if (f) {
    size_t n = fread(text, 1, sizeof text - 1, f);
    text[n] = '\0';
    fclose(f);
  }
  SF_CHECK(t, strstr(text, "failed at t = ") != NULL && strstr(text, "step ") != NULL);
  SF_CHECK(t, strstr(text, "checkpoint.h5") != NULL);
  path_in(path, sizeof path, "failed", "checkpoint.h5");
  sf_checkpoint_reader *cr = NULL;
  sf_error err;
  SF_CHECK(t, sf_checkpoint_open(&cr, path, &err) == SF_OK);
  if (cr) {
    int64_t steps = -1;
    SF_CHECK(t, sf_checkpoint_get_int64(cr, "steps", &steps, &err) == SF_OK);
    SF_CHECK_INT(t, steps, 0);
    SF_CHECK(t, sf_checkpoint_has(cr, "solver/state"));
    sf_checkpoint_close(&cr);
  }
}

/* A case whose memory estimate exceeds numerics.max_memory, or the machine's memory, is
 * refused (exit status 2, the estimate and the limit named) before its run directory is
 * made or anything allocated; a signal that arrived before the set-up stops the driver
 * before its first step, with nothing saved. */
static void memory_refused_and_setup_interruptible(sf_test *t) {
  char args[1024], dir[512];
  snprintf(dir, sizeof dir, "%s/too_big", work_dir);
  snprintf(args, sizeof args,
           "run continuum-2d-quick -o '%s' --quiet --set numerics.max_memory=1MiB", dir);
  SF_CHECK_INT(t, run_cli("too_big", NULL, args), 2);
  SF_CHECK(t, output_has("too_big", "the case needs an estimated"));
  SF_CHECK(t, output_has("too_big", "(a 16 x 32 grid)"));
  SF_CHECK(t, output_has("too_big", "more than numerics.max_memory (1 MiB)"));
  struct stat st;
  SF_CHECK(t, stat(dir, &st) != 0);
  /* 4096 x 40960000 cells: refused at once against the machine's memory */
  snprintf(args, sizeof args,
           "run continuum-2d-quick -o '%s' --quiet --set numerics.cells=4096 --set geometry.H=1e4",
           dir);
  SF_CHECK_INT(t, run_cli("huge_grid", NULL, args), 2);
  SF_CHECK(t, output_has("huge_grid", "(a 4096 x 40960000 grid), more than the machine's memory"));
  SF_CHECK(t, stat(dir, &st) != 0);
  snprintf(args, sizeof args,
           "run discrete-2d-quick -o '%s' --quiet --set numerics.max_memory=10MB", dir);
  SF_CHECK_INT(t, run_cli("too_many_disks", NULL, args), 2);
  SF_CHECK(t, output_has("too_many_disks", "disks), more than numerics.max_memory"));
  SF_CHECK(t, stat(dir, &st) != 0);
  /* the quick case fits its default limit (the estimate is checked by every other run) */
  sf_case c;
  sf_error err;
  SF_CHECK_INT(t, sf_case_load(&c, "continuum-2d-quick", &err), SF_OK);
  SF_CHECK_INT(t, sf_run_check_memory(&c, &err), SF_OK);

  /* the driver itself: stop requested before the set-up */
  snprintf(dir, sizeof dir, "%s/setup_stop", work_dir);
  mkdir(dir, 0777);
  volatile sig_atomic_t stop = 1;
  sf_run_env env = {.dir = dir,
                    .case_origin = "builtin:continuum-2d-quick",
                    .quiet = true,
                    .stop_requested = &stop};
  sf_error_clear(&err);
  SF_CHECK_INT(t, sf_run_continuum(&c, &env, &err), SF_ERR_INTERRUPTED);
  SF_CHECK(t, strstr(err.message, "during the set-up") != NULL);
  SF_CHECK(t, !file_exists("setup_stop", "checkpoint.h5"));
}

/* One meaning per key: rho_p is the grain density and phi_b the packing fraction in the
 * continuum too, its fluid's bulk density being rho_p phi_b. Glass beads (2500 kg/m^3,
 * phi_b = 0.6) are the bulk density 1500 kg/m^3 of the quick case (rho_p 1500, phi_b 1):
 * the same mass flow rate and the same Q_hb (2500 x 0.6 is 1500 in doubles too, so the
 * runs agree to round-off). */
static void glass_beads_are_their_bulk_density(sf_test *t) {
  if (!quick_run(t)) return;
  char args[2048];
  snprintf(args, sizeof args,
           "run continuum-2d-quick -o '%s/glass' --force --quiet --threads 1 --set "
           "material.rho_p=2500 --set material.phi_b=0.6",
           work_dir);
  SF_CHECK_INT(t, run_cli("glass", NULL, args), 0);
  cJSON *a = read_summary(t, "full"), *b = read_summary(t, "glass");
  if (a && b) {
    SF_CHECK_REL(t, sf_json_number(b, "mass_flow_rate"), sf_json_number(a, "mass_flow_rate"),
                 1e-12);
    SF_CHECK_REL(t, sf_json_number(b, "Q_hb"), sf_json_number(a, "Q_hb"), 1e-12);
    SF_CHECK_REL(t, sf_json_number(b, "phi_b"), 0.6, 0);
  }
  cJSON_Delete(a);
  cJSON_Delete(b);
}

int main(int argc, char **argv) {
  if (argc < 3) {
    fprintf(stderr, "usage: %s SILOFLOW_EXECUTABLE WORK_DIR [TEST]\n", argv[0]);
    return 2;
  }
  cli_path = argv[1];
  work_dir = argv[2];
  mkdir(work_dir, 0777);
  static const sf_test_entry tests[] = {SF_TEST_ENTRY(run_directory_complete),
                                        SF_TEST_ENTRY(volume_balance),
                                        SF_TEST_ENTRY(resume_bit_identical),
                                        SF_TEST_ENTRY(closed_silo_at_rest),
                                        SF_TEST_ENTRY(wait_policy_defaults_to_passive),
                                        SF_TEST_ENTRY(unsteady_run_reports_reason),
                                        SF_TEST_ENTRY(numerical_failure_exit_3),
                                        SF_TEST_ENTRY(memory_refused_and_setup_interruptible),
                                        SF_TEST_ENTRY(finished_run_checkpoint),
                                        SF_TEST_ENTRY(finished_run_extended),
                                        SF_TEST_ENTRY(glass_beads_are_their_bulk_density)};
  return sf_test_run(argc - 2, argv + 2, tests, sizeof tests / sizeof tests[0]);
}
