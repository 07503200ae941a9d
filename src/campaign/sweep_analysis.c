/* sweep_analysis.c — the analysis of a sweep: the scaling-law fits over its finished runs,
 * the comparison with the experimental predictor, and the figures.
 *
 * Runs are grouped by model and dimension from their summary.json: continuum pure 2D
 * (W null), continuum pseudo-3D, discrete 2D, discrete 3D (the spheres of the thin silo). Fits
 * (fit.h, docs/model.md §4; docs/sweep.md): pseudo-3D continuum:  3.4 (c_D, c_W) on every run; 3.2
 * (c_D) on the runs with A <= A_c/2 and 3.3 (c_W) on those with A >= 2 A_c, A_c = (c_W/c_D)^2 from
 * the 3.4 fit (the asymptotic regimes), when there are at least two such runs; 3.10 (gamma_1,
 * gamma_2) on (A, theta). all continuum runs:   3.8 (c_U) on (D, U_0 = speed_center). discrete
 * runs:        A5-A8 together with one shared beta. discrete 3D runs:     3.4 (c_D, c_W) on (A,
 * Q_A), with at least 3 runs (sweep_thin.c has their Q(D) beside the correlation and the pseudo-3D
 * continuum). every run with an outlet.csv: A3 (nu_phi) and A4 (nu_u) on its profiles. The fit
 * inputs are written as CSV beside the results (analysis/fit-*.csv), so that `siloflow fit --law L
 * FILE` reproduces each fit.
 *
 * Comparison on common dimensionless axes, per run: D/d, A = D/W, the Hagen–Beverloo
 * flow rate Q_hb = Q_per_thickness/(rho_p phi_b sqrt(g) D^1.5) of the simulation and of
 * the predictor (predict.h, rectangular silo constants; for pure 2D runs the predictor's
 * W -> infinity limit Q_hb = c_D G_D(D/d), since G_W -> 1 and Q_A/A^{3/2} -> c_D).
 *
 * Figures (figure.h: PNG + gnuplot script + data side by side, in analysis/figures/). */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "campaign/sweep.h"
#include "io/rundir.h"
#include "run/flow_field.h"
#include "siloflow/csv.h"
#include "siloflow/figure.h"
#include "siloflow/fit.h"
#include "siloflow/predict.h"
#include "siloflow/streamline.h"
#include "siloflow/table.h"
#include "siloflow/vtk.h"

/* ---- The runs' data ---- */

static const char *const group_names[SF_SWEEP_NGROUPS] = {"continuum-2d", "continuum-pseudo3d",
                                                          "discrete-2d", "discrete-3d"};

const char *sf_sweep_group_name(sf_sweep_group g) {
  return group_names[g];
}

static double num(const sf_sweep_results *r, size_t i, const char *key) {
  return sf_sweep_results_number(r, i, key);
}

/* Reads the quantities of every finished run. */
static void extract(const sf_sweep *s, const sf_sweep_results *r, sf_sweep_analysis *a) {
  for (size_t i = 0; i < r->nruns; i++) {
    if (r->state[i] != SF_RUN_DONE || !r->summary[i]) continue;
    sf_sweep_point *p = &a->points[a->npoints];
    memset(p, 0, sizeof *p);
    p->run = i;
    const char *model = sf_sweep_results_text(r, i, "model");
    double W = num(r, i, "W");
    bool discrete = model && strcmp(model, "discrete") == 0;
    /* "dimension": 2, "pseudo-3d" (text, NaN here) or 3 */
    bool spheres = discrete && num(r, i, "dimension") == 3.0;
    bool p3d = !discrete && isfinite(W) && W > 0;
    bool thick = p3d || spheres; /* Q is the rate through the whole thickness W */
    p->group = spheres    ? SF_GROUP_DISCRETE_3D
               : discrete ? SF_GROUP_DISCRETE
               : p3d      ? SF_GROUP_PSEUDO3D
                          : SF_GROUP_CONTINUUM_2D;
    p->D = num(r, i, "D");
    p->W = thick ? W : NAN;
    p->d = num(r, i, "d");
    p->g = num(r, i, "g");
    if (!isfinite(p->g)) p->g = 9.81;
    p->rho_p = num(r, i, "rho_p");
    p->phi_b = num(r, i, "phi_b");
    p->Q = num(r, i, "mass_flow_rate");
    p->Q_err = num(r, i, "mass_flow_rate_stderr");
    p->u_mean = num(r, i, "u_mean");
    p->v_mean = num(r, i, "v_mean");
    p->phi_mean = num(r, i, "phi_mean");
    p->U0 = num(r, i, "speed_center");
    p->theta_deg = num(r, i, "theta_center_deg");
    p->wall = num(r, i, "wall_seconds");
    p->A = thick ? p->D / p->W : NAN;
    /* Per unit thickness: pseudo-3D Q is the 3D rate rho W Q2D (docs/model.md §2); the
     * spheres' Q is the 3D rate itself. */
    double Qt = thick ? p->Q / p->W : p->Q;
    double scale = p->rho_p * p->phi_b;
    p->Q_hb = Qt / (scale * sqrt(p->g) * pow(p->D, 1.5));
    p->Q_A = thick ? p->Q / (scale * sqrt(p->g * pow(p->W, 5))) : NAN;
    p->u_D = Qt / (scale * p->D);
    /* The predictor on the same axes. */
    sf_predict_constants k = sf_predict_constants_of(SF_SILO_RECT);
    p->Q_predicted = NAN;
    if (thick) {
      sf_predict_input in = sf_predict_default_input(SF_SILO_RECT);
      in.D = p->D;
      in.W = p->W;
      in.d = p->d;
      in.phi_b = p->phi_b;
      in.rho_p = p->rho_p;
      in.g = p->g;
      sf_predict_result pr;
      if (sf_predict(&in, &pr, NULL) == SF_OK) {
        p->Q_predicted = pr.mass_flow_rate;
        p->Q_hb_predicted = pr.mass_flow_rate / p->W / (scale * sqrt(p->g) * pow(p->D, 1.5));
      } else {
        p->Q_hb_predicted = NAN;
      }
    } else {
      p->Q_hb_predicted = k.c_D * (1.0 - k.alpha_D * exp(-k.beta_D * p->D / p->d));
    }
    a->npoints++;
    a->count[p->group]++;
  }
  (void)s;
}

/* ---- Fit inputs as tables -------------------------------------------------------------------- */

static void csv_number(FILE *f, double v) {
  if (isfinite(v))
    fprintf(f, ",%.17g", v);
  else
    fputs(",nan", f);
}

/* Writes the group's points as a CSV table that fit.h reads (and `siloflow fit` too). */
static sf_status write_fit_input(const sf_sweep_analysis *a, sf_sweep_group g, const char *path,
                                 sf_error *err) {
  FILE *f = fopen(path, "w");
  if (!f) return sf_error_set(err, SF_ERR_IO, "%s: cannot write: %s", path, strerror(errno));
  fprintf(f, "# fit input of the %s runs of the sweep (one row per finished run)\n",
          group_names[g]);
  fputs("run,D,W,d,A,Q,Q_err,phi_b,rho_p,g,speed_center,theta_center_deg,phi_mean,u_mean,v_mean\n",
        f);
  for (size_t k = 0; k < a->npoints; k++) {
    const sf_sweep_point *p = &a->points[k];
    if (p->group != g) continue;
    fprintf(f, "%zu", p->run);
    double v[] = {p->D,     p->W, p->d,  p->A,         p->Q,        p->Q_err,  p->phi_b,
                  p->rho_p, p->g, p->U0, p->theta_deg, p->phi_mean, p->u_mean, p->v_mean};
    for (size_t c = 0; c < sizeof v / sizeof v[0]; c++) csv_number(f, v[c]);
    fputc('\n', f);
  }
  if (fclose(f) != 0) return sf_error_set(err, SF_ERR_IO, "%s: write error", path);
  return SF_OK;
}

static sf_sweep_fit *new_fit(sf_sweep_analysis *a, sf_sweep_group g, const char *what) {
  if (a->nfits >= SF_SWEEP_MAX_FITS) return NULL;
  sf_sweep_fit *f = &a->fits[a->nfits++];
  memset(f, 0, sizeof *f);
  f->group = g;
  snprintf(f->note, sizeof f->note, "%s", what);
  return f;
}

/* Fits law on table into new entries; a failure is recorded as a note, not an error. */
static void fit_into(sf_sweep_analysis *a, sf_sweep_group g, sf_fit_law law, const sf_table *t,
                     const sf_fit_options *opt, const char *note, sf_logger *log) {
  sf_fit_result res[4];
  memset(res, 0, sizeof res);
  int n = 0;
  sf_error err;
  sf_error_clear(&err);
  sf_status st = sf_fit_law_table(law, t, opt, res, 4, &n, &err);
  if (st != SF_OK && st != SF_ERR_NOT_CONVERGED) {
    sf_sweep_fit *f = new_fit(a, g, "");
    if (f) {
      f->failed = true;
      snprintf(f->law, sizeof f->law, "%s", sf_fit_law_name(law));
      snprintf(f->note, sizeof f->note, "not fitted: %.200s", err.message);
    }
    sf_log_warn(log, "sweep analysis: law %s on the %s runs: %s", sf_fit_law_name(law),
                group_names[g], err.message);
    for (int k = 0; k < n; k++) sf_fit_result_release(&res[k]);
    return;
  }
  for (int k = 0; k < n; k++) {
    sf_sweep_fit *f = new_fit(a, g, note);
    if (!f) {
      sf_fit_result_release(&res[k]);
      continue;
    }
    f->result = res[k];
    f->has_result = true;
    snprintf(f->law, sizeof f->law, "%s", res[k].law_name);
    if (!res[k].converged)
      snprintf(f->note + strlen(f->note), sizeof f->note - strlen(f->note),
               "%snot converged: %.100s", f->note[0] ? "; " : "", res[k].message);
  }
}

/* Records a law left out for lack of runs in its range. */
static void skipped(sf_sweep_analysis *a, sf_sweep_group g, const char *law, const char *range,
                    size_t n) {
  sf_sweep_fit *f = new_fit(a, g, "");
  if (!f) return;
  f->failed = true;
  snprintf(f->law, sizeof f->law, "%s", law);
  snprintf(f->note, sizeof f->note, "not fitted: %zu run%s among the %s (at least 2 needed)", n,
           n == 1 ? "" : "s", range);
}

const sf_sweep_fit *sf_sweep_analysis_fit(const sf_sweep_analysis *a, sf_sweep_group g,
                                          const char *law) {
  for (size_t k = 0; k < a->nfits; k++)
    if (a->fits[k].group == g && a->fits[k].has_result && strcmp(a->fits[k].law, law) == 0)
      return &a->fits[k];
  return NULL;
}

double sf_sweep_analysis_param(const sf_sweep_analysis *a, sf_sweep_group g, const char *law,
                               const char *name, double *std_error) {
  const sf_sweep_fit *f = sf_sweep_analysis_fit(a, g, law);
  if (std_error) *std_error = NAN;
  if (!f) return NAN;
  for (int k = 0; k < f->result.nparams; k++)
    if (strcmp(f->result.names[k], name) == 0) {
      if (std_error) *std_error = f->result.std_error[k];
      return f->result.value[k];
    }
  return NAN;
}

/* Pure 2D continuum runs: the Hagen-Beverloo constant C = mean Q_hb for each grain size
 * (the 2D form of eq. 3.2, Q_per_thickness = C rho_p phi_b sqrt(g) D^1.5), with the standard
 * error of the mean; R^2 is not defined for a constant and is left NaN. */
static void mean_Q_hb(sf_sweep_analysis *a) {
  double seen[64];
  size_t nseen = 0;
  for (size_t k = 0; k < a->npoints; k++) {
    const sf_sweep_point *p = &a->points[k];
    if (p->group != SF_GROUP_CONTINUUM_2D || !isfinite(p->Q_hb)) continue;
    bool done = false;
    for (size_t q = 0; q < nseen; q++) done |= fabs(seen[q] - p->d) <= 1e-9 * p->d;
    if (done || nseen == 64) continue;
    seen[nseen++] = p->d;
    double sum = 0, sum2 = 0;
    size_t n = 0;
    for (size_t j = 0; j < a->npoints; j++) {
      const sf_sweep_point *r = &a->points[j];
      if (r->group != SF_GROUP_CONTINUUM_2D || !isfinite(r->Q_hb) ||
          fabs(r->d - p->d) > 1e-9 * p->d)
        continue;
      sum += r->Q_hb;
      sum2 += r->Q_hb * r->Q_hb;
      n++;
    }
    char note[96];
    snprintf(note, sizeof note, "mean Q_hb of the runs with d = %.4g m", p->d);
    sf_sweep_fit *f = new_fit(a, SF_GROUP_CONTINUUM_2D, note);
    if (!f) return;
    double mean = sum / (double)n,
           var = n > 1 ? fmax(sum2 - (double)n * mean * mean, 0) / (double)(n - 1) : NAN;
    f->has_result = true;
    snprintf(f->law, sizeof f->law, "Q_hb");
    sf_fit_result *r = &f->result;
    snprintf(r->law_name, sizeof r->law_name, "Q_hb");
    snprintf(r->equation, sizeof r->equation,
             "Q_per_thickness = C rho_p phi_b sqrt(g) D^1.5 (mean)");
    snprintf(r->residual, sizeof r->residual, "Q_hb");
    r->nparams = 1;
    snprintf(r->names[0], sizeof r->names[0], "C");
    r->value[0] = mean;
    r->std_error[0] = sqrt(var / (double)n);
    r->n = n;
    r->rms_residual = sqrt(var * (double)(n - 1) / (double)n);
    r->r2 = NAN;
    r->converged = true;
  }
}

static void group_fits(sf_sweep_analysis *a, const char *dir, double g, sf_logger *log) {
  for (int gi = 0; gi < SF_SWEEP_NGROUPS; gi++) {
    sf_sweep_group grp = (sf_sweep_group)gi;
    if (a->count[grp] == 0) continue;
    char path[1200];
    snprintf(path, sizeof path, "%s/fit-%s.csv", dir, group_names[grp]);
    sf_error err;
    if (write_fit_input(a, grp, path, &err) != SF_OK) {
      sf_log_warn(log, "sweep analysis: %s", err.message);
      continue;
    }
    sf_table *t = NULL;
    if (sf_table_read(path, &t, &err) != SF_OK) {
      sf_log_warn(log, "sweep analysis: %s", err.message);
      continue;
    }
    sf_fit_options opt = sf_fit_default_options();
    opt.g = g;
    if (grp == SF_GROUP_PSEUDO3D) {
      fit_into(a, grp, SF_LAW_3_4, t, &opt, "all pseudo-3D runs", log);
      double cD = sf_sweep_analysis_param(a, grp, "3.4", "c_D", NULL);
      double cW = sf_sweep_analysis_param(a, grp, "3.4", "c_W", NULL);
      if (isfinite(cD) && isfinite(cW) && cD > 0) {
        double Ac = (cW / cD) * (cW / cD);
        size_t thick = 0, thin = 0;
        for (size_t k = 0; k < a->npoints; k++) {
          if (a->points[k].group != grp) continue;
          thick += a->points[k].A <= 0.5 * Ac;
          thin += a->points[k].A >= 2.0 * Ac;
        }
        char note[96];
        sf_fit_options o2 = opt;
        o2.A_max = 0.5 * Ac;
        snprintf(note, sizeof note, "thick-silo runs, A <= A_c/2 = %.3g", 0.5 * Ac);
        if (thick >= 2)
          fit_into(a, grp, SF_LAW_3_2, t, &o2, note, log);
        else
          skipped(a, grp, "3.2", note, thick);
        o2 = opt;
        o2.A_min = 2.0 * Ac;
        snprintf(note, sizeof note, "thin-silo runs, A >= 2 A_c = %.3g", 2.0 * Ac);
        if (thin >= 2)
          fit_into(a, grp, SF_LAW_3_3, t, &o2, note, log);
        else
          skipped(a, grp, "3.3", note, thin);
      }
      fit_into(a, grp, SF_LAW_3_10, t, &opt, "pseudo-3D runs", log);
    }
    if (grp == SF_GROUP_PSEUDO3D || grp == SF_GROUP_CONTINUUM_2D)
      fit_into(a, grp, SF_LAW_3_8, t, &opt,
               grp == SF_GROUP_PSEUDO3D ? "pseudo-3D runs" : "pure 2D runs", log);
    if (grp == SF_GROUP_CONTINUUM_2D) mean_Q_hb(a);
    if (grp == SF_GROUP_DISCRETE)
      fit_into(a, grp, SF_LAW_A5_A8, t, &opt, "discrete runs, one shared beta", log);
    if (grp == SF_GROUP_DISCRETE_3D) {
      /* two parameters: a third run leaves one degree of freedom for the standard errors */
      if (a->count[grp] >= 3) {
        fit_into(a, grp, SF_LAW_3_4, t, &opt, "all 3D sphere runs", log);
      } else {
        sf_sweep_fit *f = new_fit(a, grp, "");
        if (f) {
          f->failed = true;
          snprintf(f->law, sizeof f->law, "3.4");
          snprintf(f->note, sizeof f->note, "not fitted: %zu 3D sphere run%s (at least 3 needed)",
                   a->count[grp], a->count[grp] == 1 ? "" : "s");
        }
      }
    }
    sf_table_destroy(&t);
  }
}

/* A3/A4 on each run's outlet.csv. */
static void profile_fits(const sf_sweep *s, sf_sweep_analysis *a, double g, sf_logger *log) {
  for (size_t k = 0; k < a->npoints; k++) {
    sf_sweep_point *p = &a->points[k];
    p->nu_phi = p->nu_phi_err = p->nu_u = p->nu_u_err = p->profile_phi_mean = p->profile_u_mean =
        NAN;
    p->nu_phi_r2 = p->nu_u_r2 = NAN;
    char path[1200];
    snprintf(path, sizeof path, "%s/outlet.csv", s->runs[p->run].dir);
    struct stat st;
    if (stat(path, &st) != 0) continue;
    sf_table *t = NULL;
    sf_error err;
    if (sf_table_read(path, &t, &err) != SF_OK) {
      sf_log_warn(log, "sweep analysis: %s", err.message);
      continue;
    }
    p->has_profile = true;
    sf_fit_options opt = sf_fit_default_options();
    opt.g = g;
    for (int which = 0; which < 2; which++) {
      sf_fit_result res;
      memset(&res, 0, sizeof res);
      int n = 0;
      sf_status fs = sf_fit_law_table(which ? SF_LAW_A4 : SF_LAW_A3, t, &opt, &res, 1, &n, &err);
      if ((fs == SF_OK || fs == SF_ERR_NOT_CONVERGED) && n == 1) {
        double *nu = which ? &p->nu_u : &p->nu_phi, *nu_err = which ? &p->nu_u_err : &p->nu_phi_err;
        double *mean = which ? &p->profile_u_mean : &p->profile_phi_mean;
        *(which ? &p->nu_u_r2 : &p->nu_phi_r2) = res.r2;
        if (isfinite(res.r2) && res.r2 < SF_FIT_R2_WARN)
          sf_log_warn(log,
                      "sweep analysis: %s: law %s fits with R^2 = %.3f only (below %.2f): %s is "
                      "not trusted",
                      path, res.law_name, res.r2, SF_FIT_R2_WARN, which ? "nu_u" : "nu_phi");
        for (int q = 0; q < res.nparams; q++) {
          if (strncmp(res.names[q], "nu", 2) == 0) {
            *nu = res.value[q];
            *nu_err = res.std_error[q];
          } else {
            *mean = res.value[q];
          }
        }
      } else {
        sf_log_debug(log, "sweep analysis: %s: %s", path, err.message);
      }
      if (n == 1) sf_fit_result_release(&res);
    }
    sf_table_destroy(&t);
  }
}

/* ---- Figures ---- */

typedef struct figure_ctx {
  sf_sweep_analysis *a;
  sf_plotter *plotter;
  const char *dir; /* analysis/figures */
  sf_logger *log;
} figure_ctx;

void sf_sweep_add_figure(sf_sweep_analysis *a, sf_plotter *plotter, const char *figdir,
                         const sf_figure *fig, const char *name, const char *caption,
                         sf_logger *log) {
  if (a->nfigures >= SF_SWEEP_MAX_FIGURES) return;
  char path[1200];
  snprintf(path, sizeof path, "%s/%s.png", figdir, name);
  sf_error err;
  if (sf_figure_write(plotter, fig, path, &err) != SF_OK) {
    sf_log_warn(log, "sweep analysis: figure %s: %s", name, err.message);
    return;
  }
  sf_sweep_figure *f = &a->figures[a->nfigures++];
  snprintf(f->path, sizeof f->path, "%s", path);
  snprintf(f->name, sizeof f->name, "%s", name);
  snprintf(f->caption, sizeof f->caption, "%s", caption);
}

static void add_figure(figure_ctx *fc, const sf_figure *fig, const char *name,
                       const char *caption) {
  sf_sweep_add_figure(fc->a, fc->plotter, fc->dir, fig, name, caption, fc->log);
}

/* A run name for a gnuplot label: "W=0.5_D=0.625" -> "W=0.5, D=0.625" ('_' would be a
 * subscript in gnuplot's enhanced text). */
static const char *pretty(const char *name, char *buf, size_t n) {
  size_t k = 0;
  for (const char *c = name; *c && k + 3 < n; c++) {
    if (*c == '_') {
      buf[k++] = ',';
      buf[k++] = ' ';
    } else {
      buf[k++] = *c;
    }
  }
  buf[k] = '\0';
  return buf;
}

/* Series storage: up to MAX_SERIES series of up to `cap` points. */
#define MAX_SERIES 24
typedef struct series_set {
  sf_series s[MAX_SERIES];
  double *x[MAX_SERIES], *y[MAX_SERIES], *e[MAX_SERIES];
  char title[MAX_SERIES][96];
  int colour[MAX_SERIES]; /* sf_figure.series_colour */
  int point[MAX_SERIES];  /* sf_figure.series_point */
  size_t n;
  size_t cap;
} series_set;

static sf_series *series_new(series_set *ss, const char *title, sf_series_style style) {
  if (ss->n >= MAX_SERIES) return NULL;
  size_t k = ss->n;
  ss->x[k] = calloc(ss->cap, sizeof(double));
  ss->y[k] = calloc(ss->cap, sizeof(double));
  ss->e[k] = calloc(ss->cap, sizeof(double));
  if (!ss->x[k] || !ss->y[k] || !ss->e[k]) {
    free(ss->x[k]);
    free(ss->y[k]);
    free(ss->e[k]);
    return NULL;
  }
  snprintf(ss->title[k], sizeof ss->title[k], "%s", title ? title : "");
  sf_series *s = &ss->s[k];
  memset(s, 0, sizeof *s);
  s->title = title ? ss->title[k] : NULL;
  s->x = ss->x[k];
  s->y = ss->y[k];
  s->yerr = style == SF_SERIES_ERRORBARS ? ss->e[k] : NULL;
  s->style = style;
  ss->colour[k] = 0;
  ss->point[k] = 0;
  ss->n++;
  return s;
}

static void series_push(series_set *ss, sf_series *s, double x, double y, double e) {
  size_t k = (size_t)(s - ss->s);
  if (s->n >= ss->cap || !isfinite(x) || !isfinite(y)) return;
  ss->x[k][s->n] = x;
  ss->y[k][s->n] = y;
  ss->e[k][s->n] = isfinite(e) ? e : 0;
  s->n++;
}

static void series_free(series_set *ss) {
  for (size_t k = 0; k < ss->n; k++) {
    free(ss->x[k]);
    free(ss->y[k]);
    free(ss->e[k]);
  }
  ss->n = 0;
}

/* The non-empty series, compacted in place; returns their number. */
static size_t series_used(series_set *ss) {
  size_t m = 0;
  for (size_t k = 0; k < ss->n; k++)
    if (ss->s[k].n > 0) {
      ss->colour[m] = ss->colour[k];
      ss->point[m] = ss->point[k];
      ss->s[m++] = ss->s[k];
    }
  return m;
}

/* Titles and labels are gnuplot enhanced text: x_{ab} is a subscript of two letters (x_ab is x_a
 * then b). The key goes outside the plot, right of it (figure.h). */
static void draw(figure_ctx *fc, series_set *ss, const char *name, const char *title,
                 const char *xl, const char *yl, bool logx, bool logy, const char *caption) {
  size_t n = series_used(ss);
  if (n == 0) return;
  sf_figure fig = {0};
  fig.title = title;
  fig.xlabel = xl;
  fig.ylabel = yl;
  fig.logx = logx;
  fig.logy = logy;
  fig.series = ss->s;
  fig.series_colour = ss->colour;
  fig.series_point = ss->point;
  fig.nseries = n;
  add_figure(fc, &fig, name, caption);
}

static void range_of(const sf_sweep_analysis *a, sf_sweep_group g, bool use_A, double *lo,
                     double *hi) {
  *lo = INFINITY;
  *hi = -INFINITY;
  for (size_t k = 0; k < a->npoints; k++) {
    const sf_sweep_point *p = &a->points[k];
    if (p->group != g) continue;
    double x = use_A ? p->A : p->D / p->d;
    if (!isfinite(x)) continue;
    *lo = fmin(*lo, x);
    *hi = fmax(*hi, x);
  }
}

/* Adds a curve y = f(x) over [lo, hi] (geometric spacing when logx). */
typedef double (*curve_fn)(double x, const void *data);
static void series_curve(series_set *ss, const char *title, double lo, double hi, bool logx,
                         curve_fn f, const void *data) {
  if (!(lo < hi)) return;
  sf_series *s = series_new(ss, title, SF_SERIES_LINES);
  if (!s) return;
  int n = 100;
  for (int i = 0; i < n; i++) {
    double t = (double)i / (n - 1);
    double x = logx ? lo * pow(hi / lo, t) : lo + (hi - lo) * t;
    series_push(ss, s, x, f(x, data), 0);
  }
}

static double curve_fit(double x, const void *data) {
  return sf_fit_curve(data, x);
}

typedef struct law_constants {
  double c_D, c_W, c_U, gamma_1, gamma_2;
} law_constants;

static double curve_34(double A, const void *data) {
  const law_constants *k = data;
  return k->c_D * pow(A, 1.5) / sqrt(1.0 + (k->c_D / k->c_W) * (k->c_D / k->c_W) * A);
}
static double curve_32(double A, const void *data) {
  return ((const law_constants *)data)->c_D * pow(A, 1.5);
}
static double curve_33(double A, const void *data) {
  return ((const law_constants *)data)->c_W * A;
}
static double curve_38(double Dd, const void *data) {
  return ((const law_constants *)data)->c_U * sqrt(Dd);
}
static double curve_35_thick(double Dd, const void *data) {
  return ((const law_constants *)data)->c_D * sqrt(Dd);
}
static double curve_310(double A, const void *data) {
  const law_constants *k = data;
  double q = k->gamma_1 / (1.0 + k->gamma_2 * A);
  return q >= 0 && q <= 1 ? asin(sqrt(q)) * 180.0 / acos(-1.0) : NAN;
}

static const char *point_label(const sf_sweep_point *p, char *buf, size_t n) {
  if (p->group == SF_GROUP_DISCRETE)
    snprintf(buf, n, "discrete, d = %.3g mm", p->d * 1e3);
  else if (p->group == SF_GROUP_DISCRETE_3D)
    snprintf(buf, n, "3D spheres, d = %.3g mm", p->d * 1e3);
  else if (p->group == SF_GROUP_PSEUDO3D)
    snprintf(buf, n, "pseudo-3D, d = %.3g", p->d);
  else
    snprintf(buf, n, "continuum 2D, d = %.3g", p->d);
  return buf;
}

/* The series of that title, made on first use. */
static sf_series *series_titled(series_set *ss, const char *title, sf_series_style style) {
  for (size_t k = 0; k < ss->n; k++)
    if (strcmp(ss->title[k], title) == 0) return &ss->s[k];
  return series_new(ss, title, style);
}

/* Series by group and grain size (same label = same series). */
static sf_series *series_for(series_set *ss, const sf_sweep_point *p, sf_series_style style) {
  char label[96];
  return series_titled(ss, point_label(p, label, sizeof label), style);
}

static void figures_flow_laws(figure_ctx *fc) {
  sf_sweep_analysis *a = fc->a;
  size_t cap = a->npoints + 200;
  law_constants kfit = {0}, kexp;
  sf_predict_constants pc = sf_predict_constants_of(SF_SILO_RECT);
  kexp.c_D = pc.c_D;
  kexp.c_W = pc.c_W;
  kfit.c_D = sf_sweep_analysis_param(a, SF_GROUP_PSEUDO3D, "3.4", "c_D", NULL);
  kfit.c_W = sf_sweep_analysis_param(a, SF_GROUP_PSEUDO3D, "3.4", "c_W", NULL);
  kfit.gamma_1 = sf_sweep_analysis_param(a, SF_GROUP_PSEUDO3D, "3.10", "gamma_1", NULL);
  kfit.gamma_2 = sf_sweep_analysis_param(a, SF_GROUP_PSEUDO3D, "3.10", "gamma_2", NULL);
  double lo, hi;
  char title[128];
  /* Q_A versus A with the fitted laws. */
  if (a->count[SF_GROUP_PSEUDO3D]) {
    series_set ss = {.cap = cap};
    for (size_t k = 0; k < a->npoints; k++) {
      const sf_sweep_point *p = &a->points[k];
      if (p->group != SF_GROUP_PSEUDO3D) continue;
      sf_series *s = series_for(&ss, p, SF_SERIES_ERRORBARS);
      if (s)
        series_push(&ss, s, p->A, p->Q_A,
                    p->Q_err / (p->rho_p * p->phi_b * sqrt(p->g * pow(p->W, 5))));
    }
    range_of(a, SF_GROUP_PSEUDO3D, true, &lo, &hi);
    lo *= 0.8;
    hi *= 1.25;
    if (isfinite(kfit.c_D) && isfinite(kfit.c_W)) {
      snprintf(title, sizeof title, "eq. 3.4 fit: c_D = %.3f, c_W = %.3f", kfit.c_D, kfit.c_W);
      series_curve(&ss, title, lo, hi, true, curve_34, &kfit);
      series_curve(&ss, "eq. 3.2 asymptote c_D A^{3/2}", lo, hi, true, curve_32, &kfit);
      series_curve(&ss, "eq. 3.3 asymptote c_W A", lo, hi, true, curve_33, &kfit);
    }
    snprintf(title, sizeof title, "experiments (rect.): c_D = %.2f, c_W = %.2f", kexp.c_D,
             kexp.c_W);
    series_curve(&ss, title, lo, hi, true, curve_34, &kexp);
    draw(fc, &ss, "QA_vs_A", "Flow rate Q_A = Q/(rho_p phi_b sqrt(g W^5)) versus A = D/W",
         "A = D/W", "Q_A", true, true,
         "Dimensionless flow rate of the pseudo-3D runs versus the aspect ratio, with the fit of "
         "eq. 3.4, its "
         "two asymptotes (eq. 3.2, 3.3) and the experimental correlation.");
    series_free(&ss);
  }
  /* u_D/sqrt(g d) versus D/d. */
  {
    series_set ss = {.cap = cap};
    for (size_t k = 0; k < a->npoints; k++) {
      const sf_sweep_point *p = &a->points[k];
      sf_series *s = series_for(&ss, p, SF_SERIES_POINTS);
      if (s) series_push(&ss, s, p->D / p->d, p->u_D / sqrt(p->g * p->d), 0);
    }
    lo = INFINITY;
    hi = -INFINITY;
    for (size_t k = 0; k < a->npoints; k++) {
      lo = fmin(lo, a->points[k].D / a->points[k].d);
      hi = fmax(hi, a->points[k].D / a->points[k].d);
    }
    law_constants kk = isfinite(kfit.c_D) ? kfit : kexp;
    snprintf(title, sizeof title, "eq. 3.5 for A -> 0: %.3f sqrt(D/d)", kk.c_D);
    series_curve(&ss, title, lo * 0.9, hi * 1.1, false, curve_35_thick, &kk);
    /* rising data: the top left is free */
    draw(fc, &ss, "uD_vs_Dd", "Mean outlet velocity u_D = Q/(rho_p phi_b W D)", "D/d",
         "u_D / sqrt(g d)", false, false,
         "Mean outlet velocity of every run (per unit thickness in 2D) versus the orifice size "
         "in grains, with "
         "the thick-silo limit of eq. 3.5.");
    series_free(&ss);
  }
  /* theta versus A. */
  if (a->count[SF_GROUP_PSEUDO3D]) {
    series_set ss = {.cap = cap};
    for (size_t k = 0; k < a->npoints; k++) {
      const sf_sweep_point *p = &a->points[k];
      if (p->group != SF_GROUP_PSEUDO3D) continue;
      sf_series *s = series_for(&ss, p, SF_SERIES_POINTS);
      if (s) series_push(&ss, s, p->A, p->theta_deg, 0);
    }
    range_of(a, SF_GROUP_PSEUDO3D, true, &lo, &hi);
    if (isfinite(kfit.gamma_1) && isfinite(kfit.gamma_2)) {
      snprintf(title, sizeof title, "eq. 3.10 fit: gamma_1 = %.3f, gamma_2 = %.3f", kfit.gamma_1,
               kfit.gamma_2);
      series_curve(&ss, title, lo * 0.8, hi * 1.25, true, curve_310, &kfit);
    }
    draw(fc, &ss, "theta_vs_A", "Angle of the central streamline at the orifice", "A = D/W",
         "theta (degrees from the vertical)", true, false,
         "Angle from the vertical of the flow at the orifice centre versus A, with the fit of eq. "
         "3.10.");
    series_free(&ss);
  }
  /* U_0/sqrt(g d) versus D/d. */
  if (a->count[SF_GROUP_PSEUDO3D] + a->count[SF_GROUP_CONTINUUM_2D]) {
    series_set ss = {.cap = cap};
    lo = INFINITY;
    hi = -INFINITY;
    for (size_t k = 0; k < a->npoints; k++) {
      const sf_sweep_point *p = &a->points[k];
      if (p->group == SF_GROUP_DISCRETE || p->group == SF_GROUP_DISCRETE_3D) continue;
      sf_series *s = series_for(&ss, p, SF_SERIES_POINTS);
      if (s) series_push(&ss, s, p->D / p->d, p->U0 / sqrt(p->g * p->d), 0);
      lo = fmin(lo, p->D / p->d);
      hi = fmax(hi, p->D / p->d);
    }
    for (int gi = 0; gi < 2; gi++) {
      sf_sweep_group g = gi ? SF_GROUP_PSEUDO3D : SF_GROUP_CONTINUUM_2D;
      law_constants kk = kfit;
      kk.c_U = sf_sweep_analysis_param(a, g, "3.8", "c_U", NULL);
      if (!isfinite(kk.c_U)) continue;
      snprintf(title, sizeof title, "eq. 3.8 fit (%s): c_U = %.3f", gi ? "pseudo-3D" : "2D",
               kk.c_U);
      series_curve(&ss, title, lo * 0.9, hi * 1.1, false, curve_38, &kk);
    }
    draw(fc, &ss, "U0_vs_Dd", "Speed on the central streamline at the orifice", "D/d",
         "U_0 / sqrt(g d)", false, false,
         "Speed at the orifice centre of the continuum runs versus D/d, with the fit of eq. 3.8.");
    series_free(&ss);
  }
}

/* Equal to 1e-9 relative (grain sizes, D, W parsed from different texts). */
static bool same_value(double a, double b) {
  return fabs(a - b) <= 1e-9 * fmax(fabs(a), fabs(b));
}

static void figures_discrete(figure_ctx *fc) {
  sf_sweep_analysis *a = fc->a;
  size_t cap = a->npoints + 200;
  double lo, hi;
  range_of(a, SF_GROUP_DISCRETE, false, &lo, &hi);
  if (a->count[SF_GROUP_DISCRETE]) {
    /* phi_mean/phi_b, u_mean/sqrt(gD), v_mean/sqrt(gD) versus D/d, with A5-A7: one series per
     * quantity (a colour, shared with its fit) and grain size (a point type), so that one sees
     * whether both sizes fall on one curve. */
    series_set ss = {.cap = cap};
    static const char *const quantity[3] = {"phi_{mean} / phi_b", "u_{mean} / sqrt(g D)",
                                            "v_{mean} / sqrt(g D)"};
    static const int point_of_size[4] = {7, 5, 9,
                                         13}; /* filled circle, square, triangle, diamond */
    double sizes[4];
    int nsizes = 0;
    for (int q = 0; q < 3; q++)
      for (size_t k = 0; k < a->npoints; k++) {
        const sf_sweep_point *p = &a->points[k];
        if (p->group != SF_GROUP_DISCRETE) continue;
        int which = 0;
        while (which < nsizes && !same_value(sizes[which], p->d)) which++;
        if (which == nsizes && nsizes < 4) sizes[nsizes++] = p->d;
        char title[96];
        snprintf(title, sizeof title, "%s, d = %.3g mm", quantity[q], p->d * 1e3);
        sf_series *sr = series_titled(&ss, title, SF_SERIES_POINTS);
        if (!sr) continue;
        ss.colour[sr - ss.s] = q + 1;
        ss.point[sr - ss.s] = point_of_size[which < 4 ? which : 3];
        double x = p->D / p->d, sg = sqrt(p->g * p->D);
        series_push(&ss, sr, x,
                    q == 0 ? p->phi_mean / p->phi_b : (q == 1 ? p->u_mean : p->v_mean) / sg, 0);
      }
    const char *laws[] = {"A5", "A6", "A7"};
    for (int q = 0; q < 3; q++) {
      const sf_sweep_fit *f = sf_sweep_analysis_fit(a, SF_GROUP_DISCRETE, laws[q]);
      if (!f) continue;
      char title[96];
      snprintf(title, sizeof title, "eq. %s fit", laws[q]);
      size_t before = ss.n;
      series_curve(&ss, title, lo * 0.9, hi * 1.1, false, curve_fit, &f->result);
      if (ss.n > before) ss.colour[before] = q + 1;
    }
    /* the band between the packing (about 0.7) and v (below 0) is free for the key */
    draw(fc, &ss, "means_vs_Dd", "Outlet means of the discrete runs", "D/d",
         "normalised outlet mean", false, false,
         "Outlet packing fraction and velocities of the discrete runs versus D/d, with the "
         "fits of A5-A7.");
    series_free(&ss);
  }
  /* Q/sqrt(g d^3) versus D/d for the 2D runs (volume rate per thickness of the packing). */
  if (a->count[SF_GROUP_DISCRETE] + a->count[SF_GROUP_CONTINUUM_2D]) {
    series_set ss = {.cap = cap};
    double l2 = INFINITY, h2 = -INFINITY;
    for (size_t k = 0; k < a->npoints; k++) {
      const sf_sweep_point *p = &a->points[k];
      if (p->group == SF_GROUP_PSEUDO3D || p->group == SF_GROUP_DISCRETE_3D) continue;
      sf_series *s = series_for(&ss, p, SF_SERIES_ERRORBARS);
      double scale = p->rho_p * p->phi_b * sqrt(p->g * pow(p->d, 3));
      if (s) series_push(&ss, s, p->D / p->d, p->Q / scale, p->Q_err / scale);
      l2 = fmin(l2, p->D / p->d);
      h2 = fmax(h2, p->D / p->d);
    }
    const sf_sweep_fit *f = sf_sweep_analysis_fit(a, SF_GROUP_DISCRETE, "A8");
    if (f && f->result.npoints > 0) {
      /* A8 in its collapsed coordinates y = Q/(rho phi D sqrt(gD)) = C' G(x): times x^{3/2}. */
      sf_series *s = series_new(&ss, "eq. A8 fit", SF_SERIES_LINES);
      for (int i = 0; s && i < 100; i++) {
        double x = lo * 0.9 + (hi * 1.1 - lo * 0.9) * i / 99.0;
        series_push(&ss, s, x, sf_fit_curve(&f->result, x) * pow(x, 1.5), 0);
      }
    }
    /* log-log: the runs span D/d = 6 to 68 and two solvers; Hagen-Beverloo is a slope of 3/2 */
    draw(fc, &ss, "Q_vs_Dd", "Flow rate of the 2D runs", "D/d",
         "Q_{2D} / (rho_p phi_b sqrt(g d^3))", true, true,
         "Volume flow rate per unit thickness of the 2D runs versus D/d, log-log (Hagen-Beverloo, "
         "Q ~ D^{3/2}, is a "
         "slope of 3/2; A8 fit on the discrete runs).");
    series_free(&ss);
  }
}

/* ---- Which runs the per-run figures show (docs/matrix.md's figure cases)
 * ----------------------------
 *
 * The per-run figures (profiles, fields, stagnant limits) are drawn for the continuum runs
 * (pseudo-3D if any, else pure 2D) and, in their own figures, for the discrete runs, so that a
 * combined sweep shows both solvers on the same outputs. Among the continuum runs of the finest
 * grain size d_ref: speed fields and free surfaces at the D closest to 56.25 d_ref for each W
 * (pure 2D: each D); stagnant limits and outlet profiles at the W closest to 17.4 d_ref and
 * 13.5 d_ref for each D. The discrete runs (all grain sizes) by D/d. At most `max` runs, spread
 * over the list. */

typedef struct selection {
  size_t idx[SF_SWEEP_MAX_FIGURES];
  size_t n;
  char what[128]; /* for captions: "at D = 0.625" */
} selection;

/* The groups that get per-run figures, in order: the continuum group (pseudo-3D if the sweep
 * has any, else pure 2D), then the discrete one; those with runs. Returns their number. */
static int figure_groups(const sf_sweep_analysis *a, sf_sweep_group g[2]) {
  int n = 0;
  if (a->count[SF_GROUP_PSEUDO3D])
    g[n++] = SF_GROUP_PSEUDO3D;
  else if (a->count[SF_GROUP_CONTINUUM_2D])
    g[n++] = SF_GROUP_CONTINUUM_2D;
  if (a->count[SF_GROUP_DISCRETE]) g[n++] = SF_GROUP_DISCRETE;
  return n;
}

/* A per-run figure's file name: BASE, or BASE_discrete for the discrete runs' figure of a
 * sweep that draws the continuum runs' under BASE. */
static const char *group_figure_name(const char *base, sf_sweep_group g, int ngroups, char *buf,
                                     size_t n) {
  if (g == SF_GROUP_DISCRETE && ngroups > 1)
    snprintf(buf, n, "%s_discrete", base);
  else
    snprintf(buf, n, "%s", base);
  return buf;
}

static void select_runs(const sf_sweep_analysis *a, sf_sweep_group g, bool fix_D, double D_over_d,
                        double W_over_d, size_t max, selection *sel) {
  sel->n = 0;
  sel->what[0] = '\0';
  if (a->count[g] == 0) return;
  double dref = INFINITY;
  for (size_t k = 0; k < a->npoints; k++)
    if (a->points[k].group == g) dref = fmin(dref, a->points[k].d);
  /* The fixed value: D (fields, surfaces) or W (stagnant limits, profiles); none in 2D for W. */
  bool fix = g == SF_GROUP_PSEUDO3D; /* pure 2D and discrete runs only vary D */
  double target = fix_D ? D_over_d * dref : W_over_d * dref, best = NAN;
  if (fix)
    for (size_t k = 0; k < a->npoints; k++) {
      const sf_sweep_point *p = &a->points[k];
      double v = fix_D ? p->D : p->W;
      if (p->group == g && same_value(p->d, dref) &&
          (isnan(best) || fabs(v - target) < fabs(best - target)))
        best = v;
    }
  size_t all[4096], n = 0;
  for (size_t k = 0; k < a->npoints && n < 4096; k++) {
    const sf_sweep_point *p = &a->points[k];
    if (p->group != g || (g != SF_GROUP_DISCRETE && !same_value(p->d, dref))) continue;
    if (fix && !same_value(fix_D ? p->D : p->W, best)) continue;
    all[n++] = k;
  }
  /* Sorted by the varying quantity (W when D is fixed, else D). */
  for (size_t i = 1; i < n; i++)
    for (size_t j = i; j > 0; j--) {
      const sf_sweep_point *p = &a->points[all[j - 1]], *q = &a->points[all[j]];
      double vp = fix && fix_D ? p->W : p->D / p->d, vq = fix && fix_D ? q->W : q->D / q->d;
      if (vp <= vq) break;
      size_t tmp = all[j - 1];
      all[j - 1] = all[j];
      all[j] = tmp;
    }
  if (max > SF_SWEEP_MAX_FIGURES) max = SF_SWEEP_MAX_FIGURES;
  for (size_t q = 0; q < max && q < n; q++)
    sel->idx[sel->n++] = all[n <= max ? q : q * (n - 1) / (max - 1)];
  if (fix)
    snprintf(sel->what, sizeof sel->what, "%s = %.4g m and d = %.4g m", fix_D ? "D" : "W", best,
             dref);
  else if (g != SF_GROUP_DISCRETE)
    snprintf(sel->what, sizeof sel->what, "d = %.4g m", dref);
  else
    snprintf(sel->what, sizeof sel->what, "the discrete runs");
}

static bool selected(const selection *sel, size_t k) {
  for (size_t q = 0; q < sel->n; q++)
    if (sel->idx[q] == k) return true;
  return false;
}

/* Runs with profiles: up to 8 of group g, spread over the list. */
static void figures_profiles_of(figure_ctx *fc, sf_sweep_group g, int ngroups) {
  sf_sweep_analysis *a = fc->a;
  selection sel;
  select_runs(a, g, false, 0, 13.5, 8, &sel);
  size_t pick[SF_SWEEP_MAX_FIGURES], np = 0;
  for (size_t q = 0; q < sel.n; q++)
    if (a->points[sel.idx[q]].has_profile) pick[np++] = sel.idx[q];
  if (np == 0) return;
  char caption[2][256];
  snprintf(
      caption[0], sizeof caption[0],
      "Packing fraction on the orifice normalised by its mean versus y/R, with the A3 fits (%s).",
      sel.what);
  snprintf(caption[1], sizeof caption[1],
           "Horizontal velocity on the orifice normalised by its mean versus y/R, with the A4 fits "
           "(%s).",
           sel.what);
  for (int which = 0; which < 2; which++) {
    series_set ss = {.cap = 400};
    for (size_t q = 0; q < np; q++) {
      sf_sweep_point *p = &a->points[pick[q]];
      double mean = which ? p->profile_u_mean : p->profile_phi_mean;
      double nu = which ? p->nu_u : p->nu_phi;
      char path[1200];
      snprintf(path, sizeof path, "%s/outlet.csv", fc->a->run_dirs[p->run]);
      sf_table *t = NULL;
      sf_error err;
      if (!isfinite(mean) || mean == 0 || sf_table_read(path, &t, &err) != SF_OK) continue;
      const double *s = sf_table_column(t, "y_over_R"),
                   *v = sf_table_column(t, which ? "u" : "phi");
      /* One key entry per run (its name without the part, and its nu), its points and its fit
       * in one colour. */
      char title[128], pn[96];
      const char *name = a->run_names[p->run], *slash = strrchr(name, '/');
      pretty(slash ? slash + 1 : name, pn, sizeof pn);
      if (isfinite(nu))
        snprintf(title, sizeof title, "%.80s: nu = %.2g", pn, nu);
      else
        snprintf(title, sizeof title, "%.80s", pn);
      const int colour = (int)(q % 8) + 1;
      sf_series *data = s && v ? series_new(&ss, title, SF_SERIES_POINTS) : NULL;
      if (data) ss.colour[data - ss.s] = colour;
      for (size_t r = 0; data && r < t->nrows; r++) series_push(&ss, data, s[r], v[r] / mean, 0);
      sf_table_destroy(&t);
      if (!isfinite(nu)) continue;
      sf_series *c = series_new(&ss, NULL, SF_SERIES_LINES);
      if (c) ss.colour[c - ss.s] = colour;
      double gam = sf_fit_profile_gamma(nu);
      for (int i = 0; c && i < 101; i++) {
        double y = -1.0 + 2.0 * i / 100.0;
        series_push(&ss, c, y, gam * pow(fmax(1.0 - y * y, 0.0), nu), 0);
      }
    }
    char name[64], ftitle[128];
    group_figure_name(which ? "outlet_u" : "outlet_phi", g, ngroups, name, sizeof name);
    snprintf(ftitle, sizeof ftitle, "%s%s",
             which ? "Outlet velocity profiles u(y)/u_{mean} (A4)"
                   : "Outlet packing profiles phi(y)/phi_{mean} (A3)",
             g == SF_GROUP_DISCRETE ? ", discrete runs" : "");
    /* the key in the empty space under the arch of the profiles (top right hid half of them) */
    draw(fc, &ss, name, ftitle, "y / R", which ? "u / u_{mean}" : "phi / phi_{mean}", false, false,
         caption[which]);
    series_free(&ss);
  }
}

/* The A3/A4 exponents of every run with a fitted profile versus D/d, one series per quantity,
 * group and grain size: the shapes of the two solvers' outlet profiles on one axis. */
static void figures_exponents(figure_ctx *fc) {
  sf_sweep_analysis *a = fc->a;
  series_set ss = {.cap = a->npoints + 1};
  for (int which = 0; which < 2; which++)
    for (size_t k = 0; k < a->npoints; k++) {
      const sf_sweep_point *p = &a->points[k];
      double nu = which ? p->nu_u : p->nu_phi, e = which ? p->nu_u_err : p->nu_phi_err;
      if (!p->has_profile || !isfinite(nu)) continue;
      char label[96], title[128];
      snprintf(title, sizeof title, "%s, %s", which ? "nu_u" : "nu_{phi}",
               point_label(p, label, sizeof label));
      sf_series *sr = series_titled(&ss, title, SF_SERIES_ERRORBARS);
      if (sr) series_push(&ss, sr, p->D / p->d, nu, e);
    }
  draw(fc, &ss, "nu_vs_Dd", "Outlet profile exponents (A3, A4)", "D/d", "nu", false, false,
       "Exponents nu_phi (A3) and nu_u (A4) of the outlet profiles [1 - (y/R)^2]^nu of every run "
       "with a fitted "
       "profile versus D/d, with their standard errors (a flat profile, nu = 0 exactly, is not "
       "fitted).");
  series_free(&ss);
}

/* path = dir/name; whether that file exists. */
static bool run_file(const char *dir, const char *name, char *path, size_t size) {
  snprintf(path, size, "%s/%s", dir, name);
  struct stat st;
  return stat(path, &st) == 0;
}

/* The last snapshot of a run's fields.pvd, read as a velocity field (u, v or velocity). */
static sf_vtk_dataset *last_fields(const char *dir, sf_logger *log) {
  char path[1200];
  if (!run_file(dir, "fields.pvd", path, sizeof path)) return NULL;
  sf_pvd *pvd = NULL;
  sf_error err;
  if (sf_pvd_open(&pvd, path, true, &err) != SF_OK) return NULL;
  sf_vtk_dataset *ds = NULL;
  size_t n = sf_pvd_count(pvd);
  if (n > 0) {
    char file[1400];
    snprintf(file, sizeof file, "%s/%s", dir, sf_pvd_file(pvd, n - 1));
    if (sf_vtk_read(file, &ds, &err) != SF_OK) {
      sf_log_warn(log, "sweep analysis: %s", err.message);
      ds = NULL;
    }
  }
  sf_pvd_destroy(&pvd);
  return ds;
}

/* The run's time-averaged fields over its steady window (continuum fields/mean.vti, discrete
 * fields/fields_steady.vti); else its last field snapshot (*mean = false). */
static sf_vtk_dataset *run_fields(const char *dir, sf_logger *log, bool *mean) {
  static const char *const names[] = {"fields/mean.vti", "fields/fields_steady.vti"};
  *mean = true;
  for (size_t k = 0; k < sizeof names / sizeof names[0]; k++) {
    char path[1200];
    if (!run_file(dir, names[k], path, sizeof path)) continue;
    sf_vtk_dataset *ds = NULL;
    sf_error err;
    if (sf_vtk_read(path, &ds, &err) == SF_OK) return ds;
    sf_log_warn(log, "sweep analysis: %s", err.message);
  }
  *mean = false;
  return last_fields(dir, log);
}

/* The run's stagnant.csv (x, h_stagnant), written by the run with its own threshold; NULL if
 * absent. */
static sf_table *run_stagnant(const char *dir) {
  char path[1200];
  if (!run_file(dir, "stagnant.csv", path, sizeof path)) return NULL;
  sf_table *t = NULL;
  sf_error err;
  if (sf_table_read(path, &t, &err) != SF_OK) return NULL;
  if (!sf_table_column(t, "x") || !sf_table_column(t, "h_stagnant")) sf_table_destroy(&t);
  return t;
}

/* Velocity components of a dataset into u, v (nx*ny each, malloc'ed). */
static bool velocity_of(const sf_vtk_dataset *ds, int *nx, int *ny, double **u, double **v) {
  if (ds->kind != SF_VTK_IMAGE_DATA) return false;
  *nx = ds->extent[1] - ds->extent[0];
  *ny = ds->extent[3] - ds->extent[2];
  if (*nx <= 0 || *ny <= 0) return false;
  size_t n = (size_t)*nx * (size_t)*ny;
  const sf_vtk_array *vel = sf_vtk_dataset_array(ds, "velocity");
  const sf_vtk_array *au = sf_vtk_dataset_array(ds, "u"), *av = sf_vtk_dataset_array(ds, "v");
  *u = malloc(n * sizeof **u);
  *v = malloc(n * sizeof **v);
  if (!*u || !*v) goto fail;
  if (vel && vel->ntuples == n && vel->components >= 2) {
    for (size_t k = 0; k < n; k++) {
      (*u)[k] = vel->values[k * (size_t)vel->components];
      (*v)[k] = vel->values[k * (size_t)vel->components + 1];
    }
    return true;
  }
  if (au && av && au->ntuples == n && av->ntuples == n && au->components == 1 &&
      av->components == 1) {
    memcpy(*u, au->values, n * sizeof **u);
    memcpy(*v, av->values, n * sizeof **v);
    return true;
  }
fail:
  free(*u);
  free(*v);
  *u = *v = NULL;
  return false;
}

/* Speed fields with streamlines (one PNG per W, shown side by side in the report) and the
 * stagnant-zone limits for several D. Fields: the run's mean over its steady window where it
 * wrote one (else its last snapshot, said in the caption), the velocity masked outside the
 * grains (fraction f below 1/2, discrete phi below phi_b / 2, as the runs do). Stagnant
 * limits: the run's own stagnant.csv (threshold 1 % of its mean outlet speed); a run without
 * one gets the floor layer of its field below 1 % of speed_center. */
static void figures_fields_of(figure_ctx *fc, sf_sweep_group g, int ngroups) {
  sf_sweep_analysis *a = fc->a;
  selection fields, stagnant;
  select_runs(a, g, true, 56.25, 0, 8, &fields);
  select_runs(a, g, false, 0, 17.4, 12, &stagnant);
  series_set stag = {.cap = 4096};
  for (size_t k = 0; k < a->npoints; k++) {
    const sf_sweep_point *p = &a->points[k];
    bool want_field = selected(&fields, k), want_stagnant = selected(&stagnant, k);
    if (!want_field && !want_stagnant) continue;
    const char *dir = a->run_dirs[p->run];
    char title[96];
    if (isfinite(p->W))
      snprintf(title, sizeof title, "D = %.4g, W = %.4g", p->D, p->W);
    else
      snprintf(title, sizeof title, "D = %.4g", p->D);
    sf_table *st = want_stagnant ? run_stagnant(dir) : NULL;
    if (st) {
      const double *x = sf_table_column(st, "x"), *h = sf_table_column(st, "h_stagnant");
      sf_series *s = series_new(&stag, title, SF_SERIES_LINES);
      for (size_t i = 0; s && i < st->nrows; i++) series_push(&stag, s, x[i], h[i], 0);
      sf_table_destroy(&st);
      want_stagnant = false;
    }
    if (!want_field && !want_stagnant) continue;
    bool mean = false;
    sf_vtk_dataset *ds = run_fields(dir, fc->log, &mean);
    if (!ds) continue;
    int nx, ny;
    double *u = NULL, *v = NULL;
    if (!velocity_of(ds, &nx, &ny, &u, &v)) {
      sf_vtk_dataset_destroy(&ds);
      continue;
    }
    sf_vfield2 field = {nx, ny, ds->origin[0], ds->origin[1], ds->spacing[0], ds->spacing[1], u, v};
    size_t n = (size_t)nx * (size_t)ny;
    double *speed = malloc(n * sizeof *speed);
    double *height = malloc((size_t)nx * sizeof *height);
    if (speed && height) {
      const sf_vtk_array *f = sf_vtk_dataset_array(ds, "f");
      const bool discrete = p->group == SF_GROUP_DISCRETE && isfinite(p->phi_b);
      double fmin = sf_flow_field_fraction_min(discrete, p->phi_b);
      bool masked = f && f->ntuples == n && f->components == 1;
      for (size_t q = 0; masked && q < n; q++)
        if (!(f->values[q] >= fmin)) u[q] = v[q] = 0.0;
      sf_vfield2_speed(&field, speed);
      double ref = isfinite(p->U0) && p->U0 > 0 ? p->U0 : 0;
      if (ref == 0)
        for (size_t q = 0; q < n; q++) ref = fmax(ref, speed[q]);
      if (want_stagnant) {
        sf_stagnant_height(speed, nx, ny, field.y0, field.dy, 0.01 * ref, height);
        sf_series *s = series_new(&stag, title, SF_SERIES_LINES);
        for (int i = 0; s && i < nx; i++)
          series_push(&stag, s, field.x0 + (i + 0.5) * field.dx, height[i], 0);
      }
      /* Speed map with streamlines traced back from the orifice (the right wall). */
      if (want_field) {
        for (size_t q = 0; masked && q < n; q++)
          if (!(f->values[q] >= fmin)) speed[q] = NAN; /* not grains: not drawn */
        series_set ss = {.cap = 4000};
        double xr = field.x0 + nx * field.dx - 0.5 * field.dx;
        double D = p->D, y0 = a->run_y0[p->run];
        sf_polyline lines[9];
        for (int q = 0; q < 9; q++) sf_polyline_init(&lines[q]);
        sf_streamline_options so = sf_streamline_default_options(&field);
        so.backward = true;
        so.min_speed = 0.01 * ref;
        so.max_steps = 3990;
        sf_error err;
        if (isfinite(y0) &&
            sf_streamlines_from_line(&field, xr, y0, xr, y0 + D, 9, &so, lines, &err) == SF_OK) {
          for (int q = 0; q < 9; q++) {
            sf_series *sl = series_new(&ss, q == 0 ? "streamlines" : NULL, SF_SERIES_LINES);
            for (size_t m = 0; sl && m < lines[q].n; m++)
              series_push(&ss, sl, lines[q].x[m], lines[q].y[m], 0);
          }
        }
        for (int q = 0; q < 9; q++) sf_polyline_free(&lines[q]);
        sf_heatmap hm = {speed,         nx,   ny, field.x0, field.y0, field.dx, field.dy,
                         "speed (m/s)", false};
        char name[64], ftitle[256], caption[320], pn[160], part[96] = "";
        const double Lf = nx * field.dx, Hf = ny * field.dy,
                     shown_h = sf_flow_field_view_height(Lf, Hf);
        if (shown_h < Hf) snprintf(part, sizeof part, ", the bottom %.3g m of %.3g m", shown_h, Hf);
        snprintf(name, sizeof name, "field_%zu", p->run);
        snprintf(ftitle, sizeof ftitle, "Speed and streamlines: %s",
                 pretty(a->run_names[p->run], pn, sizeof pn));
        snprintf(caption, sizeof caption,
                 "Speed (%s%s) with streamlines traced back from the orifice: %s.",
                 mean ? "mean over the steady window" : "last snapshot: the run has no steady mean",
                 part, a->run_names[p->run]);
        const sf_figure fig = {.title = ftitle,
                               .xlabel = "x (m)",
                               .ylabel = "y (m)",
                               .equal_axes = true,
                               .xmin = field.x0,
                               .xmax = field.x0 + Lf,
                               .ymin = field.y0,
                               .ymax = field.y0 + shown_h,
                               .heatmap = &hm,
                               .series = ss.s,
                               .nseries = series_used(&ss)};
        add_figure(fc, &fig, name, caption);
        series_free(&ss);
      }
    }
    free(speed);
    free(height);
    free(u);
    free(v);
    sf_vtk_dataset_destroy(&ds);
  }
  char caption[256], name[64];
  snprintf(caption, sizeof caption,
           "Height of the stagnant layer (speed below 1 %% of the outlet speed) across the silo, "
           "one curve per D (%s).",
           stagnant.what);
  draw(fc, &stag, group_figure_name("stagnant_limits", g, ngroups, name, sizeof name),
       g == SF_GROUP_DISCRETE ? "Top of the stagnant zone resting on the floor, discrete runs"
                              : "Top of the stagnant zone resting on the floor",
       "x (m)", "height (m)", false, false, caption);
  series_free(&stag);
}

/* Draws one family of per-run figures (profiles, fields) for each group of figure_groups. */
typedef void (*group_figures_fn)(figure_ctx *fc, sf_sweep_group g, int ngroups);
static void for_each_figure_group(figure_ctx *fc, group_figures_fn draw_group) {
  sf_sweep_group g[2];
  int n = figure_groups(fc->a, g);
  for (int k = 0; k < n; k++) draw_group(fc, g[k], n);
}

/* Free-surface profiles: the last profile of each run's surface.csv. */
static void figures_surfaces(figure_ctx *fc) {
  sf_sweep_analysis *a = fc->a;
  series_set ss = {.cap = 4096};
  selection sel;
  sf_sweep_group g[2];
  /* both models write surface.csv (t, x, h): the discrete h is the top of the contacting disks */
  if (figure_groups(a, g) == 0) return;
  select_runs(a, g[0], true, 56.25, 0, 8, &sel);
  for (size_t q = 0; q < sel.n; q++) {
    const sf_sweep_point *p = &a->points[sel.idx[q]];
    char path[1200];
    snprintf(path, sizeof path, "%s/surface.csv", a->run_dirs[p->run]);
    struct stat st;
    sf_table *t = NULL;
    sf_error err;
    if (stat(path, &st) != 0 || sf_table_read(path, &t, &err) != SF_OK) continue;
    const double *tt = sf_table_column(t, "t"), *x = sf_table_column(t, "x"),
                 *h = sf_table_column(t, "h");
    if (tt && x && h && t->nrows > 0) {
      /* The profile in the middle of the run (the column still tall, the surface tilted). */
      double tmid = tt[t->nrows - 1] * 0.5, best = INFINITY;
      for (size_t r = 0; r < t->nrows; r++)
        if (fabs(tt[r] - tmid) < fabs(best - tmid)) best = tt[r];
      char title[256], pn[160];
      snprintf(title, sizeof title, "%s, t = %.3g s", pretty(a->run_names[p->run], pn, sizeof pn),
               best);
      sf_series *s = series_new(&ss, title, SF_SERIES_LINES);
      for (size_t r = 0; s && r < t->nrows; r++)
        if (tt[r] == best) series_push(&ss, s, x[r], h[r], 0);
    }
    sf_table_destroy(&t);
  }
  char caption[256];
  snprintf(caption, sizeof caption,
           "Free-surface height across the silo at mid-run, one curve per run (%s); it tilts "
           "towards the orifice "
           "in thin silos.",
           sel.what);
  draw(fc, &ss, "surfaces", "Free-surface profiles", "x (m)", "h (m)", false, false, caption);
  series_free(&ss);
}

/* ---- Entry points ---- */

/* Removes the figures of an earlier analysis (NAME.png, .gp, .dat) from our own folder, so that
 * the folder holds exactly the figures of the report. */
static void clear_figures(const char *dir) {
  DIR *d = opendir(dir);
  if (!d) return;
  struct dirent *e;
  while ((e = readdir(d)) != NULL) {
    size_t n = strlen(e->d_name);
    if (n < 4) continue;
    const char *ext = e->d_name + n - 4;
    if (strcmp(ext, ".png") != 0 && strcmp(ext, ".dat") != 0 && strcmp(ext, ".gp") != 0 &&
        strcmp(ext + 1, ".gp") != 0)
      continue;
    char path[1500];
    snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
    unlink(path);
  }
  closedir(d);
}

sf_status sf_sweep_analyse(const sf_sweep *s, const sf_sweep_results *r, sf_logger *log,
                           sf_sweep_analysis **out, sf_error *err) {
  *out = NULL;
  sf_sweep_analysis *a = calloc(1, sizeof *a);
  if (!a) return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  a->points = calloc(r->nruns ? r->nruns : 1, sizeof *a->points);
  a->run_dirs = calloc(r->nruns ? r->nruns : 1, sizeof *a->run_dirs);
  a->run_names = calloc(r->nruns ? r->nruns : 1, sizeof *a->run_names);
  a->run_y0 = calloc(r->nruns ? r->nruns : 1, sizeof *a->run_y0);
  if (!a->points || !a->run_dirs || !a->run_names || !a->run_y0) {
    sf_sweep_analysis_destroy(&a);
    return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  }
  for (size_t i = 0; i < r->nruns; i++) {
    a->run_dirs[i] = s->runs[i].dir;
    a->run_names[i] = s->runs[i].name;
    a->run_y0[i] = num(r, i, "y0");
  }
  snprintf(a->dir, sizeof a->dir, "%s/analysis", s->output);
  char figdir[1200];
  snprintf(figdir, sizeof figdir, "%s/figures", a->dir);
  sf_status made = sf_mkdir_p(figdir, err);
  if (made != SF_OK) {
    sf_status st = made;
    sf_sweep_analysis_destroy(&a);
    return st;
  }
  clear_figures(figdir);
  extract(s, r, a);
  double g = a->npoints ? a->points[0].g : 9.81;
  group_fits(a, a->dir, g, log);
  profile_fits(s, a, g, log);
  sf_plotter *plotter = sf_plotter_create(log);
  if (plotter) {
    figure_ctx fc = {a, plotter, figdir, log};
    figures_flow_laws(&fc);
    figures_discrete(&fc);
    for_each_figure_group(&fc, figures_profiles_of);
    figures_exponents(&fc);
    for_each_figure_group(&fc, figures_fields_of);
    figures_surfaces(&fc);
    sf_sweep_thin_figures(a, plotter, figdir, log);
    sf_plotter_destroy(&plotter);
  }
  sf_status st = sf_sweep_write_analysis_files(s, r, a, err);
  if (st != SF_OK) {
    sf_sweep_analysis_destroy(&a);
    return st;
  }
  *out = a;
  return SF_OK;
}

void sf_sweep_analysis_destroy(sf_sweep_analysis **ap) {
  if (!ap || !*ap) return;
  sf_sweep_analysis *a = *ap;
  for (size_t k = 0; k < a->nfits; k++)
    if (a->fits[k].has_result) sf_fit_result_release(&a->fits[k].result);
  free(a->points);
  free(a->run_dirs);
  free(a->run_names);
  free(a->run_y0);
  free(a);
  *ap = NULL;
}
