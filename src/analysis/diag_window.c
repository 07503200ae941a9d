/* diag_window.c — time integrals per interval, combined over a window known only at the
 * end of a run, and the volume balance of a discharge (diagnostics.h).
 *
 * A step of the run holds its values constant over [ta, tb]; the integral of a piecewise-
 * constant function over an interval is the sum of value * overlap, so splitting a step
 * between the intervals it overlaps is exact, and the mean over a union of intervals is
 * sum(integrals) / sum(covered time). Summation is in step order, so two runs that take
 * the same steps accumulate bit-identical sums (what --resume relies on). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "siloflow/diagnostics.h"

size_t sf_window_acc_bytes(int intervals, size_t width) {
  return (size_t)(intervals > 0 ? intervals : 0) * (width + 1) * sizeof(double);
}

sf_status sf_window_acc_create(sf_window_acc **out, int intervals, double t0, double t1,
                               size_t width, sf_error *err) {
  *out = NULL;
  if (intervals < 1 || width == 0 || !(t1 > t0))
    return sf_error_set(
        err, SF_ERR_INPUT,
        "window accumulator: %d intervals of %zu values over [%g, %g]: need intervals >= 1, "
        "width >= 1, t1 > t0",
        intervals, width, t0, t1);
  sf_window_acc *a = calloc(1, sizeof *a);
  if (a) {
    a->sums = calloc((size_t)intervals * width, sizeof(double));
    a->covered = calloc((size_t)intervals, sizeof(double));
  }
  if (!a || !a->sums || !a->covered) {
    sf_window_acc_destroy(&a);
    return sf_error_set(err, SF_ERR_NOMEM, "window accumulator: cannot allocate %zu bytes",
                        sf_window_acc_bytes(intervals, width));
  }
  a->intervals = intervals;
  a->t0 = t0;
  a->t1 = t1;
  a->width = width;
  *out = a;
  return SF_OK;
}

void sf_window_acc_destroy(sf_window_acc **acc) {
  if (!acc || !*acc) return;
  free((*acc)->sums);
  free((*acc)->covered);
  free(*acc);
  *acc = NULL;
}

void sf_window_acc_add(sf_window_acc *acc, double ta, double tb, const double *values) {
  double span = (acc->t1 - acc->t0) / acc->intervals;
  double lo = fmax(ta, acc->t0), hi = fmin(tb, acc->t1);
  if (!(hi > lo)) return;
  int k0 = (int)floor((lo - acc->t0) / span);
  if (k0 < 0) k0 = 0;
  if (k0 >= acc->intervals) k0 = acc->intervals - 1;
  for (int k = k0; k < acc->intervals; k++) {
    double a = acc->t0 + k * span, b = k == acc->intervals - 1 ? acc->t1 : acc->t0 + (k + 1) * span;
    if (a >= hi) break;
    double w = fmin(hi, b) - fmax(lo, a);
    if (!(w > 0)) continue;
    double *row = acc->sums + (size_t)k * acc->width;
    for (size_t c = 0; c < acc->width; c++) row[c] += values[c] * w;
    acc->covered[k] += w;
  }
}

bool sf_window_acc_mean(const sf_window_acc *acc, double t_start, double t_end, double *mean,
                        double *used_start, double *used_end) {
  double span = (acc->t1 - acc->t0) / acc->intervals;
  double total = 0, first = NAN, last = NAN;
  int used = 0;
  for (int k = 0; k < acc->intervals; k++) {
    double mid = acc->t0 + (k + 0.5) * span;
    if (mid < t_start || mid > t_end || !(acc->covered[k] > 0)) continue;
    if (used == 0) first = acc->t0 + k * span;
    last = k == acc->intervals - 1 ? acc->t1 : acc->t0 + (k + 1) * span;
    total += acc->covered[k];
    used++;
  }
  if (used == 0) return false;
  for (size_t c = 0; c < acc->width; c++) mean[c] = 0;
  for (int k = 0; k < acc->intervals; k++) {
    double mid = acc->t0 + (k + 0.5) * span;
    if (mid < t_start || mid > t_end || !(acc->covered[k] > 0)) continue;
    const double *row = acc->sums + (size_t)k * acc->width;
    for (size_t c = 0; c < acc->width; c++) mean[c] += row[c];
  }
  for (size_t c = 0; c < acc->width; c++) mean[c] /= total;
  if (used_start) *used_start = first;
  if (used_end) *used_end = last;
  return true;
}

void sf_balance_init(sf_balance *b, double inside0) {
  memset(b, 0, sizeof *b);
  b->inside0 = inside0;
}

double sf_balance_update(sf_balance *b, double inside, double out_orifice_step,
                         double out_boundary_step, double dilation_step) {
  b->out_orifice += out_orifice_step;
  b->out_boundary += out_boundary_step;
  b->dilation += dilation_step;
  b->last_imbalance = inside + b->out_boundary - b->dilation - b->inside0;
  double scale = b->inside0 != 0 ? fabs(b->inside0) : 1.0;
  double drift = fabs(b->last_imbalance) / scale;
  if (drift > b->max_drift || !isfinite(drift)) b->max_drift = drift;
  return b->last_imbalance / scale;
}
