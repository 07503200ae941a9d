/* fit_laws.c — the scaling laws of docs/model.md §4 fitted to tables of runs or measurements.
 *
 * Each law: gather the rows that have finite values in the columns it needs, form the
 * collapsed quantities (Q_A = Q/(rho_p phi_b sqrt(g W^5)), A = D/W, ratios to eq. 3.4,
 * normalised outlet means), find a starting point from the data (maxima, linearised
 * regressions or a grid over the one non-linear parameter with the linear ones solved
 * exactly), then call the GSL driver of fit.c. Flow-rate laws 3.2-3.4 are fitted on
 * ln Q_A, i.e. on relative deviations, because the data span decades in A and the
 * measurement errors of Q are relative; the other laws are fitted on absolute deviations
 * of O(1) quantities. The profile normalisation gamma(nu) uses GSL's ln Gamma.
 *
 * A5-A8 with a shared beta: each law is first fitted alone (xi, alpha, beta), which gives
 * its residual standard deviation s_k; the joint fit then weights law k by 1/s_k so that
 * the four laws, measured with different noise levels, count according to their noise
 * (a two-step weighted least squares); its covariance gives the shared beta's error. */
#include <gsl/gsl_sf_gamma.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "siloflow/assert.h"
#include "siloflow/fit.h"
#include "siloflow/geometry.h"

/* ---- Names ------------------------------------------------------------------------------ */

static const char *const law_names[SF_LAW_COUNT] = {
    "3.2", "3.3", "3.4", "GD", "GW", "A3", "A4", "A5", "A6", "A7", "A8", "A5-A8", "3.8", "3.10"};

const char *sf_fit_law_name(sf_fit_law law) {
  SF_ASSERT(law >= 0 && law < SF_LAW_COUNT);
  return law_names[law];
}

bool sf_fit_law_parse(const char *text, sf_fit_law *law) {
  for (int k = 0; k < SF_LAW_COUNT; k++) {
    const char *name = law_names[k];
    bool same = true;
    size_t i = 0;
    for (; name[i] && text[i]; i++)
      if ((name[i] | 0x20) != (text[i] | 0x20)) same = false;
    if (same && name[i] == '\0' && text[i] == '\0') {
      *law = (sf_fit_law)k;
      return true;
    }
  }
  if (strcmp(text, "A5-8") == 0 || strcmp(text, "a5-a8") == 0) {
    *law = SF_LAW_A5_A8;
    return true;
  }
  return false;
}

sf_fit_options sf_fit_default_options(void) {
  sf_fit_options o;
  memset(&o, 0, sizeof o);
  o.g = 9.81;
  o.phi_b = 0.6;
  o.rho_p = 2500.0;
  o.geometry = SF_SILO_RECT;
  o.size_correction = false;
  o.shared_beta = true;
  return o;
}

double sf_fit_profile_gamma(double nu) {
  return 2.0 / sqrt(3.14159265358979323846) *
         exp(gsl_sf_lngamma(nu + 1.5) - gsl_sf_lngamma(nu + 1.0));
}

double sf_fit_param(const sf_fit_result *res, const char *name) {
  for (int j = 0; j < res->nparams; j++)
    if (strcmp(res->names[j], name) == 0) return res->value[j];
  return NAN;
}

void sf_fit_result_release(sf_fit_result *res) {
  free(res->x);
  free(res->y);
  res->x = res->y = NULL;
  res->npoints = 0;
}

/* ---- Model functions -------------------------------------------------------------------- */

static double q34(double c_D, double c_W, double A) {
  double r = c_D / c_W;
  return c_D * pow(A, 1.5) / sqrt(1.0 + r * r * A);
}

static double saturating(double alpha, double beta, double x) {
  return 1.0 - alpha * exp(-beta * x);
}

static double profile(double mean, double nu, double s) {
  double base = 1.0 - s * s;
  if (base <= 0.0) return 0.0;
  return mean * sf_fit_profile_gamma(nu) * pow(base, nu);
}

typedef struct {
  const double *x;  /* the law's abscissa per point */
  const int *group; /* A5-A8 joint fit: which law each point belongs to */
  int ngroups;
} model_data;

static double model_32(const double *p, size_t i, const void *d) {
  const model_data *m = d;
  return log(p[0]) + 1.5 * log(m->x[i]);
}
static double model_33(const double *p, size_t i, const void *d) {
  const model_data *m = d;
  return log(p[0]) + log(m->x[i]);
}
static double model_34(const double *p, size_t i, const void *d) {
  const model_data *m = d;
  if (!(p[0] > 0 && p[1] > 0)) return NAN;
  return log(q34(p[0], p[1], m->x[i]));
}
static double model_sat(const double *p, size_t i, const void *d) {
  const model_data *m = d;
  return saturating(p[0], p[1], m->x[i]);
}
static double model_profile(const double *p, size_t i, const void *d) {
  const model_data *m = d;
  if (!(p[1] > -1.0)) return NAN;
  return profile(p[0], p[1], m->x[i]);
}
/* xi_g (1 - alpha_g exp(-beta x)); params (xi_0, alpha_0, ..., xi_{G-1}, alpha_{G-1}, beta). */
static double model_xi(const double *p, size_t i, const void *d) {
  const model_data *m = d;
  int g = m->group ? m->group[i] : 0;
  return p[2 * g] * saturating(p[2 * g + 1], p[2 * m->ngroups], m->x[i]);
}
static double model_38(const double *p, size_t i, const void *d) {
  const model_data *m = d;
  return p[0] * m->x[i];
}
static double model_310(const double *p, size_t i, const void *d) {
  const model_data *m = d;
  double q = p[0] / (1.0 + p[1] * m->x[i]);
  return q >= 0 ? sqrt(q) : NAN;
}

double sf_fit_curve(const sf_fit_result *r, double x) {
  const double *p = r->value;
  switch (r->law) {
    case SF_LAW_3_2:
      return p[0] * pow(x, 1.5);
    case SF_LAW_3_3:
      return p[0] * x;
    case SF_LAW_3_4:
      return q34(p[0], p[1], x);
    case SF_LAW_GD:
    case SF_LAW_GW:
      return saturating(p[0], p[1], x);
    case SF_LAW_A3:
    case SF_LAW_A4:
      return profile(p[0], p[1], x);
    case SF_LAW_A5:
    case SF_LAW_A6:
    case SF_LAW_A7:
    case SF_LAW_A8:
      return p[0] * saturating(p[1], p[2], x);
    case SF_LAW_3_8:
      return p[0] * x;
    case SF_LAW_3_10: {
      double q = p[0] / (1.0 + p[1] * x);
      return q >= 0 ? sqrt(q) : NAN;
    }
    default:
      return NAN;
  }
}

/* ---- Columns and rows ------------------------------------------------------------------- */

/* The first of the names that the table has, or NULL. One-letter names (D, d, W, A, Q, u)
 * are matched exactly (D the orifice and d the grain differ only by case); longer names
 * without regard to case. */
static const double *column_any(const sf_table *t, const char *const *names) {
  for (; *names; names++) {
    bool exact = strlen(*names) == 1;
    const double *c = exact ? sf_table_column_exact(t, *names) : sf_table_column(t, *names);
    if (c) return c;
  }
  return NULL;
}

static sf_status need(const sf_table *t, const char *const *names, const char *law,
                      const double **col, sf_error *err) {
  *col = column_any(t, names);
  if (*col) return SF_OK;
  for (const char *const *n = names; *n; n++) {
    const char *text = sf_table_text_column(t, *n);
    if (text)
      return sf_error_set(err, SF_ERR_INPUT, "%s, needed by law %s: a text column, not numbers",
                          text, law);
  }
  char purpose[128];
  size_t used = (size_t)snprintf(purpose, sizeof purpose, "law %s", law);
  for (int k = 1; names[k] && used < sizeof purpose; k++)
    used += (size_t)snprintf(purpose + used, sizeof purpose - used, "%s%s",
                             k == 1 ? " (also accepted: " : ", ", names[k]);
  if (names[1] && used < sizeof purpose) snprintf(purpose + used, sizeof purpose - used, ")");
  return sf_error_set(err, SF_ERR_INPUT, "%s: no column '%s' needed by %s", t->origin, names[0],
                      purpose);
}

static const char *const COL_D[] = {"D", NULL};
static const char *const COL_W[] = {"W", NULL};
static const char *const COL_d[] = {"d", NULL};
static const char *const COL_Q[] = {"Q", "mass_flow_rate", NULL};
static const char *const COL_A[] = {"A", NULL};
static const char *const COL_QA[] = {"Q_A", NULL};
static const char *const COL_PHI_B[] = {"phi_b", NULL};
static const char *const COL_RHO[] = {"rho_p", NULL};
static const char *const COL_S[] = {"y_over_R", NULL};
static const char *const COL_PHI[] = {"phi", NULL};
static const char *const COL_U[] = {"u", NULL};
static const char *const COL_PHI_MEAN[] = {"phi_mean", NULL};
static const char *const COL_U_MEAN[] = {"u_mean", NULL};
static const char *const COL_V_MEAN[] = {"v_mean", NULL};
static const char *const COL_U0[] = {"U_0", "U0", "speed_center", NULL};
static const char *const COL_THETA_DEG[] = {"theta_deg", "theta_center_deg", "theta", NULL};
static const char *const COL_THETA_RAD[] = {"theta_rad", NULL};

/* Point buffers: x, y of the used rows. */
typedef struct {
  double *x, *y;
  int *group;
  size_t n;
} points;

static sf_status points_alloc(points *pts, size_t n, sf_error *err) {
  pts->x = malloc((n ? n : 1) * sizeof *pts->x);
  pts->y = malloc((n ? n : 1) * sizeof *pts->y);
  pts->group = malloc((n ? n : 1) * sizeof *pts->group);
  pts->n = 0;
  if (!pts->x || !pts->y || !pts->group) return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  return SF_OK;
}

static void points_free(points *pts) {
  free(pts->x);
  free(pts->y);
  free(pts->group);
  memset(pts, 0, sizeof *pts);
}

/* Counts row r of t as skipped and names it, by its line in the file, with the reason. */
static void skip_row(sf_fit_result *res, const sf_table *t, size_t r, const char *fmt, ...) {
  res->skipped++;
  size_t used = strlen(res->skipped_rows), room = sizeof res->skipped_rows;
  if (used + 4 >= room) return; /* already cut */
  char why[160];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(why, sizeof why, fmt, ap);
  va_end(ap);
  char item[200];
  int len = t->line
                ? snprintf(item, sizeof item, "%sline %zu: %s", used ? "; " : "", t->line[r], why)
                : snprintf(item, sizeof item, "%srow %zu: %s", used ? "; " : "", r + 1, why);
  if (len > 0 && used + (size_t)len + 5 < room)
    memcpy(res->skipped_rows + used, item, (size_t)len + 1);
  else
    snprintf(res->skipped_rows + used, room - used, "; ...");
}

/* Why a value a law needs is unusable ("is empty or NaN", "= -0.01 is not positive"). */
static const char *bad_value(double v, bool need_positive, char *buf, size_t n) {
  if (isnan(v))
    snprintf(buf, n, "is empty or NaN");
  else if (!isfinite(v))
    snprintf(buf, n, "is infinite");
  else if (need_positive && !(v > 0))
    snprintf(buf, n, "= %g is not positive", v);
  else
    buf[0] = '\0';
  return buf;
}

/* A law with p parameters needs the points at p distinct abscissae at least (a two-parameter
 * law on rows at a single A fits anything: its constants are not identifiable). */
static sf_status check_identifiable(const double *x, size_t n, size_t p, const char *const *names,
                                    const char *xname, sf_fit_result *res, sf_error *err) {
  size_t distinct = 0;
  for (size_t i = 0; i < n && distinct < p; i++) {
    bool seen = false;
    for (size_t k = 0; k < i && !seen; k++)
      seen = fabs(x[k] - x[i]) <= 1e-12 * fmax(fabs(x[i]), 1e-300);
    if (!seen) distinct++;
  }
  if (n == 0 || distinct >= p) return SF_OK;
  char list[96] = "";
  for (size_t j = 0; j < p; j++)
    snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", j ? ", " : "", names[j]);
  snprintf(res->message, sizeof res->message, "not identifiable: %zu parameters, %zu distinct %s",
           p, distinct, xname);
  return sf_error_set(
      err, SF_ERR_INPUT,
      "law %s has %zu parameters (%s) but its %zu points lie at %zu distinct value%s "
      "of %s (%s = %g): the data cannot determine them; add rows at other values "
      "of %s or fit a law with fewer parameters",
      res->law_name, p, list, n, distinct, distinct == 1 ? "" : "s", xname, xname, x[0], xname);
}

static double row_or(const double *col, size_t r, double fallback) {
  return col ? col[r] : fallback;
}

static void set_law(sf_fit_result *res, sf_fit_law law, const char *equation,
                    const char *residual) {
  memset(res, 0, sizeof *res);
  res->law = law;
  snprintf(res->law_name, sizeof res->law_name, "%s", sf_fit_law_name(law));
  snprintf(res->equation, sizeof res->equation, "%s", equation);
  snprintf(res->residual, sizeof res->residual, "%s", residual);
}

/* Keeps the collapsed data of the fit for plots (x and y in plot coordinates). */
static sf_status keep_plot_data(sf_fit_result *res, const double *x, const double *y, size_t n,
                                const char *xlabel, const char *ylabel, bool logx, bool logy,
                                sf_error *err) {
  res->x = malloc((n ? n : 1) * sizeof *res->x);
  res->y = malloc((n ? n : 1) * sizeof *res->y);
  if (!res->x || !res->y) {
    sf_fit_result_release(res);
    return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  }
  memcpy(res->x, x, n * sizeof *x);
  memcpy(res->y, y, n * sizeof *y);
  res->npoints = n;
  snprintf(res->xlabel, sizeof res->xlabel, "%s", xlabel);
  snprintf(res->ylabel, sizeof res->ylabel, "%s", ylabel);
  res->logx = logx;
  res->logy = logy;
  return SF_OK;
}

/* The common tail of the single-curve laws: fits y = model(x; params) on the points (the model
 * sees only the abscissae) and keeps the points for the plot of the law. */
typedef struct {
  const char *xlabel, *ylabel;
  bool logx, logy;
} plot_axes;

static sf_status solve_curve(const points *pts, size_t p, sf_fit_model_fn model,
                             const char *const *names, const double *init, plot_axes axes,
                             sf_fit_result *res, sf_error *err) {
  sf_status s = check_identifiable(pts->x, pts->n, p, names, axes.xlabel, res, err);
  if (s != SF_OK) return s;
  model_data md = {pts->x, NULL, 0};
  sf_fit_problem prob = {0};
  prob.n = pts->n;
  prob.p = p;
  prob.y = pts->y;
  prob.model = model;
  prob.data = &md;
  prob.names = names;
  prob.initial = init;
  s = sf_fit_solve(&prob, res, err);
  if (s == SF_OK || s == SF_ERR_NOT_CONVERGED) {
    sf_status k = keep_plot_data(res, pts->x, pts->y, pts->n, axes.xlabel, axes.ylabel, axes.logx,
                                 axes.logy, err);
    if (k != SF_OK) s = k;
  }
  return s;
}

/* ---- Starting points --------------------------------------------------------------------- */

/* y ~ xi (1 - alpha exp(-beta x)) (with_xi) or 1 - alpha exp(-beta x): a grid over beta
 * with the linear parameters solved exactly; returns the best triple. */
static void guess_saturating(const double *x, const double *y, size_t n, bool with_xi, double *xi,
                             double *alpha, double *beta) {
  double xmin = INFINITY, xmax = 0.0;
  for (size_t i = 0; i < n; i++) {
    xmin = fmin(xmin, x[i]);
    xmax = fmax(xmax, x[i]);
  }
  if (n == 0) { /* no points (the fit refuses them): a start without log(0.05 / 0) */
    *xi = 1.0;
    *alpha = 0.5;
    *beta = 1.0;
    return;
  }
  if (!(xmin > 0)) xmin = 1e-3 * (xmax > 0 ? xmax : 1.0);
  double lo = log(0.05 / xmax), hi = log(20.0 / xmin), best = INFINITY;
  *xi = 1.0;
  *alpha = 0.5;
  *beta = 1.0 / xmax;
  const int grid = 200;
  for (int k = 0; k <= grid; k++) {
    double b = exp(lo + (hi - lo) * k / grid);
    double se = 0, see = 0, sy = 0, sye = 0;
    for (size_t i = 0; i < n; i++) {
      double e = exp(-b * x[i]);
      se += e;
      see += e * e;
      sy += y[i];
      sye += y[i] * e;
    }
    double xi_k = 1.0, c = 0.0; /* y = xi - c e */
    if (with_xi) {
      double det = (double)n * see - se * se;
      if (!(fabs(det) > 1e-300)) continue;
      xi_k = (see * sy - se * sye) / det;
      c = (se * sy - (double)n * sye) / det;
    } else {
      c = see > 0 ? (se - sye) / see : 0.0;
    }
    double sse = 0;
    for (size_t i = 0; i < n; i++) {
      double r = y[i] - (xi_k - c * exp(-b * x[i]));
      sse += r * r;
    }
    if (sse < best && xi_k != 0.0) {
      best = sse;
      *xi = xi_k;
      *alpha = c / xi_k;
      *beta = b;
    }
  }
}

/* y ~ mean gamma(nu) (1 - s^2)^nu: a grid over nu with the mean solved exactly. */
static void guess_profile(const double *s, const double *y, size_t n, double *mean, double *nu) {
  double best = INFINITY;
  *mean = 0.0;
  *nu = 0.5;
  for (size_t i = 0; i < n; i++) *mean += y[i] / (double)n;
  const int grid = 120;
  for (int k = 0; k <= grid; k++) {
    double v = exp(log(0.02) + (log(8.0) - log(0.02)) * k / grid);
    double sgg = 0, syg = 0;
    for (size_t i = 0; i < n; i++) {
      double gi = profile(1.0, v, s[i]);
      sgg += gi * gi;
      syg += y[i] * gi;
    }
    if (!(sgg > 0)) continue;
    double m = syg / sgg, sse = 0;
    for (size_t i = 0; i < n; i++) {
      double r = y[i] - m * profile(1.0, v, s[i]);
      sse += r * r;
    }
    if (sse < best) {
      best = sse;
      *mean = m;
      *nu = v;
    }
  }
}

/* ---- Flow-rate laws 3.2, 3.3, 3.4 and the size functions GD, GW ------------------------- */

typedef struct {
  const double *D, *W, *d, *Q, *A, *Q_A, *phi_b, *rho_p;
} flow_columns;

/* Collects (A, Q_A) points; with correction, Q_A / (G_D G_W). */
static sf_status collect_flow(const sf_table *t, const sf_fit_options *opt, const char *law,
                              points *pts, sf_fit_result *res, sf_error *err) {
  flow_columns c = {0};
  c.D = column_any(t, COL_D);
  c.W = column_any(t, COL_W);
  c.Q = column_any(t, COL_Q);
  c.d = column_any(t, COL_d);
  c.phi_b = column_any(t, COL_PHI_B);
  c.rho_p = column_any(t, COL_RHO);
  bool dimensional = c.D && c.W && c.Q;
  if (!dimensional) {
    c.A = column_any(t, COL_A);
    c.Q_A = column_any(t, COL_QA);
    if (!c.A || !c.Q_A)
      return sf_error_set(
          err, SF_ERR_INPUT,
          "%s: law %s needs the columns D, W and Q (kg/s; optional phi_b, rho_p, d) "
          "or the columns A and Q_A",
          t->origin, law);
  }
  if (opt->size_correction && !(dimensional && c.d))
    return sf_error_set(err, SF_ERR_INPUT,
                        "%s: the size correction G_D G_W needs the columns D, W, Q and d",
                        t->origin);
  sf_status s = points_alloc(pts, t->nrows, err);
  if (s != SF_OK) return s;
  sf_predict_constants k = sf_predict_constants_of(opt->geometry);
  for (size_t r = 0; r < t->nrows; r++) {
    double A, QA;
    char why[64];
    if (dimensional) {
      double D = c.D[r], W = c.W[r], Q = c.Q[r];
      if (bad_value(D, true, why, sizeof why)[0]) {
        skip_row(res, t, r, "D %s", why);
        continue;
      }
      if (bad_value(W, true, why, sizeof why)[0]) {
        skip_row(res, t, r, "W %s", why);
        continue;
      }
      if (bad_value(Q, true, why, sizeof why)[0]) {
        skip_row(res, t, r, "Q %s", why);
        continue;
      }
      double phi = row_or(c.phi_b, r, opt->phi_b), rho = row_or(c.rho_p, r, opt->rho_p);
      A = D / W;
      QA = Q / sf_flow_unit_A(rho, phi, opt->g, W);
      if (opt->size_correction) {
        double d = c.d[r];
        QA /= saturating(k.alpha_D, k.beta_D, D / d) * saturating(k.alpha_W, k.beta_W, W / d);
      }
    } else {
      A = c.A[r];
      QA = c.Q_A[r];
      if (bad_value(A, true, why, sizeof why)[0]) {
        skip_row(res, t, r, "A %s", why);
        continue;
      }
    }
    if (bad_value(QA, true, why, sizeof why)[0]) {
      skip_row(res, t, r, "Q_A %s", why);
      continue;
    }
    bool in_filter = (opt->A_min <= 0 || A >= opt->A_min) && (opt->A_max <= 0 || A <= opt->A_max);
    if (!in_filter) {
      skip_row(res, t, r, "A = %g is outside the A filter [%g, %g]", A,
               opt->A_min > 0 ? opt->A_min : 0.0, opt->A_max > 0 ? opt->A_max : INFINITY);
      continue;
    }
    pts->x[pts->n] = A;
    pts->y[pts->n] = QA;
    pts->n++;
  }
  return SF_OK;
}

static sf_status fit_flow_law(sf_fit_law law, const sf_table *t, const sf_fit_options *opt,
                              sf_fit_result *res, sf_error *err) {
  static const char *const names34[] = {"c_D", "c_W"};
  static const char *const names32[] = {"c_D"};
  static const char *const names33[] = {"c_W"};
  const char *eq = law == SF_LAW_3_2   ? "Q_A = c_D A^1.5"
                   : law == SF_LAW_3_3 ? "Q_A = c_W A"
                                       : "Q_A = c_D A^1.5 / sqrt(1 + (c_D/c_W)^2 A)";
  set_law(res, law, eq, opt->size_correction ? "ln(Q_A / (G_D G_W))" : "ln Q_A");
  points pts = {0};
  sf_status s = collect_flow(t, opt, sf_fit_law_name(law), &pts, res, err);
  if (s == SF_OK)
    s = check_identifiable(pts.x, pts.n, law == SF_LAW_3_4 ? 2 : 1,
                           law == SF_LAW_3_4 ? names34 : names32, "A", res, err);
  if (s != SF_OK) {
    points_free(&pts);
    return s;
  }
  double *ly = malloc((pts.n ? pts.n : 1) * sizeof *ly);
  if (!ly) {
    points_free(&pts);
    return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  }
  double init[2] = {0, 0}, max_d = 0, max_w = 0, mean_d = 0, mean_w = 0;
  for (size_t i = 0; i < pts.n; i++) {
    ly[i] = log(pts.y[i]);
    max_d = fmax(max_d, pts.y[i] / pow(pts.x[i], 1.5));
    max_w = fmax(max_w, pts.y[i] / pts.x[i]);
    mean_d += (ly[i] - 1.5 * log(pts.x[i])) / (double)pts.n;
    mean_w += (ly[i] - log(pts.x[i])) / (double)pts.n;
  }
  model_data md = {pts.x, NULL, 0};
  sf_fit_problem prob = {0};
  prob.n = pts.n;
  prob.y = ly;
  prob.data = &md;
  prob.initial = init;
  if (law == SF_LAW_3_4) {
    /* Q_A <= c_D A^1.5 and Q_A <= c_W A: the largest ratios bound the constants from below. */
    init[0] = max_d;
    init[1] = max_w;
    prob.p = 2;
    prob.model = model_34;
    prob.names = names34;
  } else if (law == SF_LAW_3_2) {
    init[0] = exp(mean_d);
    prob.p = 1;
    prob.model = model_32;
    prob.names = names32;
  } else {
    init[0] = exp(mean_w);
    prob.p = 1;
    prob.model = model_33;
    prob.names = names33;
  }
  s = sf_fit_solve(&prob, res, err);
  if (s == SF_OK || s == SF_ERR_NOT_CONVERGED) {
    sf_status k = keep_plot_data(res, pts.x, pts.y, pts.n, "A = D/W",
                                 "Q_A = Q / (rho_p phi_b sqrt(g W^5))", true, true, err);
    if (k != SF_OK) s = k;
  }
  free(ly);
  points_free(&pts);
  return s;
}

/* GD / GW: the measured Q over eq. 3.4 (constants of the geometry or the options) and over
 * the other, known, size function; fitted to 1 - alpha exp(-beta x), x = D/d or W/d. */
static sf_status fit_size_law(sf_fit_law law, const sf_table *t, const sf_fit_options *opt,
                              sf_fit_result *res, sf_error *err) {
  bool is_D = law == SF_LAW_GD;
  static const char *const namesD[] = {"alpha_D", "beta_D"};
  static const char *const namesW[] = {"alpha_W", "beta_W"};
  set_law(res, law,
          is_D ? "Q / (Q_3.4 G_W(W/d)) = 1 - alpha_D exp(-beta_D D/d)"
               : "Q / (Q_3.4 G_D(D/d)) = 1 - alpha_W exp(-beta_W W/d)",
          is_D ? "Q / (Q_3.4 G_W)" : "Q / (Q_3.4 G_D)");
  const char *name = sf_fit_law_name(law);
  const double *D, *W, *d, *Q;
  sf_status s;
  if ((s = need(t, COL_D, name, &D, err)) != SF_OK) return s;
  if ((s = need(t, COL_W, name, &W, err)) != SF_OK) return s;
  if ((s = need(t, COL_d, name, &d, err)) != SF_OK) return s;
  if ((s = need(t, COL_Q, name, &Q, err)) != SF_OK) return s;
  const double *phi_col = column_any(t, COL_PHI_B), *rho_col = column_any(t, COL_RHO);
  sf_predict_constants k = sf_predict_constants_of(opt->geometry);
  double c_D = opt->c_D > 0 ? opt->c_D : k.c_D, c_W = opt->c_W > 0 ? opt->c_W : k.c_W;
  points pts = {0};
  if ((s = points_alloc(&pts, t->nrows, err)) != SF_OK) {
    points_free(&pts);
    return s;
  }
  for (size_t r = 0; r < t->nrows; r++) {
    double phi = row_or(phi_col, r, opt->phi_b), rho = row_or(rho_col, r, opt->rho_p);
    double law34 = rho * phi * sqrt(opt->g * pow(W[r], 5)) * q34(c_D, c_W, D[r] / W[r]);
    double other = is_D ? saturating(k.alpha_W, k.beta_W, W[r] / d[r])
                        : saturating(k.alpha_D, k.beta_D, D[r] / d[r]);
    double x = (is_D ? D[r] : W[r]) / d[r], y = Q[r] / (law34 * other);
    if (!(isfinite(x) && isfinite(y) && x > 0)) {
      skip_row(res, t, r, "D, W, d or Q is empty, NaN or not positive");
      continue;
    }
    pts.x[pts.n] = x;
    pts.y[pts.n] = y;
    pts.n++;
  }
  double xi, init[2];
  guess_saturating(pts.x, pts.y, pts.n, false, &xi, &init[0], &init[1]);
  plot_axes axes = {is_D ? "D/d" : "W/d", is_D ? "Q / (Q_3.4 G_W)" : "Q / (Q_3.4 G_D)", true,
                    false};
  s = solve_curve(&pts, 2, model_sat, is_D ? namesD : namesW, init, axes, res, err);
  points_free(&pts);
  return s;
}

/* ---- Outlet profiles A3, A4 ------------------------------------------------------------- */

static sf_status fit_profile_law(sf_fit_law law, const sf_table *t, sf_fit_result *res,
                                 sf_error *err) {
  bool is_phi = law == SF_LAW_A3;
  static const char *const names_phi[] = {"phi_mean", "nu_phi"};
  static const char *const names_u[] = {"u_mean", "nu_u"};
  set_law(res, law,
          is_phi ? "phi(y) = phi_mean gamma(nu_phi) (1 - (y/R)^2)^nu_phi"
                 : "u(y) = u_mean gamma(nu_u) (1 - (y/R)^2)^nu_u",
          is_phi ? "phi" : "u");
  const double *s_col, *y_col;
  sf_status s;
  if ((s = need(t, COL_S, sf_fit_law_name(law), &s_col, err)) != SF_OK) return s;
  if ((s = need(t, is_phi ? COL_PHI : COL_U, sf_fit_law_name(law), &y_col, err)) != SF_OK) return s;
  points pts = {0};
  if ((s = points_alloc(&pts, t->nrows, err)) != SF_OK) {
    points_free(&pts);
    return s;
  }
  for (size_t r = 0; r < t->nrows; r++) {
    if (!(isfinite(s_col[r]) && isfinite(y_col[r]) && fabs(s_col[r]) <= 1.0)) {
      skip_row(res, t, r, "%s",
               !isfinite(s_col[r]) || fabs(s_col[r]) > 1.0
                   ? "y_over_R is empty, NaN or outside [-1, 1]"
               : is_phi ? "phi is empty or NaN"
                        : "u is empty or NaN");
      continue;
    }
    pts.x[pts.n] = s_col[r];
    pts.y[pts.n] = y_col[r];
    pts.n++;
  }
  /* A flat profile (the continuum's phi = phi_b on the whole outlet) has nu = 0 exactly:
   * there is nothing to fit, and a least-squares fit would only fit round-off. */
  double lo = INFINITY, hi = -INFINITY;
  for (size_t k = 0; k < pts.n; k++) {
    lo = fmin(lo, pts.y[k]);
    hi = fmax(hi, pts.y[k]);
  }
  if (pts.n > 0 && hi - lo <= 1e-9 * fmax(fabs(hi), fabs(lo))) {
    points_free(&pts);
    return sf_error_set(
        err, SF_ERR_INPUT,
        "%s: the profile is flat (%s = %g at all %zu points): nu = 0, nothing to fit",
        sf_fit_law_name(law), is_phi ? "phi" : "u", hi, pts.n);
  }
  double init[2];
  guess_profile(pts.x, pts.y, pts.n, &init[0], &init[1]);
  plot_axes axes = {"y/R", is_phi ? "phi" : "u (m/s)", false, false};
  s = solve_curve(&pts, 2, model_profile, is_phi ? names_phi : names_u, init, axes, res, err);
  points_free(&pts);
  return s;
}

/* ---- 2D outlet means and flow rate A5-A8 -------------------------------------------------- */

typedef struct {
  sf_fit_law law;
  const char *xi, *alpha; /* parameter names */
  const char *equation, *residual, *ylabel;
} xi_law;

static const xi_law xi_laws[4] = {
    {SF_LAW_A5, "xi_phi", "alpha_phi", "phi_mean / phi_b = xi_phi (1 - alpha_phi exp(-beta D/d))",
     "phi_mean / phi_b", "phi_mean / phi_b"},
    {SF_LAW_A6, "xi_u", "alpha_u", "u_mean / sqrt(g D) = xi_u (1 - alpha_u exp(-beta D/d))",
     "u_mean / sqrt(g D)", "u_mean / sqrt(g D)"},
    {SF_LAW_A7, "xi_v", "alpha_v", "v_mean / sqrt(g D) = xi_v (1 - alpha_v exp(-beta D/d))",
     "v_mean / sqrt(g D)", "v_mean / sqrt(g D)"},
    {SF_LAW_A8, "C_prime", "alpha", "Q / (rho_p phi_b D sqrt(g D)) = C' (1 - alpha exp(-beta D/d))",
     "Q / (rho_p phi_b D sqrt(g D))", "Q_2D / (rho_p phi_b D sqrt(g D))"},
};

/* The normalised points of law k (0..3); false when its columns are absent. */
static bool collect_xi(const sf_table *t, int k, const sf_fit_options *opt, points *pts,
                       sf_fit_result *res) {
  const double *D = column_any(t, COL_D), *d = column_any(t, COL_d);
  const double *phi_b = column_any(t, COL_PHI_B), *rho = column_any(t, COL_RHO);
  const double *col = k == 0   ? column_any(t, COL_PHI_MEAN)
                      : k == 1 ? column_any(t, COL_U_MEAN)
                      : k == 2 ? column_any(t, COL_V_MEAN)
                               : column_any(t, COL_Q);
  if (!D || !d || !col) return false;
  for (size_t r = 0; r < t->nrows; r++) {
    double x = D[r] / d[r], scale;
    double pb = row_or(phi_b, r, opt->phi_b), rp = row_or(rho, r, opt->rho_p);
    if (k == 0)
      scale = pb;
    else if (k == 3)
      scale = rp * pb * D[r] * sqrt(opt->g * D[r]);
    else
      scale = sqrt(opt->g * D[r]);
    double y = col[r] / scale;
    if (!(isfinite(x) && isfinite(y) && x > 0)) {
      skip_row(res, t, r, "D, d or the law's column is empty, NaN or not positive");
      continue;
    }
    pts->x[pts->n] = x;
    pts->y[pts->n] = y;
    pts->group[pts->n] = 0;
    pts->n++;
  }
  return true;
}

static sf_status fit_xi_single(int k, const points *pts, sf_fit_result *res, sf_error *err) {
  const xi_law *L = &xi_laws[k];
  const char *names[3] = {L->xi, L->alpha, "beta"};
  double init[3];
  guess_saturating(pts->x, pts->y, pts->n, true, &init[0], &init[1], &init[2]);
  model_data md = {pts->x, NULL, 1};
  sf_fit_problem prob = {0};
  prob.n = pts->n;
  prob.p = 3;
  prob.y = pts->y;
  prob.model = model_xi;
  prob.data = &md;
  prob.names = names;
  prob.initial = init;
  return sf_fit_solve(&prob, res, err);
}

static sf_status fit_xi_laws(sf_fit_law law, const sf_table *t, const sf_fit_options *opt,
                             sf_fit_result *results, int max_results, int *nresults,
                             sf_error *err) {
  int first = law == SF_LAW_A5_A8 ? 0 : (int)(law - SF_LAW_A5);
  int last = law == SF_LAW_A5_A8 ? 3 : first;
  points pts[4] = {{0}};
  int present[4], npresent = 0;
  sf_status s = SF_OK;
  /* A law whose own fit stops without converging (SF_ERR_NOT_CONVERGED, result filled) does
   * not end the loop: the other laws and the joint fit are still made, and the status says
   * whether the returned results converged. (Stopping there left A6-A8 and the joint fit
   * undone whenever A5 alone did not converge: the table1-discrete-2d-quick sweep of
   * 2026-12-12, where A5 alone drifts to beta -> 0 on D/d = 6, 8, 10 only.) */
  bool unconverged = false;
  char first_failure[600] = "";
  for (int k = first; k <= last && s == SF_OK; k++) {
    s = points_alloc(&pts[k], t->nrows, err);
    sf_fit_result skips; /* the skipped rows, before set_law clears the result */
    memset(&skips, 0, sizeof skips);
    if (s == SF_OK && collect_xi(t, k, opt, &pts[k], &skips)) {
      if (npresent >= max_results) {
        s = sf_error_set(err, SF_ERR_INPUT, "room for %d results only", max_results);
        break;
      }
      sf_fit_result *res = &results[npresent];
      const xi_law *L = &xi_laws[k];
      set_law(res, L->law, L->equation, L->residual);
      res->skipped = skips.skipped;
      memcpy(res->skipped_rows, skips.skipped_rows, sizeof res->skipped_rows);
      present[npresent++] = k;
      s = fit_xi_single(k, &pts[k], res, err);
      if (s == SF_OK || s == SF_ERR_NOT_CONVERGED) {
        if (s == SF_ERR_NOT_CONVERGED && !unconverged && err)
          snprintf(first_failure, sizeof first_failure, "%s%s%.500s",
                   law == SF_LAW_A5_A8 ? sf_fit_law_name(L->law) : "",
                   law == SF_LAW_A5_A8 ? ": " : "", err->message);
        if (s == SF_ERR_NOT_CONVERGED) unconverged = true;
        s = keep_plot_data(res, pts[k].x, pts[k].y, pts[k].n, "D/d", L->ylabel, false, false, err);
      }
    }
  }
  *nresults = npresent;
  if (s == SF_OK && npresent == 0)
    s = sf_error_set(
        err, SF_ERR_INPUT,
        "%s: law %s needs the columns D and d and at least one of phi_mean (A5), u_mean (A6), "
        "v_mean (A7), Q (A8)",
        t->origin, sf_fit_law_name(law));
  if (s == SF_OK && law == SF_LAW_A5_A8 && opt->shared_beta && npresent >= 2) {
    /* Joint fit, each law weighted by 1/s_k from its own fit. */
    size_t ntotal = 0;
    for (int j = 0; j < npresent; j++) ntotal += pts[present[j]].n;
    points all = {0};
    double *weight = malloc(ntotal * sizeof *weight);
    s = points_alloc(&all, ntotal, err);
    if (s == SF_OK && !weight) s = sf_error_set(err, SF_ERR_NOMEM, "out of memory");
    double init[SF_FIT_MAX_PARAMS], beta_guess = 0;
    char name_store[SF_FIT_MAX_PARAMS][24];
    const char *names[SF_FIT_MAX_PARAMS];
    for (int j = 0; s == SF_OK && j < npresent; j++) {
      const points *p = &pts[present[j]];
      const sf_fit_result *single = &results[j];
      double sd = sqrt(single->chi2 / (double)(p->n - 3));
      double floor = 1e-12 * (fabs(single->value[0]) + 1e-300);
      if (!(sd > floor)) sd = floor;
      for (size_t i = 0; i < p->n; i++) {
        all.x[all.n] = p->x[i];
        all.y[all.n] = p->y[i];
        all.group[all.n] = j;
        weight[all.n] = 1.0 / sd;
        all.n++;
      }
      init[2 * j] = single->value[0];
      init[2 * j + 1] = single->value[1];
      beta_guess += single->value[2] / npresent;
      snprintf(name_store[2 * j], sizeof name_store[0], "%s", xi_laws[present[j]].xi);
      snprintf(name_store[2 * j + 1], sizeof name_store[0], "%s", xi_laws[present[j]].alpha);
    }
    if (s == SF_OK) {
      int p = 2 * npresent + 1;
      init[p - 1] = beta_guess;
      snprintf(name_store[p - 1], sizeof name_store[0], "beta");
      for (int j = 0; j < p; j++) names[j] = name_store[j];
      model_data md = {all.x, all.group, npresent};
      sf_fit_problem prob = {0};
      prob.n = all.n;
      prob.p = (size_t)p;
      prob.y = all.y;
      prob.weight = weight;
      prob.model = model_xi;
      prob.data = &md;
      prob.names = names;
      prob.initial = init;
      sf_fit_result joint;
      memset(&joint, 0, sizeof joint);
      s = sf_fit_solve(&prob, &joint, err);
      /* the results are now the joint fit's: its convergence is theirs (a single fit that
       * stopped early only gave the weight 1/s_k, its residual where it stopped) */
      unconverged = s == SF_ERR_NOT_CONVERGED;
      if (unconverged && err)
        snprintf(first_failure, sizeof first_failure, "joint fit: %.500s", err->message);
      if (s == SF_OK || s == SF_ERR_NOT_CONVERGED) {
        s = SF_OK;
        for (int j = 0; j < npresent; j++) {
          sf_fit_result *res = &results[j];
          const points *pk = &pts[present[j]];
          int idx[3] = {2 * j, 2 * j + 1, p - 1};
          double sse = 0, sst = 0, mean = 0;
          for (int q = 0; q < 3; q++) {
            res->value[q] = joint.value[idx[q]];
            res->std_error[q] = joint.std_error[idx[q]];
          }
          for (size_t i = 0; i < pk->n; i++) mean += pk->y[i] / (double)pk->n;
          for (size_t i = 0; i < pk->n; i++) {
            double r =
                pk->y[i] - res->value[0] * saturating(res->value[1], res->value[2], pk->x[i]);
            sse += r * r;
            sst += (pk->y[i] - mean) * (pk->y[i] - mean);
          }
          res->chi2 = sse;
          res->rms_residual = sqrt(sse / (double)pk->n);
          res->r2 = sst > 0 ? 1.0 - sse / sst : 1.0;
          res->converged = joint.converged;
          res->iterations = joint.iterations;
          snprintf(res->message, sizeof res->message, "joint fit of %d laws with one beta: %.100s",
                   npresent, joint.message);
        }
      }
    }
    free(weight);
    points_free(&all);
  }
  for (int k = 0; k < 4; k++) points_free(&pts[k]);
  if (s == SF_OK && unconverged)
    s = sf_error_set(err, SF_ERR_NOT_CONVERGED, "%.700s",
                     first_failure[0] ? first_failure : "a fit did not converge");
  return s;
}

/* ---- 3.8 and 3.10 ------------------------------------------------------------------------- */

static sf_status fit_38(const sf_table *t, const sf_fit_options *opt, sf_fit_result *res,
                        sf_error *err) {
  static const char *const names[] = {"c_U"};
  set_law(res, SF_LAW_3_8, "U_0 = c_U sqrt(g D)", "U_0 (m/s)");
  const double *D, *U;
  sf_status s;
  if ((s = need(t, COL_D, "3.8", &D, err)) != SF_OK) return s;
  if ((s = need(t, COL_U0, "3.8", &U, err)) != SF_OK) return s;
  points pts = {0};
  if ((s = points_alloc(&pts, t->nrows, err)) != SF_OK) {
    points_free(&pts);
    return s;
  }
  double sxy = 0, sxx = 0;
  for (size_t r = 0; r < t->nrows; r++) {
    double x = sqrt(opt->g * D[r]);
    if (!(isfinite(x) && isfinite(U[r]))) {
      skip_row(res, t, r, "%s",
               !isfinite(x) ? "D is empty, NaN or negative" : "U_0 is empty or NaN");
      continue;
    }
    pts.x[pts.n] = x;
    pts.y[pts.n] = U[r];
    sxy += x * U[r];
    sxx += x * x;
    pts.n++;
  }
  double init[1] = {sxx > 0 ? sxy / sxx : 1.0};
  plot_axes axes = {"sqrt(g D) (m/s)", "U_0 (m/s)", false, false};
  s = solve_curve(&pts, 1, model_38, names, init, axes, res, err);
  points_free(&pts);
  return s;
}

static sf_status fit_310(const sf_table *t, const sf_fit_options *opt, sf_fit_result *res,
                         sf_error *err) {
  static const char *const names[] = {"gamma_1", "gamma_2"};
  set_law(res, SF_LAW_3_10, "sin(theta) = sqrt(gamma_1 / (1 + gamma_2 A))", "sin(theta)");
  const double *A = column_any(t, COL_A), *D = column_any(t, COL_D), *W = column_any(t, COL_W);
  if (!A && !(D && W))
    return sf_error_set(err, SF_ERR_INPUT, "%s: law 3.10 needs a column A, or the columns D and W",
                        t->origin);
  const double *th_deg = column_any(t, COL_THETA_DEG), *th_rad = column_any(t, COL_THETA_RAD);
  if (!th_deg && !th_rad)
    return sf_error_set(
        err, SF_ERR_INPUT,
        "%s: law 3.10 needs the angle of the central streamline from the vertical: a "
        "column theta_deg (or theta_center_deg, theta: degrees) or theta_rad",
        t->origin);
  points pts = {0};
  sf_status s = points_alloc(&pts, t->nrows, err);
  if (s != SF_OK) {
    points_free(&pts);
    return s;
  }
  /* Linearised start: 1/sin^2 = 1/gamma_1 + (gamma_2/gamma_1) A. */
  double sx = 0, sy = 0, sxx = 0, sxy = 0, smax = 0;
  for (size_t r = 0; r < t->nrows; r++) {
    double a = A ? A[r] : D[r] / W[r];
    double theta = th_rad ? th_rad[r] : th_deg[r] * 3.14159265358979323846 / 180.0;
    double sn = sin(theta);
    bool in_filter = (opt->A_min <= 0 || a >= opt->A_min) && (opt->A_max <= 0 || a <= opt->A_max);
    if (!(isfinite(a) && a >= 0)) {
      skip_row(res, t, r, "A (or D/W) is empty, NaN or negative");
      continue;
    }
    if (!(isfinite(sn) && sn > 0)) {
      skip_row(res, t, r, "theta is empty, NaN or gives sin(theta) <= 0");
      continue;
    }
    if (!in_filter) {
      skip_row(res, t, r, "A = %g is outside the A filter [%g, %g]", a,
               opt->A_min > 0 ? opt->A_min : 0.0, opt->A_max > 0 ? opt->A_max : INFINITY);
      continue;
    }
    pts.x[pts.n] = a;
    pts.y[pts.n] = sn;
    double q = 1.0 / (sn * sn);
    sx += a;
    sy += q;
    sxx += a * a;
    sxy += a * q;
    smax = fmax(smax, sn);
    pts.n++;
  }
  double nn = (double)pts.n, det = nn * sxx - sx * sx;
  double a0 = det != 0 ? (sxx * sy - sx * sxy) / det : 0,
         b0 = det != 0 ? (nn * sxy - sx * sy) / det : 0;
  double init[2] = {smax * smax, 1.0};
  if (a0 > 0 && b0 > 0) {
    init[0] = 1.0 / a0;
    init[1] = b0 / a0;
  }
  plot_axes axes = {"A = D/W", "sin(theta)", true, false};
  s = solve_curve(&pts, 2, model_310, names, init, axes, res, err);
  points_free(&pts);
  return s;
}

/* ---- Dispatch ------------------------------------------------------------------------------- */

sf_status sf_fit_law_table(sf_fit_law law, const sf_table *table, const sf_fit_options *opt,
                           sf_fit_result *results, int max_results, int *nresults, sf_error *err) {
  SF_ASSERT(table && opt && results && nresults && max_results >= 1);
  *nresults = 0;
  sf_status s;
  switch (law) {
    case SF_LAW_3_2:
    case SF_LAW_3_3:
    case SF_LAW_3_4:
      s = fit_flow_law(law, table, opt, results, err);
      break;
    case SF_LAW_GD:
    case SF_LAW_GW:
      s = fit_size_law(law, table, opt, results, err);
      break;
    case SF_LAW_A3:
    case SF_LAW_A4:
      s = fit_profile_law(law, table, results, err);
      break;
    case SF_LAW_A5:
    case SF_LAW_A6:
    case SF_LAW_A7:
    case SF_LAW_A8:
    case SF_LAW_A5_A8:
      return fit_xi_laws(law, table, opt, results, max_results, nresults, err);
    case SF_LAW_3_8:
      s = fit_38(table, opt, results, err);
      break;
    case SF_LAW_3_10:
      s = fit_310(table, opt, results, err);
      break;
    default:
      return sf_error_set(err, SF_ERR_INPUT, "unknown law %d", (int)law);
  }
  *nresults = results[0].x ? 1 : 0;
  return s;
}
