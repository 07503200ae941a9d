/* sweep_thin.c — the thin silo's sweep over D: the 3D spheres' flow rate Q(D) beside the
 * experiments' correlation and the pseudo-3D continuum (docs/sweep.md, "The thin silo over D").
 *
 * Per 3D run (Zhou, Lagrée, Popinet, Ruyer & Aussillous, J. Fluid Mech. 829 (2017) 459–485;
 * docs/model.md §5):
 *   Q_correlation = rho_p phi_b sqrt(g W^5) G_D(D/d) G_W(W/d) c_D A^{3/2} / sqrt(1 + (c_D/c_W)^2 A)
 * with the rectangular silo's constants and the run's own measured phi_b (predict.h; the
 * analysis computes it per run, sf_sweep_point.Q_predicted), the ratio Q / Q_correlation, and
 * the pseudo-3D continuum run at the same D and W (its Q is the rate through the thickness,
 * rho_p phi_b W Q2D). Written as analysis/thin-silo.csv, drawn as Q_vs_D_thin and, with the
 * eq. 3.4 fit of the 3D runs (sweep_analysis.c), QA_vs_A_3d. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "campaign/sweep.h"
#include "siloflow/predict.h"

static bool same(double a, double b) {
  return fabs(a - b) <= 1e-9 * fmax(fabs(a), fabs(b));
}

static int by_D(const void *x, const void *y) {
  const sf_sweep_thin_row *a = x, *b = y;
  if (a->D != b->D) return a->D < b->D ? -1 : 1;
  if (a->W != b->W) return a->W < b->W ? -1 : 1;
  return a->point < b->point ? -1 : a->point > b->point;
}

size_t sf_sweep_thin_rows(const sf_sweep_analysis *a, sf_sweep_thin_row *rows, size_t max) {
  size_t n = 0;
  for (size_t k = 0; k < a->npoints; k++) {
    const sf_sweep_point *p = &a->points[k];
    /* D and W order the rows: a summary without them has no place in the table */
    if (p->group != SF_GROUP_DISCRETE_3D || !isfinite(p->D) || !isfinite(p->W)) continue;
    if (n < max) {
      sf_sweep_thin_row *r = &rows[n];
      memset(r, 0, sizeof *r);
      r->point = k;
      r->D = p->D;
      r->W = p->W;
      r->d = p->d;
      r->phi_b = p->phi_b;
      r->Q = p->Q;
      r->Q_err = p->Q_err;
      r->Q_correlation = p->Q_predicted;
      r->ratio = p->Q / p->Q_predicted;
      r->twin = SF_SWEEP_NO_VALUE;
      r->Q_twin = r->Q_twin_err = NAN;
      for (size_t j = 0; j < a->npoints; j++) {
        const sf_sweep_point *q = &a->points[j];
        if (q->group != SF_GROUP_PSEUDO3D || !same(q->D, p->D) || !same(q->W, p->W)) continue;
        bool better =
            r->twin == SF_SWEEP_NO_VALUE || (same(q->d, p->d) && !same(a->points[r->twin].d, p->d));
        if (!better) continue;
        r->twin = j;
        r->Q_twin = q->Q;
        r->Q_twin_err = q->Q_err;
      }
    }
    n++;
  }
  if (rows && max > 0) qsort(rows, n < max ? n : max, sizeof *rows, by_D);
  return n;
}

static void csv_cell(FILE *f, double v) {
  if (isfinite(v))
    fprintf(f, ",%.10g", v);
  else
    fputs(",", f);
}

sf_status sf_sweep_write_thin_csv(const sf_sweep_analysis *a, sf_error *err) {
  size_t n = sf_sweep_thin_rows(a, NULL, 0);
  if (n == 0) return SF_OK;
  sf_sweep_thin_row *rows = calloc(n, sizeof *rows);
  if (!rows) return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  sf_sweep_thin_rows(a, rows, n);
  char path[1300];
  snprintf(path, sizeof path, "%s/thin-silo.csv", a->dir);
  FILE *f = fopen(path, "w");
  if (!f) {
    free(rows);
    return sf_error_set(err, SF_ERR_IO, "%s: cannot write: %s", path, strerror(errno));
  }
  fputs(
      "# 3D spheres, the correlation of docs/model.md section 5 at the run's phi_b, and the "
      "pseudo-3D continuum at the same D and W (docs/sweep.md); SI units\n"
      "run,D,W,d,A,phi_b,Q,Q_err,Q_correlation,ratio,Q_pseudo3d,Q_pseudo3d_err,ratio_pseudo3d,"
      "Q_A\n",
      f);
  for (size_t k = 0; k < n; k++) {
    const sf_sweep_thin_row *r = &rows[k];
    const sf_sweep_point *p = &a->points[r->point];
    fprintf(f, "%s", a->run_names[p->run]);
    double v[] = {r->D,     r->W,      r->d,          r->D / r->W,
                  r->phi_b, r->Q,      r->Q_err,      r->Q_correlation,
                  r->ratio, r->Q_twin, r->Q_twin_err, r->Q_twin / r->Q_correlation,
                  p->Q_A};
    for (size_t c = 0; c < sizeof v / sizeof v[0]; c++) csv_cell(f, v[c]);
    fputc('\n', f);
  }
  free(rows);
  if (fclose(f) != 0) return sf_error_set(err, SF_ERR_IO, "%s: write error", path);
  return SF_OK;
}

/* ---- Figures ---- */

/* At most 4 series of n points each. */
typedef struct thin_plot {
  sf_series s[4];
  double *x, *y, *e; /* 4 n each */
  size_t n, used;
} thin_plot;

static bool plot_init(thin_plot *tp, size_t n) {
  memset(tp, 0, sizeof *tp);
  tp->n = n;
  tp->x = calloc(4 * n, sizeof *tp->x);
  tp->y = calloc(4 * n, sizeof *tp->y);
  tp->e = calloc(4 * n, sizeof *tp->e);
  return tp->x && tp->y && tp->e;
}

static void plot_free(thin_plot *tp) {
  free(tp->x);
  free(tp->y);
  free(tp->e);
}

/* A new series; returns its index. */
static size_t plot_series(thin_plot *tp, const char *title, sf_series_style style) {
  size_t k = tp->used++;
  sf_series *s = &tp->s[k];
  s->title = title;
  s->x = tp->x + k * tp->n;
  s->y = tp->y + k * tp->n;
  s->yerr = style == SF_SERIES_ERRORBARS ? tp->e + k * tp->n : NULL;
  s->style = style;
  s->n = 0;
  return k;
}

static void plot_push(thin_plot *tp, size_t k, double x, double y, double e) {
  sf_series *s = &tp->s[k];
  if (!isfinite(x) || !isfinite(y) || s->n >= tp->n) return;
  tp->x[k * tp->n + s->n] = x;
  tp->y[k * tp->n + s->n] = y;
  tp->e[k * tp->n + s->n] = isfinite(e) ? e : 0;
  s->n++;
}

/* Drops the empty series and draws. */
static void plot_draw(thin_plot *tp, sf_figure *fig, sf_sweep_analysis *a, sf_plotter *plotter,
                      const char *figdir, const char *name, const char *caption, sf_logger *log) {
  size_t m = 0;
  for (size_t k = 0; k < tp->used; k++)
    if (tp->s[k].n > 0) tp->s[m++] = tp->s[k];
  if (m == 0) return;
  fig->series = tp->s;
  fig->nseries = m;
  sf_sweep_add_figure(a, plotter, figdir, fig, name, caption, log);
}

static double fitted(const sf_sweep_analysis *a, const char *name) {
  return sf_sweep_analysis_param(a, SF_GROUP_DISCRETE_3D, "3.4", name, NULL);
}

void sf_sweep_thin_figures(sf_sweep_analysis *a, sf_plotter *plotter, const char *figdir,
                           sf_logger *log) {
  size_t n = sf_sweep_thin_rows(a, NULL, 0);
  if (n == 0) return;
  const size_t curve = 100;
  thin_plot tp;
  bool ok = plot_init(&tp, n + curve);
  sf_sweep_thin_row *rows = calloc(n, sizeof *rows);
  if (!ok || !rows) {
    free(rows);
    plot_free(&tp);
    sf_log_warn(log, "sweep analysis: out of memory for the thin silo's figures");
    return;
  }
  sf_sweep_thin_rows(a, rows, n);
  /* Q(D) in g/s against D in mm. */
  size_t s3 = plot_series(&tp, "3D spheres", SF_SERIES_ERRORBARS);
  size_t sc =
      plot_series(&tp, "correlation (docs/model.md 5), the run's phi_b", SF_SERIES_LINESPOINTS);
  size_t sp = plot_series(&tp, "pseudo-3D continuum", SF_SERIES_ERRORBARS);
  for (size_t k = 0; k < n; k++) {
    const sf_sweep_thin_row *r = &rows[k];
    plot_push(&tp, s3, r->D * 1e3, r->Q * 1e3, r->Q_err * 1e3);
    plot_push(&tp, sc, r->D * 1e3, r->Q_correlation * 1e3, 0);
    plot_push(&tp, sp, r->D * 1e3, r->Q_twin * 1e3, r->Q_twin_err * 1e3);
  }
  sf_figure fig = {0};
  fig.title = "Thin silo: mass flow rate versus the orifice height";
  fig.xlabel = "D (mm)";
  fig.ylabel = "Q (g/s)";
  /* the end points off the frame */
  fig.xmin = 0.9 * rows[0].D * 1e3;
  fig.xmax = 1.1 * rows[n - 1].D * 1e3;
  plot_draw(&tp, &fig, a, plotter, figdir, "Q_vs_D_thin",
            "Mass flow rate of the 3D sphere runs (with the standard error of the steady "
            "window) versus D, the experiments' correlation at each run's D, W, d and measured "
            "phi_b, and the pseudo-3D continuum at the same D and W where the sweep has it.",
            log);
  /* Q_A against A = D/W with the eq. 3.4 fit of the 3D runs. */
  tp.used = 0;
  s3 = plot_series(&tp, "3D spheres", SF_SERIES_ERRORBARS);
  sc = plot_series(&tp, "correlation at the runs (G_D G_W included)", SF_SERIES_POINTS);
  double lo = INFINITY, hi = -INFINITY;
  for (size_t k = 0; k < n; k++) {
    const sf_sweep_thin_row *r = &rows[k];
    const sf_sweep_point *p = &a->points[r->point];
    double scale = p->rho_p * p->phi_b * sqrt(p->g * pow(p->W, 5));
    plot_push(&tp, s3, p->A, p->Q_A, p->Q_err / scale);
    plot_push(&tp, sc, p->A, r->Q_correlation / scale, 0);
    if (isfinite(p->A)) {
      lo = fmin(lo, p->A);
      hi = fmax(hi, p->A);
    }
  }
  double cD = fitted(a, "c_D"), cW = fitted(a, "c_W");
  char title[128] = "";
  if (isfinite(cD) && isfinite(cW) && lo < hi) {
    snprintf(title, sizeof title, "eq. 3.4 fit: c_D = %.3f, c_W = %.3f", cD, cW);
    size_t sf = plot_series(&tp, title, SF_SERIES_LINES);
    double l = 0.8 * lo, h = 1.25 * hi;
    for (size_t i = 0; i < curve; i++) {
      double A = l * pow(h / l, (double)i / (double)(curve - 1));
      plot_push(&tp, sf, A, cD * pow(A, 1.5) / sqrt(1.0 + (cD / cW) * (cD / cW) * A), 0);
    }
  }
  sf_figure fq = {0};
  fq.title = "3D spheres: Q_A = Q/(rho_p phi_b sqrt(g W^5)) versus A = D/W";
  fq.xlabel = "A = D/W";
  fq.ylabel = "Q_A";
  fq.logx = fq.logy = true;
  plot_draw(&tp, &fq, a, plotter, figdir, "QA_vs_A_3d",
            "Dimensionless flow rate of the 3D sphere runs versus the aspect ratio, with the fit "
            "of eq. 3.4 to them (at least 3 runs) and the correlation at each run.",
            log);
  plot_free(&tp);
  free(rows);
}
