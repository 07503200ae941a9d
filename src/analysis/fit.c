/* fit.c — the generic non-linear least-squares driver on GSL's gsl_multifit_nlinear.
 *
 * Minimises chi2(p) = sum_i [w_i (y_i - f_i(p))]^2 with the trust-region method and
 * Levenberg–Marquardt steps (gsl_multifit_nlinear_trust, default parameters, geodesic
 * acceleration off), Jacobian by GSL's forward finite differences. At the minimum the
 * covariance of the parameters is estimated as C = (J^T J)^{-1} s^2 with the residual
 * variance s^2 = chi2/(n - p) (the usual estimate when the noise level is unknown);
 * standard errors are sqrt(C_jj). R^2 = 1 - chi2 / sum_i w_i^2 (y_i - ybar_w)^2. */
#include "siloflow/fit.h"

#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

typedef struct {
  const sf_fit_problem *prob;
} fit_context;

static int residuals(const gsl_vector *x, void *data, gsl_vector *f) {
  fit_context *c = data;
  const sf_fit_problem *p = c->prob;
  double params[SF_FIT_MAX_PARAMS];
  for (size_t j = 0; j < p->p; j++) params[j] = gsl_vector_get(x, j);
  for (size_t i = 0; i < p->n; i++) {
    double w = p->weight ? p->weight[i] : 1.0;
    double r = w * (p->y[i] - p->model(params, i, p->data));
    if (!isfinite(r))
      r = 1e150; /* pushes the trust region away from where the model is undefined */
    gsl_vector_set(f, i, r);
  }
  return GSL_SUCCESS;
}

sf_status sf_fit_solve(const sf_fit_problem *prob, sf_fit_result *res, sf_error *err) {
  size_t n = prob->n, p = prob->p;
  if (p < 1 || p > SF_FIT_MAX_PARAMS)
    return sf_error_set(err, SF_ERR_INPUT, "a fit needs 1 to %d parameters, not %zu",
                        SF_FIT_MAX_PARAMS, p);
  if (n <= p)
    return sf_error_set(err, SF_ERR_INPUT,
                        "%zu data points are too few to fit %zu parameters (need at least %zu)", n,
                        p, p + 1);
  res->nparams = (int)p;
  for (size_t j = 0; j < p; j++)
    snprintf(res->names[j], sizeof res->names[j], "%s", prob->names[j]);
  res->n = n;

  fit_context ctx = {prob};
  gsl_multifit_nlinear_fdf fdf = {0};
  fdf.f = residuals;
  fdf.df = NULL; /* finite differences */
  fdf.fvv = NULL;
  fdf.n = n;
  fdf.p = p;
  fdf.params = &ctx;
  gsl_multifit_nlinear_parameters fparams = gsl_multifit_nlinear_default_parameters();
  gsl_multifit_nlinear_workspace *w =
      gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &fparams, n, p);
  gsl_matrix *covar = gsl_matrix_alloc(p, p);
  gsl_vector *x0 = gsl_vector_alloc(p);
  if (!w || !covar || !x0) {
    if (w) gsl_multifit_nlinear_free(w);
    if (covar) gsl_matrix_free(covar);
    if (x0) gsl_vector_free(x0);
    return sf_error_set(err, SF_ERR_NOMEM, "out of memory for a %zu x %zu fit", n, p);
  }
  for (size_t j = 0; j < p; j++) gsl_vector_set(x0, j, prob->initial[j]);
  sf_status s = SF_OK;
  int info = 0;
  int gs = gsl_multifit_nlinear_init(x0, &fdf, w);
  if (gs == GSL_SUCCESS) {
    int maxiter = prob->max_iterations > 0 ? prob->max_iterations : 500;
    gs = gsl_multifit_nlinear_driver((size_t)maxiter, 1e-12, 1e-12, 0.0, NULL, NULL, &info, w);
  }
  res->iterations = (int)gsl_multifit_nlinear_niter(w);
  const gsl_vector *xf = gsl_multifit_nlinear_position(w);
  const gsl_vector *f = gsl_multifit_nlinear_residual(w);
  double chi2 = 0.0;
  gsl_blas_ddot(f, f, &chi2);
  res->chi2 = chi2;
  for (size_t j = 0; j < p; j++) res->value[j] = gsl_vector_get(xf, j);
  /* Covariance from the Jacobian at the minimum, scaled by the residual variance. */
  gsl_multifit_nlinear_covar(gsl_multifit_nlinear_jac(w), 0.0, covar);
  double s2 = chi2 / (double)(n - p);
  bool finite = isfinite(chi2);
  int undetermined = -1; /* GSL zeroes the covariance of columns it finds linearly dependent */
  for (size_t j = 0; j < p; j++) {
    double c = gsl_matrix_get(covar, j, j);
    res->std_error[j] = sqrt(c * s2);
    finite = finite && isfinite(res->value[j]) && isfinite(res->std_error[j]);
    if (!(c > 0) && undetermined < 0) undetermined = (int)j;
  }
  /* R^2 and the unweighted rms in the residual's quantity. */
  double ybar = 0.0, wsum = 0.0;
  for (size_t i = 0; i < n; i++) {
    double wi = prob->weight ? prob->weight[i] : 1.0;
    ybar += wi * wi * prob->y[i];
    wsum += wi * wi;
  }
  ybar /= wsum;
  double sst = 0.0, ss_plain = 0.0;
  for (size_t i = 0; i < n; i++) {
    double wi = prob->weight ? prob->weight[i] : 1.0;
    sst += wi * wi * (prob->y[i] - ybar) * (prob->y[i] - ybar);
    double r = prob->y[i] - prob->model(res->value, i, prob->data);
    ss_plain += r * r;
  }
  res->rms_residual = sqrt(ss_plain / (double)n);
  res->r2 = sst > 0 ? 1.0 - chi2 / sst : (chi2 == 0 ? 1.0 : 0.0);

  /* GSL reports "no progress" as GSL_EMAXITER when no step from the start reduces chi2,
   * which is also what happens when the start is already the minimum (linear laws
   * started from their closed-form solution). Accept it when the scaled gradient
   * max_j |(J^T f)_j| max(|x_j|, 1) / max(chi2/2, 1) is below 1e-8, GSL's own gtol test. */
  bool stationary = false;
  if (gs != GSL_SUCCESS && finite) {
    gsl_vector *grad = gsl_vector_alloc(p);
    if (grad) {
      gsl_blas_dgemv(CblasTrans, 1.0, gsl_multifit_nlinear_jac(w), f, 0.0, grad);
      double gmax = 0.0;
      for (size_t j = 0; j < p; j++)
        gmax = fmax(gmax, fabs(gsl_vector_get(grad, j)) * fmax(fabs(gsl_vector_get(xf, j)), 1.0));
      stationary = gmax <= 1e-8 * fmax(0.5 * chi2, 1.0);
      gsl_vector_free(grad);
    }
  }
  if (undetermined >= 0 && finite && chi2 > 0) {
    res->converged = false;
    snprintf(res->message, sizeof res->message,
             "parameter %s is not determined by the data (singular Jacobian at the minimum)",
             prob->names[undetermined]);
    s = sf_error_set(err, SF_ERR_NUMERIC, "fit: %s", res->message);
  } else if ((gs == GSL_SUCCESS || stationary) && finite) {
    res->converged = true;
    snprintf(res->message, sizeof res->message, "converged in %d iterations (%s)", res->iterations,
             stationary  ? "no further progress at a stationary point"
             : info == 1 ? "small step"
                         : "small gradient");
  } else {
    res->converged = false;
    snprintf(res->message, sizeof res->message, "did not converge: %s after %d iterations%s",
             gsl_strerror(gs), res->iterations, finite ? "" : " (non-finite parameters or errors)");
    s = sf_error_set(err, finite ? SF_ERR_NOT_CONVERGED : SF_ERR_NUMERIC, "fit %s", res->message);
  }
  gsl_vector_free(x0);
  gsl_matrix_free(covar);
  gsl_multifit_nlinear_free(w);
  return s;
}
