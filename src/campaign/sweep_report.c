/* sweep_report.c — the written outputs of a sweep's analysis: analysis/fits.json,
 * analysis/comparison.csv, report.md and report.html.
 *
 * The two reports have the same content, produced by one writer that emits Markdown
 * and HTML side by side: the fitted constants with their standard errors, the profile
 * exponents, the comparison with the predictor, the figures, the run table and the
 * provenance. report.html is self-contained: each PNG is embedded as a base64 data URI
 * (RFC 4648 alphabet, '=' padding). */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/utsname.h>
#include <time.h>
#include <unistd.h>

#include "campaign/sweep.h"
#include "io/io_util.h"
#include "io/summary.h"
#include "siloflow/init.h"

/* ---- fits.json and comparison.csv ---------------------------------------------------------- */

static cJSON *fit_json(const sf_sweep_fit *f) {
  cJSON *o = cJSON_CreateObject();
  if (!o) return NULL;
  cJSON_AddStringToObject(o, "group", sf_sweep_group_name(f->group));
  cJSON_AddStringToObject(o, "law", f->law);
  cJSON_AddStringToObject(o, "note", f->note);
  if (!f->has_result) {
    cJSON_AddBoolToObject(o, "fitted", false);
    return o;
  }
  const sf_fit_result *r = &f->result;
  cJSON_AddBoolToObject(o, "fitted", true);
  cJSON_AddStringToObject(o, "equation", r->equation);
  cJSON_AddStringToObject(o, "residual", r->residual);
  cJSON *params = cJSON_AddObjectToObject(o, "parameters");
  cJSON *errs = cJSON_AddObjectToObject(o, "standard_errors");
  for (int k = 0; k < r->nparams; k++) {
    sf_json_set_number(params, r->names[k], r->value[k]);
    sf_json_set_number(errs, r->names[k], r->std_error[k]);
  }
  cJSON_AddNumberToObject(o, "n", (double)r->n);
  sf_json_set_number(o, "rms_residual", r->rms_residual);
  sf_json_set_number(o, "r2", r->r2);
  cJSON_AddBoolToObject(o, "r2_below_threshold", isfinite(r->r2) && r->r2 < SF_FIT_R2_WARN);
  cJSON_AddBoolToObject(o, "converged", r->converged);
  return o;
}

sf_status sf_sweep_write_analysis_files(const sf_sweep *s, const sf_sweep_results *r,
                                        const sf_sweep_analysis *a, sf_error *err) {
  cJSON *arr = cJSON_CreateArray();
  if (!arr) return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  for (size_t k = 0; k < a->nfits; k++) {
    cJSON *o = fit_json(&a->fits[k]);
    if (o) cJSON_AddItemToArray(arr, o);
  }
  char path[1300];
  snprintf(path, sizeof path, "%s/fits.json", a->dir);
  sf_status st = sf_json_write_file(arr, path, err);
  cJSON_Delete(arr);
  if (st != SF_OK) return st;
  snprintf(path, sizeof path, "%s/comparison.csv", a->dir);
  FILE *f = fopen(path, "w");
  if (!f) return sf_error_set(err, SF_ERR_IO, "%s: cannot write: %s", path, strerror(errno));
  fputs(
      "# simulation and predictor on common dimensionless axes (docs/sweep.md)\n"
      "run,group,D_over_d,A,Q_hb,Q_hb_predicted,Q_hb_ratio,Q_A,u_D_over_sqrt_gd,nu_phi,nu_u,nu_phi_"
      "r2,nu_u_r2\n",
      f);
  for (size_t k = 0; k < a->npoints; k++) {
    const sf_sweep_point *p = &a->points[k];
    double v[] = {p->D / p->d,
                  p->A,
                  p->Q_hb,
                  p->Q_hb_predicted,
                  p->Q_hb / p->Q_hb_predicted,
                  p->Q_A,
                  p->u_D / sqrt(p->g * p->d),
                  p->nu_phi,
                  p->nu_u,
                  p->nu_phi_r2,
                  p->nu_u_r2};
    fprintf(f, "%s,%s", s->runs[p->run].name, sf_sweep_group_name(p->group));
    for (size_t c = 0; c < sizeof v / sizeof v[0]; c++) {
      if (isfinite(v[c]))
        fprintf(f, ",%.10g", v[c]);
      else
        fputs(",", f);
    }
    fputc('\n', f);
  }
  (void)r;
  if (fclose(f) != 0) return sf_error_set(err, SF_ERR_IO, "%s: write error", path);
  return sf_sweep_write_thin_csv(a, err);
}

/* ---- A writer of Markdown and HTML at once (HTML escaped by sf_io_xml_escape) ---- */

typedef struct doc {
  FILE *md, *html;
} doc;

/* Markdown table cells: a '|' would end the cell. */
static void md_cell(FILE *f, const char *text) {
  for (const char *c = text; *c; c++) {
    if (*c == '|')
      fputs("\\|", f);
    else if (*c == '\n')
      fputc(' ', f);
    else
      fputc(*c, f);
  }
}

static void doc_heading(doc *d, int level, const char *text) {
  fprintf(d->md, "\n%.*s %s\n\n", level, "######", text);
  fprintf(d->html, "<h%d>", level);
  sf_io_xml_escape(d->html, text);
  fprintf(d->html, "</h%d>\n", level);
}

static void doc_para(doc *d, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void doc_para(doc *d, const char *fmt, ...) {
  char text[4096];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(text, sizeof text, fmt, ap);
  va_end(ap);
  fprintf(d->md, "%s\n\n", text);
  fputs("<p>", d->html);
  sf_io_xml_escape(d->html, text);
  fputs("</p>\n", d->html);
}

static void doc_code(doc *d, const char *title, const char *text) {
  fprintf(d->md, "%s:\n\n```ini\n%s%s```\n\n", title, text,
          text[0] && text[strlen(text) - 1] == '\n' ? "" : "\n");
  fputs("<details><summary>", d->html);
  sf_io_xml_escape(d->html, title);
  fputs("</summary><pre>", d->html);
  sf_io_xml_escape(d->html, text);
  fputs("</pre></details>\n", d->html);
}

static void doc_table_begin(doc *d, const char *const *head, int n) {
  fputs("|", d->md);
  for (int k = 0; k < n; k++) {
    fputc(' ', d->md);
    md_cell(d->md, head[k]);
    fputs(" |", d->md);
  }
  fputs("\n|", d->md);
  for (int k = 0; k < n; k++) fputs("---|", d->md);
  fputc('\n', d->md);
  fputs("<table>\n<tr>", d->html);
  for (int k = 0; k < n; k++) {
    fputs("<th>", d->html);
    sf_io_xml_escape(d->html, head[k]);
    fputs("</th>", d->html);
  }
  fputs("</tr>\n", d->html);
}

static void doc_table_row(doc *d, char cells[][256], int n) {
  fputs("|", d->md);
  fputs("<tr>", d->html);
  for (int k = 0; k < n; k++) {
    fputc(' ', d->md);
    md_cell(d->md, cells[k]);
    fputs(" |", d->md);
    fputs("<td>", d->html);
    sf_io_xml_escape(d->html, cells[k]);
    fputs("</td>", d->html);
  }
  fputc('\n', d->md);
  fputs("</tr>\n", d->html);
}

static void doc_table_end(doc *d) {
  fputc('\n', d->md);
  fputs("</table>\n", d->html);
}

static void base64_file(FILE *out, const char *path) {
  static const char alphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  FILE *f = fopen(path, "rb");
  if (!f) return;
  unsigned char in[3];
  size_t n;
  while ((n = fread(in, 1, 3, f)) > 0) {
    unsigned v = (unsigned)in[0] << 16 | (n > 1 ? (unsigned)in[1] << 8 : 0) | (n > 2 ? in[2] : 0);
    fputc(alphabet[(v >> 18) & 63], out);
    fputc(alphabet[(v >> 12) & 63], out);
    fputc(n > 1 ? alphabet[(v >> 6) & 63] : '=', out);
    fputc(n > 2 ? alphabet[v & 63] : '=', out);
    if (n < 3) break;
  }
  fclose(f);
}

/* The narrowest a figure shown side by side (the field maps) is drawn in the HTML report, in
 * CSS pixels: a field map's tick labels and colour bar stay readable (docs/outputs.md, "Figure
 * conventions"); three fit in a row of the report's 1100 px. */
#define SF_REPORT_THUMB_PX "360"

/* A figure: linked in Markdown (relative to the report), embedded in HTML. */
static void doc_figure(doc *d, const sf_sweep_figure *fig, const char *root, bool inline_block) {
  const char *rel = fig->path;
  size_t n = strlen(root);
  if (strncmp(rel, root, n) == 0 && rel[n] == '/') rel += n + 1;
  fprintf(d->md, "![%s](%s)\n\n*%s*\n\n", fig->name, rel, fig->caption);
  fprintf(d->html, "<figure%s><img alt=\"", inline_block ? " class=\"side\"" : "");
  sf_io_xml_escape(d->html, fig->name);
  fputs("\" src=\"data:image/png;base64,", d->html);
  base64_file(d->html, fig->path);
  fputs("\"><figcaption>", d->html);
  sf_io_xml_escape(d->html, fig->caption);
  fputs("</figcaption></figure>\n", d->html);
}

static void fmt_num(char *out, size_t n, double v, const char *format) {
  if (isfinite(v))
    snprintf(out, n, format, v);
  else
    snprintf(out, n, "-");
}

/* ---- The report ---- */

static void section_fits(doc *d, const sf_sweep_analysis *a) {
  doc_heading(d, 2, "Fitted constants");
  if (a->nfits == 0) {
    doc_para(d, "No law could be fitted: no run has finished yet.");
    return;
  }
  doc_para(d,
           "Non-linear least squares (fit.h, docs/fit.md); standard errors from the covariance "
           "scaled by the "
           "residual variance chi2/(n - p). The inputs are in analysis/fit-GROUP.csv: `siloflow "
           "fit --law LAW "
           "FILE` repeats a fit.");
  static const char *const head[] = {"runs", "law",          "parameter", "value", "std. error",
                                     "n",    "rms residual", "R^2",       "note"};
  doc_table_begin(d, head, 9);
  for (size_t k = 0; k < a->nfits; k++) {
    const sf_sweep_fit *f = &a->fits[k];
    char cells[9][256];
    memset(cells, 0, sizeof cells);
    snprintf(cells[0], 256, "%s", sf_sweep_group_name(f->group));
    snprintf(cells[1], 256, "%s", f->law);
    snprintf(cells[8], 256, "%.255s", f->note);
    if (!f->has_result) {
      snprintf(cells[2], 256, "-");
      snprintf(cells[3], 256, "-");
      snprintf(cells[4], 256, "-");
      snprintf(cells[5], 256, "-");
      snprintf(cells[6], 256, "-");
      snprintf(cells[7], 256, "-");
      doc_table_row(d, cells, 9);
      continue;
    }
    const sf_fit_result *r = &f->result;
    if (isfinite(r->r2) && r->r2 < SF_FIT_R2_WARN) {
      size_t used = strlen(cells[8]);
      snprintf(cells[8] + used, 256 - used,
               "%sR^2 below %.2f: the law does not describe these runs, do not use "
               "these constants",
               used ? "; " : "", SF_FIT_R2_WARN);
    }
    for (int q = 0; q < r->nparams; q++) {
      snprintf(cells[2], 256, "%s", r->names[q]);
      fmt_num(cells[3], 256, r->value[q], "%.4g");
      fmt_num(cells[4], 256, r->std_error[q], "%.2g");
      snprintf(cells[5], 256, "%zu", r->n);
      fmt_num(cells[6], 256, r->rms_residual, "%.3g");
      fmt_num(cells[7], 256, r->r2, "%.4f");
      doc_table_row(d, cells, 9);
      cells[8][0] = '\0';
    }
  }
  doc_table_end(d);
}

/* "0.52 +- 0.03, R^2 0.998", flagged when R^2 is below the threshold (fit.h). */
static void profile_cell(char *cell, double nu, double err, double r2) {
  if (!isfinite(nu))
    snprintf(cell, 256, "not fitted");
  else if (isfinite(r2) && r2 < SF_FIT_R2_WARN)
    snprintf(cell, 256, "%.3g +- %.2g, R^2 %.2f: not trusted (below %.2f)", nu, err, r2,
             SF_FIT_R2_WARN);
  else if (isfinite(r2))
    snprintf(cell, 256, "%.3g +- %.2g, R^2 %.3f", nu, err, r2);
  else
    snprintf(cell, 256, "%.3g +- %.2g", nu, err);
}

static void section_profiles(doc *d, const sf_sweep *s, const sf_sweep_analysis *a) {
  size_t n = 0;
  for (size_t k = 0; k < a->npoints; k++) n += a->points[k].has_profile;
  if (n == 0) return;
  doc_heading(d, 2, "Outlet profile exponents (A3, A4)");
  doc_para(d,
           "phi(y) = phi_mean gamma(nu_phi) [1 - (y/R)^2]^nu_phi and u(y) = u_mean gamma(nu_u) [1 "
           "- (y/R)^2]^nu_u "
           "fitted on each run's outlet.csv (value +- standard error, and the fit's R^2; below R^2 "
           "= 0.9 the "
           "symmetric profile does not describe the outlet and the exponent is not to be used).");
  static const char *const head[] = {"run", "phi_mean (A3)", "nu_phi", "u_mean (A4), m/s", "nu_u"};
  doc_table_begin(d, head, 5);
  for (size_t k = 0; k < a->npoints; k++) {
    const sf_sweep_point *p = &a->points[k];
    if (!p->has_profile) continue;
    char cells[5][256];
    snprintf(cells[0], 256, "%s", s->runs[p->run].name);
    fmt_num(cells[1], 256, p->profile_phi_mean, "%.4g");
    profile_cell(cells[2], p->nu_phi, p->nu_phi_err, p->nu_phi_r2);
    fmt_num(cells[3], 256, p->profile_u_mean, "%.4g");
    profile_cell(cells[4], p->nu_u, p->nu_u_err, p->nu_u_r2);
    doc_table_row(d, cells, 5);
  }
  doc_table_end(d);
}

static void section_comparison(doc *d, const sf_sweep *s, const sf_sweep_analysis *a) {
  if (a->npoints == 0) return;
  doc_heading(d, 2, "Simulation and experimental predictor");
  doc_para(d,
           "Common dimensionless axes: D/d, A = D/W and the Hagen-Beverloo flow rate Q_hb = "
           "Q_per_thickness / "
           "(rho_p phi_b sqrt(g) D^1.5). The predictor is the experimental correlation of "
           "docs/model.md section 5 "
           "(rectangular silo); for pure 2D runs its W -> infinity limit c_D G_D(D/d). Also in "
           "analysis/comparison.csv.");
  static const char *const head[] = {
      "run", "model", "D/d", "A", "Q_hb simulation", "Q_hb predictor", "ratio", "Q_A simulation"};
  doc_table_begin(d, head, 8);
  for (size_t k = 0; k < a->npoints; k++) {
    const sf_sweep_point *p = &a->points[k];
    char cells[8][256];
    snprintf(cells[0], 256, "%s", s->runs[p->run].name);
    snprintf(cells[1], 256, "%s", sf_sweep_group_name(p->group));
    fmt_num(cells[2], 256, p->D / p->d, "%.4g");
    fmt_num(cells[3], 256, p->A, "%.4g");
    fmt_num(cells[4], 256, p->Q_hb, "%.4g");
    fmt_num(cells[5], 256, p->Q_hb_predicted, "%.4g");
    fmt_num(cells[6], 256, p->Q_hb / p->Q_hb_predicted, "%.3f");
    fmt_num(cells[7], 256, p->Q_A, "%.4g");
    doc_table_row(d, cells, 8);
  }
  doc_table_end(d);
}

/* "2.27 +- 0.06" (g/s, from kg/s) or "-". */
static void grams(char *cell, double Q, double err) {
  if (!isfinite(Q))
    snprintf(cell, 256, "-");
  else if (isfinite(err))
    snprintf(cell, 256, "%.4g +- %.2g", Q * 1e3, err * 1e3);
  else
    snprintf(cell, 256, "%.4g", Q * 1e3);
}

/* The 3D spheres' Q(D) beside the correlation and the pseudo-3D continuum (sweep_thin.c). */
static void section_thin(doc *d, const sf_sweep *s, const sf_sweep_analysis *a) {
  size_t n = sf_sweep_thin_rows(a, NULL, 0);
  if (n == 0) return;
  sf_sweep_thin_row *rows = calloc(n, sizeof *rows);
  if (!rows) return;
  sf_sweep_thin_rows(a, rows, n);
  doc_heading(d, 2, "Thin silo: Q(D) of the 3D spheres");
  doc_para(d,
           "Mass flow rate of the 3D sphere runs (+- the standard error of the steady window's "
           "batch means), the experiments' correlation of docs/model.md section 5 (rectangular "
           "silo: Zhou, Lagree, Popinet, Ruyer & Aussillous, J. Fluid Mech. 829 (2017)) at each "
           "run's D, W, d and measured phi_b, their ratio, and the pseudo-3D continuum run at "
           "the same D and W where the sweep has one. Also in analysis/thin-silo.csv.");
  static const char *const head[] = {"run",
                                     "D (mm)",
                                     "A = D/W",
                                     "phi_b",
                                     "Q 3D (g/s)",
                                     "Q corr. (g/s)",
                                     "3D / corr.",
                                     "Q pseudo-3D (g/s)",
                                     "pseudo-3D / corr."};
  doc_table_begin(d, head, 9);
  for (size_t k = 0; k < n; k++) {
    const sf_sweep_thin_row *r = &rows[k];
    char cells[9][256];
    snprintf(cells[0], 256, "%s", s->runs[a->points[r->point].run].name);
    fmt_num(cells[1], 256, r->D * 1e3, "%.4g");
    fmt_num(cells[2], 256, r->D / r->W, "%.4g");
    fmt_num(cells[3], 256, r->phi_b, "%.4g");
    grams(cells[4], r->Q, r->Q_err);
    grams(cells[5], r->Q_correlation, NAN);
    fmt_num(cells[6], 256, r->ratio, "%.3f");
    grams(cells[7], r->Q_twin, r->Q_twin_err);
    fmt_num(cells[8], 256, r->Q_twin / r->Q_correlation, "%.3f");
    doc_table_row(d, cells, 9);
  }
  doc_table_end(d);
  double e_D, e_W;
  double cD = sf_sweep_analysis_param(a, SF_GROUP_DISCRETE_3D, "3.4", "c_D", &e_D);
  double cW = sf_sweep_analysis_param(a, SF_GROUP_DISCRETE_3D, "3.4", "c_W", &e_W);
  if (isfinite(cD) && isfinite(cW))
    doc_para(d,
             "Eq. 3.4 fitted to the %zu 3D runs (Q_A versus A): c_D = %.4g +- %.2g, c_W = %.4g +- "
             "%.2g (the experiments: c_D = 0.51, c_W = 0.68).",
             n, cD, e_D, cW, e_W);
  else
    doc_para(d,
             "Eq. 3.4 is not fitted to the 3D runs: %zu run%s (at least 3 needed, and a fit "
             "that converges; the fitted constants' table says why).",
             n, n == 1 ? "" : "s");
  free(rows);
}

static void section_figures(doc *d, const sf_sweep *s, const sf_sweep_analysis *a) {
  if (a->nfigures == 0) return;
  doc_heading(d, 2, "Figures");
  doc_para(
      d,
      "Each figure's gnuplot script (.gp) and data (.dat) are beside its PNG in analysis/figures/: "
      "`gnuplot NAME.gp` in that folder redraws it.");
  bool in_row = false;
  for (size_t k = 0; k < a->nfigures; k++) {
    bool field = strncmp(a->figures[k].name, "field_", 6) == 0;
    if (field && !in_row) {
      fputs("<div class=\"row\">\n", d->html);
      in_row = true;
    } else if (!field && in_row) {
      fputs("</div>\n", d->html);
      in_row = false;
    }
    doc_figure(d, &a->figures[k], s->output, field);
  }
  if (in_row) fputs("</div>\n", d->html);
}

static void section_runs(doc *d, const sf_sweep *s, const sf_sweep_results *r) {
  doc_heading(d, 2, "Runs");
  size_t count[4] = {0};
  double wall = 0;
  for (size_t i = 0; i < r->nruns; i++) {
    count[r->state[i]]++;
    double w = sf_sweep_results_number(r, i, "wall_seconds");
    if (isfinite(w)) wall += w;
  }
  doc_para(d,
           "%zu runs: %zu done, %zu failed, %zu incomplete, %zu not started; %.1f s of run wall "
           "time in all. "
           "Every run's effective case is its case.ini; results.csv has every summary field.",
           r->nruns, count[SF_RUN_DONE], count[SF_RUN_FAILED], count[SF_RUN_INCOMPLETE],
           count[SF_RUN_PENDING], wall);
  static const char *const head[] = {
      "run", "state", "Q (kg/s; kg/(m s) in 2D)", "+-", "Q_hb", "Q_A", "wall (s)", "failure"};
  doc_table_begin(d, head, 8);
  for (size_t i = 0; i < r->nruns; i++) {
    char cells[8][256];
    snprintf(cells[0], 256, "%s", s->runs[i].name);
    snprintf(cells[1], 256, "%s", sf_run_state_name(r->state[i]));
    fmt_num(cells[2], 256, sf_sweep_results_number(r, i, "mass_flow_rate"), "%.5g");
    fmt_num(cells[3], 256, sf_sweep_results_number(r, i, "mass_flow_rate_stderr"), "%.2g");
    fmt_num(cells[4], 256, sf_sweep_results_number(r, i, "Q_hb"), "%.4g");
    fmt_num(cells[5], 256, sf_sweep_results_number(r, i, "Q_A"), "%.4g");
    fmt_num(cells[6], 256, sf_sweep_results_number(r, i, "wall_seconds"), "%.1f");
    snprintf(cells[7], 256, "%.255s", r->state[i] == SF_RUN_FAILED ? r->reason[i] : "");
    doc_table_row(d, cells, 8);
  }
  doc_table_end(d);
}

static void cpu_model(char *out, size_t n) {
  snprintf(out, n, "unknown CPU");
  FILE *f = fopen("/proc/cpuinfo", "r");
  if (!f) return;
  char line[512];
  while (fgets(line, sizeof line, f)) {
    if (strncmp(line, "model name", 10) == 0) {
      char *colon = strchr(line, ':');
      if (colon) {
        colon++;
        while (*colon == ' ' || *colon == '\t') colon++;
        char *nl = strchr(colon, '\n');
        if (nl) *nl = '\0';
        snprintf(out, n, "%s", colon);
      }
      break;
    }
  }
  fclose(f);
}

/* The effective base case (every key) as a code block, when it loads. */
static void base_case(doc *d, const char *base, const char *title) {
  sf_case c;
  sf_error err;
  if (sf_case_load(&c, base, &err) != SF_OK) return;
  char *text = sf_case_to_string(&c);
  if (text) {
    doc_code(d, title, text);
    free(text);
  }
}

static void section_provenance(doc *d, const sf_sweep *s, const sf_sweep_results *r,
                               const sf_sweep_provenance *prov) {
  doc_heading(d, 2, "Provenance");
  struct utsname u;
  char machine[600] = "unknown machine", cpu[256];
  if (uname(&u) == 0)
    snprintf(machine, sizeof machine, "%s %s %s %s %s", u.sysname, u.nodename, u.release, u.version,
             u.machine);
  cpu_model(cpu, sizeof cpu);
  time_t now = time(NULL);
  struct tm tm;
  gmtime_r(&now, &tm);
  char stamp[64];
  strftime(stamp, sizeof stamp, "%Y-%m-%d %H:%M:%S UTC", &tm);
  double wall = 0, wall_max = 0;
  for (size_t i = 0; i < r->nruns; i++) {
    double w = sf_sweep_results_number(r, i, "wall_seconds");
    if (isfinite(w)) {
      wall += w;
      wall_max = fmax(wall_max, w);
    }
  }
  doc_para(d, "siloflow %s; report written %s.", sf_version(), stamp);
  doc_para(d, "Machine: %s; %ld cores online; %s.", machine, sysconf(_SC_NPROCESSORS_ONLN), cpu);
  if (prov && isfinite(prov->sweep_wall_seconds))
    doc_para(d,
             "Wall time: %.1f s for the last `siloflow sweep` (%d run%s at a time, %d thread%s "
             "each); the runs "
             "took %.1f s in all, the longest %.1f s.",
             prov->sweep_wall_seconds, prov->jobs, prov->jobs == 1 ? "" : "s", prov->threads,
             prov->threads == 1 ? "" : "s", wall, wall_max);
  else
    doc_para(d, "Wall time: the runs took %.1f s in all (their summary.json), the longest %.1f s.",
             wall, wall_max);
  if (s->nparts == 0) {
    doc_para(d, "Sweep %s from %s: base case %s, mode %s, %zu runs, output %s.", s->name, s->origin,
             s->base, s->mode == SF_SWEEP_ZIP ? "zip" : "product", s->nruns, s->output);
    doc_code(d, "The sweep file", s->text);
    base_case(d, s->base, "The base case (effective, every key)");
    return;
  }
  doc_para(d, "Combined sweep %s from %s: %zu parts, %zu runs, output %s.", s->name, s->origin,
           s->nparts, s->nruns, s->output);
  doc_code(d, "The sweep file", s->text);
  for (size_t q = 0; q < s->nparts; q++) {
    const sf_sweep *p = s->parts[q];
    char title[200];
    doc_para(d, "Part %s from %s: base case %s, mode %s, %zu runs, output %s.", p->name, p->origin,
             p->base, p->mode == SF_SWEEP_ZIP ? "zip" : "product", p->nruns, p->output);
    snprintf(title, sizeof title, "The sweep file of part %s", p->name);
    doc_code(d, title, p->text);
    snprintf(title, sizeof title, "The base case of part %s (effective, every key)", p->name);
    base_case(d, p->base, title);
  }
}

sf_status sf_sweep_write_report(const sf_sweep *s, const sf_sweep_results *r,
                                const sf_sweep_analysis *a, const sf_sweep_provenance *prov,
                                sf_error *err) {
  char md_path[1200], html_path[1200];
  snprintf(md_path, sizeof md_path, "%s/report.md", s->output);
  snprintf(html_path, sizeof html_path, "%s/report.html", s->output);
  doc d = {fopen(md_path, "w"), fopen(html_path, "w")};
  if (!d.md || !d.html) {
    if (d.md) fclose(d.md);
    if (d.html) fclose(d.html);
    return sf_error_set(err, SF_ERR_IO, "cannot write %s / %s: %s", md_path, html_path,
                        strerror(errno));
  }
  fputs("<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>", d.html);
  sf_io_xml_escape(d.html, s->name);
  fputs(
      "</title>\n<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}"
      "table{border-collapse:collapse;font-size:90%}td,th{border:1px solid #bbb;padding:2px "
      "6px;text-align:left}"
      "th{background:#eee}img{max-width:100%}figure{margin:1em "
      "0}.row{display:flex;flex-wrap:wrap;gap:8px}"
      "figure.side{flex:1 1 " SF_REPORT_THUMB_PX "px;min-width:" SF_REPORT_THUMB_PX
      "px;max-width:540px}pre{background:#f6f6f6;padding:8px;overflow:auto}"
      "</style></head><body>\n",
      d.html);
  char title[200];
  snprintf(title, sizeof title, "Sweep %s", s->name);
  fprintf(d.md, "# %s\n\n", title);
  fputs("<h1>", d.html);
  sf_io_xml_escape(d.html, title);
  fputs("</h1>\n", d.html);
  if (s->description[0]) doc_para(&d, "%s", s->description);
  section_fits(&d, a);
  section_profiles(&d, s, a);
  section_comparison(&d, s, a);
  section_thin(&d, s, a);
  section_figures(&d, s, a);
  section_runs(&d, s, r);
  section_provenance(&d, s, r, prov);
  fputs("</body></html>\n", d.html);
  int bad = fclose(d.md) != 0;
  bad |= fclose(d.html) != 0;
  if (bad) return sf_error_set(err, SF_ERR_IO, "write error on %s or %s", md_path, html_path);
  return SF_OK;
}
