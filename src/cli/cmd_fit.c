/* cmd_fit.c — `siloflow fit`: fits one of the scaling laws of docs/model.md §4 (fit.h) to a
 * CSV table and prints the parameters with their standard errors, the rms residual and
 * R^2, as text or JSON (cJSON, one object per fitted law), and optionally draws the data
 * and the fit in the law's collapsed coordinates (figure.h). docs/fit.md lists the laws,
 * their columns and real output. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "siloflow/case.h"
#include "siloflow/csv.h"
#include "siloflow/figure.h"
#include "siloflow/fit.h"
#include "siloflow/log.h"
#include "siloflow/table.h"

static const sf_cli_option options[] = {
    {"--law", "LAW",
     "3.4, 3.2, 3.3, GD, GW, A3, A4, A5-A8 (or one of A5..A8), 3.8 or 3.10 (required)"},
    {"--json", NULL, "print one JSON object per fitted law (an array for A5-A8)"},
    {"--plot", "FILE.png", "draw data and fit in the law's collapsed coordinates"},
    {"--output", "FILE.json", "also write the JSON to FILE.json"},
    {"--geometry", "rect|cyl", "constants for --size-correction and for GD/GW (default rect)"},
    {"--size-correction", NULL,
     "3.2-3.4: fit Q_A / (G_D G_W) with the geometry's G (needs a d column)"},
    {"--cD", "X", "GD/GW: c_D of the eq. 3.4 reference (default: the geometry's)"},
    {"--cW", "X", "GD/GW: c_W of the eq. 3.4 reference (default: the geometry's)"},
    {"--per-law-beta", NULL, "A5-A8: fit each law with its own beta instead of one shared beta"},
    {"--phi", "X", "phi_b where the table has no phi_b column (default 0.6)"},
    {"--rho", "DENSITY", "rho_p where the table has no rho_p column, kg/m^3 (default 2500)"},
    {"--g", "ACCEL", "gravity, m/s^2 (default 9.81)"},
    {"--A-min", "X", "3.2-3.4, 3.10: use only rows with A >= X"},
    {"--A-max", "X", "3.2-3.4, 3.10: use only rows with A <= X"},
    {0, 0, 0}};

static const char details[] =
    "FILE.csv has a header of column names; '#' lines are comments, empty cells and nan are\n"
    "skipped. Columns per law: 3.2/3.3/3.4: D, W, Q (kg/s) [phi_b, rho_p, d] or A, Q_A;\n"
    "GD/GW: D, W, d, Q; A3: y_over_R, phi; A4: y_over_R, u (outlet.csv); A5-A8: D, d and\n"
    "phi_mean, u_mean, v_mean, Q [phi_b, rho_p]; 3.8: D, U_0; 3.10: A (or D, W) and theta_deg.\n"
    "The fits are non-linear least squares (GSL multifit_nlinear, trust region); standard\n"
    "errors are from the covariance scaled by chi2/(n-p). Every constant is printed with\n"
    "the fit's R^2; below R^2 = 0.9 a warning says not to use the constants. Skipped rows\n"
    "are named by line, with the reason. Exit status 2 for a bad file, missing columns or\n"
    "a law whose parameters the rows cannot determine (e.g. law 3.4 on rows at one A),\n"
    "3 when the fit does not converge, 4 when the file cannot be read. See docs/fit.md.";

typedef struct {
  sf_fit_law law;
  bool have_law, json;
  const char *file, *plot, *output;
  sf_fit_options opt;
} fit_args;

static int bad(const char *option, const char *message) {
  fprintf(stderr, "siloflow fit: %s: %s\n", option, message);
  return 2;
}

static int parse_number(const char *option, const char *text, sf_unit unit, double *value) {
  sf_error err;
  if (sf_parse_quantity(text, unit, value, &err) != SF_OK) return bad(option, err.message);
  return 0;
}

static int parse_args(int argc, char **argv, fit_args *a) {
  a->opt = sf_fit_default_options();
  for (int i = 1; i < argc;) {
    const char *v = NULL;
    bool missing = false;
    if (sf_cli_take(argc, argv, &i, "--law", &v, &missing)) {
      if (missing) return 2;
      if (!sf_fit_law_parse(v, &a->law))
        return bad(
            "--law",
            "accepted laws: 3.4, 3.2, 3.3, GD, GW, A3, A4, A5-A8, A5, A6, A7, A8, 3.8, 3.10");
      a->have_law = true;
    } else if (sf_cli_take(argc, argv, &i, "--json", NULL, &missing)) {
      a->json = true;
    } else if (sf_cli_take(argc, argv, &i, "--plot", &v, &missing)) {
      if (missing) return 2;
      a->plot = v;
    } else if (sf_cli_take(argc, argv, &i, "--output", &v, &missing)) {
      if (missing) return 2;
      a->output = v;
    } else if (sf_cli_take(argc, argv, &i, "--geometry", &v, &missing)) {
      if (missing) return 2;
      if (!sf_silo_shape_parse(v, &a->opt.geometry))
        return bad("--geometry", "accepted values: rect, cyl");
    } else if (sf_cli_take(argc, argv, &i, "--size-correction", NULL, &missing)) {
      a->opt.size_correction = true;
    } else if (sf_cli_take(argc, argv, &i, "--per-law-beta", NULL, &missing)) {
      a->opt.shared_beta = false;
    } else if (sf_cli_take(argc, argv, &i, "--cD", &v, &missing)) {
      if (missing || parse_number("--cD", v, SF_UNIT_NONE, &a->opt.c_D)) return 2;
      if (!(a->opt.c_D > 0)) return bad("--cD", "must be > 0");
    } else if (sf_cli_take(argc, argv, &i, "--cW", &v, &missing)) {
      if (missing || parse_number("--cW", v, SF_UNIT_NONE, &a->opt.c_W)) return 2;
      if (!(a->opt.c_W > 0)) return bad("--cW", "must be > 0");
    } else if (sf_cli_take(argc, argv, &i, "--phi", &v, &missing)) {
      if (missing || parse_number("--phi", v, SF_UNIT_NONE, &a->opt.phi_b)) return 2;
      if (!(a->opt.phi_b > 0 && a->opt.phi_b <= 1)) return bad("--phi", "accepted range (0, 1]");
    } else if (sf_cli_take(argc, argv, &i, "--rho", &v, &missing)) {
      if (missing || parse_number("--rho", v, SF_UNIT_DENSITY, &a->opt.rho_p)) return 2;
      if (!(a->opt.rho_p > 0)) return bad("--rho", "must be > 0 kg/m^3");
    } else if (sf_cli_take(argc, argv, &i, "--g", &v, &missing)) {
      if (missing || parse_number("--g", v, SF_UNIT_ACCEL, &a->opt.g)) return 2;
      if (!(a->opt.g > 0)) return bad("--g", "must be > 0 m/s^2");
    } else if (sf_cli_take(argc, argv, &i, "--A-min", &v, &missing)) {
      if (missing || parse_number("--A-min", v, SF_UNIT_NONE, &a->opt.A_min)) return 2;
    } else if (sf_cli_take(argc, argv, &i, "--A-max", &v, &missing)) {
      if (missing || parse_number("--A-max", v, SF_UNIT_NONE, &a->opt.A_max)) return 2;
    } else if (argv[i][0] == '-' && argv[i][1] != '\0') {
      sf_cli_unknown_option(&sf_cmd_fit, argv[i]);
      return 2;
    } else {
      if (a->file) return bad(argv[i], "only one FILE.csv may be given");
      a->file = argv[i++];
    }
  }
  if (!a->have_law) return bad("--law", "required: which law to fit, e.g. --law 3.4");
  if (!a->file) return bad("FILE.csv", "required: the table to fit");
  return 0;
}

static cJSON *result_json(const sf_fit_result *r, const char *file) {
  cJSON *o = cJSON_CreateObject();
  cJSON_AddStringToObject(o, "law", r->law_name);
  cJSON_AddStringToObject(o, "equation", r->equation);
  cJSON_AddStringToObject(o, "residual", r->residual);
  cJSON_AddStringToObject(o, "file", file);
  cJSON_AddNumberToObject(o, "n", (double)r->n);
  cJSON_AddNumberToObject(o, "skipped", (double)r->skipped);
  cJSON_AddStringToObject(o, "skipped_rows", r->skipped_rows);
  cJSON *p = cJSON_AddObjectToObject(o, "parameters"), *e = cJSON_AddObjectToObject(o, "stderr");
  for (int j = 0; j < r->nparams; j++) {
    cJSON_AddNumberToObject(p, r->names[j], r->value[j]);
    cJSON_AddNumberToObject(e, r->names[j], r->std_error[j]);
  }
  cJSON_AddNumberToObject(o, "rms_residual", r->rms_residual);
  cJSON_AddNumberToObject(o, "r2", r->r2);
  cJSON_AddBoolToObject(o, "r2_below_threshold", isfinite(r->r2) && r->r2 < SF_FIT_R2_WARN);
  cJSON_AddNumberToObject(o, "chi2", r->chi2);
  cJSON_AddBoolToObject(o, "converged", r->converged);
  cJSON_AddNumberToObject(o, "iterations", r->iterations);
  cJSON_AddStringToObject(o, "message", r->message);
  return o;
}

static void print_text(const sf_fit_result *r, const char *file) {
  printf("law %s: %s\n", r->law_name, r->equation);
  printf("  %s: %zu points%s", file, r->n, r->skipped ? "" : "\n");
  if (r->skipped) printf(" (%zu rows skipped: %s)\n", r->skipped, r->skipped_rows);
  for (int j = 0; j < r->nparams; j++)
    printf("  %-10s = %-12.6g +- %.3g (%.2g %%), R^2 = %.4f\n", r->names[j], r->value[j],
           r->std_error[j], r->value[j] != 0 ? 100 * r->std_error[j] / fabs(r->value[j]) : INFINITY,
           r->r2);
  printf("  residuals in %s: rms %.4g, chi2 %.4g, R^2 = %.6f\n", r->residual, r->rms_residual,
         r->chi2, r->r2);
  printf("  %s\n", r->message);
  if (isfinite(r->r2) && r->r2 < SF_FIT_R2_WARN)
    printf(
        "  warning: R^2 = %.4f is below %.2f: law %s does not describe these data, do not use "
        "its constants (docs/fit.md, \"Trust\")\n",
        r->r2, SF_FIT_R2_WARN, r->law_name);
}

/* The warning of a fit below the R^2 threshold, on standard error (also with --json). */
static void warn_low_r2(const sf_fit_result *r) {
  if (isfinite(r->r2) && r->r2 < SF_FIT_R2_WARN)
    fprintf(stderr,
            "siloflow fit: warning: law %s: R^2 = %.4f is below %.2f: the law does not describe "
            "these data, do not use its constants\n",
            r->law_name, r->r2, SF_FIT_R2_WARN);
}

/* One curve of n points over [lo, hi] (log-spaced when logx). */
static void fill_curve(const sf_fit_result *r, double lo, double hi, bool logx, double *x,
                       double *y, int n, double (*f)(const sf_fit_result *, double)) {
  for (int k = 0; k < n; k++) {
    double s = (double)k / (n - 1);
    x[k] = logx ? exp(log(lo) + s * (log(hi) - log(lo))) : lo + s * (hi - lo);
    y[k] = f(r, x[k]);
  }
}

static double asymptote_hb(const sf_fit_result *r, double A) {
  return sf_fit_param(r, "c_D") * pow(A, 1.5);
}
static double asymptote_wf(const sf_fit_result *r, double A) {
  return sf_fit_param(r, "c_W") * A;
}

enum { CURVE_POINTS = 200 };

static int draw(const fit_args *a, const sf_fit_result *res, int nres) {
  sf_series series[12];
  double *buffers[12] = {0};
  char titles[12][96];
  size_t ns = 0;
  bool logx = res[0].logx, logy = res[0].logy;
  int rc = 0;
  for (int k = 0; k < nres && rc == 0; k++) {
    const sf_fit_result *r = &res[k];
    if (r->npoints == 0) continue;
    double lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < r->npoints; i++) {
      lo = fmin(lo, r->x[i]);
      hi = fmax(hi, r->x[i]);
    }
    if (r->law == SF_LAW_A3 || r->law == SF_LAW_A4) {
      lo = -1;
      hi = 1;
    } else if (logx) {
      lo /= 1.5;
      hi *= 1.5;
    } else if (r->law == SF_LAW_3_8) {
      lo = 0;
    }
    if (nres > 1)
      snprintf(titles[ns], sizeof titles[0], "%s data", r->law_name);
    else
      snprintf(titles[ns], sizeof titles[0], "data");
    series[ns] = (sf_series){titles[ns], r->x, r->y, NULL, r->npoints, SF_SERIES_POINTS};
    ns++;
    int ncurves = r->law == SF_LAW_3_4 ? 3 : 1;
    for (int c = 0; c < ncurves; c++) {
      double *buf = malloc(2 * CURVE_POINTS * sizeof *buf);
      if (!buf) {
        rc = 4;
        break;
      }
      buffers[ns] = buf;
      double (*f)(const sf_fit_result *, double) = c == 0   ? sf_fit_curve
                                                   : c == 1 ? asymptote_hb
                                                            : asymptote_wf;
      fill_curve(r, lo, hi, logx, buf, buf + CURVE_POINTS, CURVE_POINTS, f);
      if (c == 0) {
        int w = snprintf(titles[ns], sizeof titles[0], "fit %s:", r->law_name);
        for (int j = 0; j < r->nparams && w > 0 && (size_t)w < sizeof titles[0]; j++)
          w += snprintf(titles[ns] + w, sizeof titles[0] - (size_t)w, " %s=%.3g", r->names[j],
                        r->value[j]);
      } else {
        snprintf(titles[ns], sizeof titles[0], "%s",
                 c == 1 ? "c_D A^{1.5} (eq. 3.2)" : "c_W A (eq. 3.3)");
      }
      series[ns] =
          (sf_series){titles[ns], buf, buf + CURVE_POINTS, NULL, CURVE_POINTS, SF_SERIES_LINES};
      ns++;
    }
  }
  if (rc == 0) {
    sf_logger log;
    sf_logger_init(&log, false);
    sf_plotter *p = sf_plotter_create(&log);
    char title[160];
    /* No file name in the title: gnuplot's enhanced text would read its '_' as subscripts. */
    snprintf(title, sizeof title, "law %s, %zu points, R^2 = %.4f",
             a->law == SF_LAW_A5_A8 ? "A5-A8" : res[0].law_name, res[0].n, res[0].r2);
    sf_figure fig;
    memset(&fig, 0, sizeof fig);
    fig.title = title;
    fig.xlabel = res[0].xlabel;
    fig.ylabel = nres > 1 ? "normalised outlet means and flow rate" : res[0].ylabel;
    fig.logx = logx;
    fig.logy = logy;
    fig.series = series;
    fig.nseries = ns;
    sf_error err;
    sf_status st = p ? sf_figure_write(p, &fig, a->plot, &err) : SF_ERR_NOMEM;
    if (!p) snprintf(err.message, sizeof err.message, "out of memory");
    sf_plotter_destroy(&p);
    if (st != SF_OK) {
      fprintf(stderr, "siloflow fit: --plot %s: %s\n", a->plot, err.message);
      rc = sf_status_exit_code(st);
    }
  } else {
    fprintf(stderr, "siloflow fit: out of memory drawing %s\n", a->plot);
  }
  for (size_t k = 0; k < 12; k++) free(buffers[k]);
  return rc;
}

static int write_json(const fit_args *a, const sf_fit_result *res, int nres) {
  cJSON *root = nres == 1 ? result_json(&res[0], a->file) : cJSON_CreateArray();
  if (nres != 1)
    for (int k = 0; k < nres; k++) cJSON_AddItemToArray(root, result_json(&res[k], a->file));
  char *text = cJSON_Print(root);
  cJSON_Delete(root);
  if (!text) {
    fprintf(stderr, "siloflow fit: out of memory\n");
    return 4;
  }
  int rc = 0;
  if (a->json) printf("%s\n", text);
  if (a->output) {
    FILE *f = fopen(a->output, "w");
    if (!f || fprintf(f, "%s\n", text) < 0 || fclose(f) != 0) {
      fprintf(stderr, "siloflow fit: --output %s: cannot write the file\n", a->output);
      rc = 4;
    }
  }
  free(text);
  return rc;
}

static int cmd_main(const sf_cli_command *self, int argc, char **argv) {
  (void)self;
  fit_args a;
  memset(&a, 0, sizeof a);
  int rc = parse_args(argc, argv, &a);
  if (rc) return rc;
  sf_table *table = NULL;
  sf_error err;
  sf_status rs = sf_table_read(a.file, &table, &err);
  if (rs != SF_OK) {
    /* A malformed table is bad input (exit 2); a file that cannot be read is an I/O error
     * (exit 4), as everywhere else. */
    fprintf(stderr, "siloflow fit: %s\n", err.message);
    return sf_status_exit_code(rs);
  }
  sf_fit_result res[4];
  memset(res, 0, sizeof res);
  int nres = 0;
  sf_status st = sf_fit_law_table(a.law, table, &a.opt, res, 4, &nres, &err);
  if (st != SF_OK && st != SF_ERR_NOT_CONVERGED) {
    fprintf(stderr, "siloflow fit: law %s: %s\n", sf_fit_law_name(a.law), err.message);
    rc = sf_status_exit_code(st);
  } else {
    if (st == SF_ERR_NOT_CONVERGED)
      fprintf(stderr, "siloflow fit: law %s: %s; the values below are where the solver stopped\n",
              sf_fit_law_name(a.law), err.message);
    for (int k = 0; k < nres; k++) warn_low_r2(&res[k]);
    if (!a.json)
      for (int k = 0; k < nres; k++) print_text(&res[k], a.file);
    if (a.json || a.output) rc = write_json(&a, res, nres);
    fflush(stdout);
    if (rc == 0 && a.plot) rc = draw(&a, res, nres);
    if (rc == 0 && st != SF_OK) rc = sf_status_exit_code(st);
  }
  for (int k = 0; k < 4; k++) sf_fit_result_release(&res[k]);
  sf_table_destroy(&table);
  return rc;
}

const sf_cli_command sf_cmd_fit = {
    "fit",
    "--law LAW [options] FILE.csv",
    "fit a scaling law of docs/model.md section 4 to a table of runs or measurements",
    details,
    options,
    cmd_main};
