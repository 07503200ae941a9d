/* fit.h — non-linear least-squares fits of the scaling laws of docs/model.md §4.
 *
 * Two layers. sf_fit_solve is a generic driver around GSL's gsl_multifit_nlinear
 * (trust region, Levenberg–Marquardt steps, finite-difference Jacobian): it minimises
 * sum_i [w_i (y_i - f(params; i))]^2 and reports the parameters with standard errors
 * sqrt(C_jj chi2/(n-p)) (C = (J^T J)^{-1}, chi2 the minimum), the rms residual
 * sqrt(chi2/n), R^2 = 1 - chi2 / sum w_i^2 (y_i - ybar)^2 and the convergence status.
 *
 * sf_fit_law applies one law to a table (table.h): it picks the columns, forms the
 * law's collapsed quantities, starts from a data-driven initial guess and calls the
 * driver. Each law's formulation (what is fitted, in which residual) is listed in
 * docs/fit.md; the short version:
 *
 *   3.2   ln Q_A = ln(c_D A^{3/2})                        params c_D
 *   3.3   ln Q_A = ln(c_W A)                              params c_W
 *   3.4   ln Q_A = ln(c_D A^{3/2} / sqrt(1+(c_D/c_W)^2 A)) params c_D, c_W
 *   GD    Q / (Q_3.4 G_W) = 1 - alpha_D exp(-beta_D D/d)   params alpha_D, beta_D
 *   GW    Q / (Q_3.4 G_D) = 1 - alpha_W exp(-beta_W W/d)   params alpha_W, beta_W
 *   A3    phi(y) = phi_mean gamma(nu_phi) (1-(y/R)^2)^nu_phi   params phi_mean, nu_phi
 *   A4    u(y)   = u_mean gamma(nu_u) (1-(y/R)^2)^nu_u         params u_mean, nu_u
 *   A5-A8 phi_mean/phi_b, u_mean/sqrt(gD), v_mean/sqrt(gD), Q/(rho_p phi_b D sqrt(gD))
 *         = xi_k (1 - alpha_k exp(-beta D/d)), one beta shared (default) or one per law
 *   3.8   U_0 = c_U sqrt(g D)                             params c_U
 *   3.10  sin(theta) = sqrt(gamma_1 / (1 + gamma_2 A))    params gamma_1, gamma_2
 *
 * Rows with a NaN in a column a law needs are skipped (and counted). */
#ifndef SILOFLOW_FIT_H
#define SILOFLOW_FIT_H

#include <stdbool.h>
#include <stddef.h>

#include "siloflow/predict.h"
#include "siloflow/status.h"
#include "siloflow/table.h"

#define SF_FIT_MAX_PARAMS 9

typedef enum {
  SF_LAW_3_2,
  SF_LAW_3_3,
  SF_LAW_3_4,
  SF_LAW_GD,
  SF_LAW_GW,
  SF_LAW_A3,
  SF_LAW_A4,
  SF_LAW_A5,
  SF_LAW_A6,
  SF_LAW_A7,
  SF_LAW_A8,
  SF_LAW_A5_A8, /* the four together (a request; results carry A5..A8) */
  SF_LAW_3_8,
  SF_LAW_3_10,
  SF_LAW_COUNT
} sf_fit_law;

typedef struct sf_fit_result {
  sf_fit_law law;
  char law_name[8];   /* "3.4", "A3", ... */
  char equation[128]; /* the law as fitted, in words */
  char residual[64];  /* the quantity whose residuals are minimised ("ln Q_A") */
  int nparams;
  char names[SF_FIT_MAX_PARAMS][24];
  double value[SF_FIT_MAX_PARAMS];
  double std_error[SF_FIT_MAX_PARAMS];
  size_t n;               /* data points used */
  size_t skipped;         /* rows skipped for NaN or out-of-filter values */
  char skipped_rows[400]; /* the skipped rows by line, with the reason ("line 4: D = -0.01 is
                           * not positive; ..."), "" when none; cut with "..." when long */
  double chi2;            /* sum of squared (weighted) residuals at the minimum */
  double rms_residual;    /* sqrt(sum r_i^2 / n), unweighted, in the residual's quantity */
  double r2;              /* coefficient of determination in the residual's quantity */
  bool converged;
  int iterations;
  char message[160]; /* how the solver stopped */
  /* The data in the law's collapsed coordinates, for plots (owned, see release). */
  double *x, *y;
  size_t npoints;
  char xlabel[64], ylabel[64];
  bool logx, logy;
} sf_fit_result;

/* ---- Generic driver ----------------------------------------------------------------- */

/* The model value for observation i, in the same quantity as y[i]. */
typedef double (*sf_fit_model_fn)(const double *params, size_t i, const void *data);

typedef struct sf_fit_problem {
  size_t n, p;          /* observations, parameters (p <= SF_FIT_MAX_PARAMS, n > p) */
  const double *y;      /* n observations */
  const double *weight; /* n weights w_i (1/sigma_i), or NULL for all 1 */
  sf_fit_model_fn model;
  const void *data;         /* passed to model */
  const char *const *names; /* p parameter names */
  const double *initial;    /* p starting values */
  int max_iterations;       /* 0: 500 */
} sf_fit_problem;

/* Below this R^2 a fitted law does not describe its data: its constants are reported with a
 * warning (docs/fit.md, "Trust"). */
#define SF_FIT_R2_WARN 0.9

/* Fits; res gets the parameters and statistics (not the plot data). SF_ERR_INPUT for
 * too few points, SF_ERR_NOT_CONVERGED (res still filled, converged = false) when the
 * solver stops without meeting its tolerances, SF_ERR_NUMERIC for a singular Jacobian or
 * non-finite values. */
sf_status sf_fit_solve(const sf_fit_problem *prob, sf_fit_result *res, sf_error *err);

/* ---- Laws ------------------------------------------------------------------------------ */

typedef struct sf_fit_options {
  double g;               /* gravity, m/s^2 (9.81) */
  double phi_b;           /* used when the table has no phi_b column (0.6) */
  double rho_p;           /* used when the table has no rho_p column, kg/m^3 (2500) */
  sf_silo_shape geometry; /* constants for the size correction and for GD/GW (rect) */
  bool size_correction;   /* 3.2-3.4 with a d column: fit Q_A / (G_D G_W) (false) */
  double c_D, c_W;        /* GD/GW: the 3.4 constants (0: the geometry's table values) */
  bool shared_beta;       /* A5-A8: one beta for the four laws (true) */
  double A_min, A_max;    /* 3.2-3.4, 3.10: use only rows with A in [A_min, A_max] (0: no bound) */
} sf_fit_options;

sf_fit_options sf_fit_default_options(void);
/* "3.4" -> SF_LAW_3_4 etc.; false if unknown. */
bool sf_fit_law_parse(const char *text, sf_fit_law *law);
const char *sf_fit_law_name(sf_fit_law law);
/* Fits `law` to the table; *nresults gets how many results were written into results[]:
 * 1, or for SF_LAW_A5_A8 one per law A5..A8 whose columns exist (fitted together, with
 * one beta when opt->shared_beta). A single A5..A8 law has its own beta. Release each
 * result (also after an error: results already written own their plot data). */
sf_status sf_fit_law_table(sf_fit_law law, const sf_table *table, const sf_fit_options *opt,
                           sf_fit_result *results, int max_results, int *nresults, sf_error *err);
/* The fitted curve at x, in the collapsed coordinates of res (the plot's y). */
double sf_fit_curve(const sf_fit_result *res, double x);
/* The value of the named parameter, NaN if the result has none. */
double sf_fit_param(const sf_fit_result *res, const char *name);
/* gamma(nu) = (2/sqrt(pi)) Gamma(nu+3/2)/Gamma(nu+1): the normalisation of (1-s^2)^nu on [-1, 1].
 */
double sf_fit_profile_gamma(double nu);
/* Frees the plot data of res. */
void sf_fit_result_release(sf_fit_result *res);

#endif
