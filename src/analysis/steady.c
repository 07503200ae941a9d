/* steady.c — the steady discharge window of a cumulative outflow series, its mean rate
 * and the batch-means standard error.
 *
 * Rule (docs/analysis.md): candidate windows [t_a, t_b] have their ends on a grid of
 * G + 1 equally spaced times over the series (G = min(200, n - 1)) and span at least
 * min_fraction of it. A window is split into `batches` batches of equal duration; the
 * rate of each batch and of the whole window is the least-squares slope of outflow(t)
 * over its samples. The window is steady when
 *   (a) the window rate R exceeds min_rate (and 0),
 *   (b) every batch rate r_b satisfies |r_b - R| <= tolerance R, and
 *   (c) the linear trend of the batch rates changes the rate by at most tolerance R
 *       over the window (a slow, steady acceleration or decay is not steady flow), and
 *   (d) the rates over the first and the last quarter of a batch satisfy
 *       |r_edge - R| <= 2 tolerance R. A batch average hides a start-up ramp inside the
 *       first batch; a quarter batch does not. Its noise is about twice a batch's
 *       (sqrt(4)), hence the factor 2: pure noise is rejected no more often than by (b).
 * The steady window is the longest such window (ties: the smallest largest deviation).
 * The reported rate is R over it and its standard error is the batch-means estimate
 * std(r_b)/sqrt(nb) (std with nb - 1 in the denominator), which is consistent when the
 * fluctuations of the rate decorrelate within a batch duration.
 *
 * Slopes come from prefix sums of t, m, t^2, t m (times and values shifted by their first
 * sample to limit cancellation), so each slope costs O(1) after O(n) set-up. */
#include "siloflow/steady.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

sf_steady_options sf_steady_default_options(void) {
  sf_steady_options o;
  o.batches = 10;
  o.tolerance = 0.15;
  o.min_fraction = 0.2;
  o.min_rate = 0.0;
  return o;
}

typedef struct {
  const double *t;
  size_t n;
  double *st, *sm, *stt, *stm; /* prefix sums, n + 1 each */
} series;

/* Least-squares slope over samples [i0, i1); NAN with fewer than 2 samples. */
static double slope(const series *s, size_t i0, size_t i1) {
  if (i1 < i0 + 2) return NAN;
  double k = (double)(i1 - i0);
  double st = s->st[i1] - s->st[i0], sm = s->sm[i1] - s->sm[i0];
  double stt = s->stt[i1] - s->stt[i0], stm = s->stm[i1] - s->stm[i0];
  double var = stt - st * st / k, cov = stm - st * sm / k;
  return var > 0 ? cov / var : NAN;
}

/* First index with t[i] >= time. */
static size_t lower_index(const series *s, double time) {
  size_t lo = 0, hi = s->n;
  while (lo < hi) {
    size_t mid = lo + (hi - lo) / 2;
    if (s->t[mid] < time)
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo;
}

typedef struct {
  bool valid;
  bool no_flow;
  double rate, max_dev, stderr_rate;
  size_t i0, i1;
} window_eval;

static window_eval evaluate(const series *s, double ta, double tb, const sf_steady_options *o,
                            double *rates) {
  window_eval w = {0};
  int nb = o->batches;
  w.i0 = lower_index(s, ta);
  w.i1 = lower_index(s, tb);
  while (w.i1 < s->n && s->t[w.i1] <= tb) w.i1++; /* include the sample at tb */
  w.rate = slope(s, w.i0, w.i1);
  if (!isfinite(w.rate)) return w;
  if (!(w.rate > o->min_rate && w.rate > 0)) {
    w.no_flow = true;
    return w;
  }
  double h = (tb - ta) / nb;
  double sum = 0, sum2 = 0, sxt = 0, sxx = 0;
  for (int b = 0; b < nb; b++) {
    size_t j0 = lower_index(s, ta + b * h);
    size_t j1 = b == nb - 1 ? w.i1 : lower_index(s, ta + (b + 1) * h);
    double r = slope(s, j0, j1);
    if (!isfinite(r)) return w;
    rates[b] = r;
    sum += r;
    double dev = fabs(r - w.rate) / w.rate;
    if (dev > w.max_dev) w.max_dev = dev;
  }
  double mean = sum / nb;
  for (int b = 0; b < nb; b++) {
    double c = b - 0.5 * (nb - 1); /* batch centre, in batch widths, centred */
    sum2 += (rates[b] - mean) * (rates[b] - mean);
    sxt += c * (rates[b] - mean);
    sxx += c * c;
  }
  double trend = sxt / sxx * nb; /* change of the fitted rate over the window */
  w.stderr_rate = sqrt(sum2 / (nb - 1)) / sqrt((double)nb);
  w.valid = w.max_dev <= o->tolerance && fabs(trend) <= o->tolerance * w.rate;
  if (w.valid) {
    double r_first = slope(s, w.i0, lower_index(s, ta + 0.25 * h));
    double r_last = slope(s, lower_index(s, tb - 0.25 * h), w.i1);
    /* Too few samples in a quarter batch: the criterion cannot be evaluated, keep (b). */
    if (isfinite(r_first) && fabs(r_first - w.rate) > 2 * o->tolerance * w.rate) w.valid = false;
    if (isfinite(r_last) && fabs(r_last - w.rate) > 2 * o->tolerance * w.rate) w.valid = false;
  }
  return w;
}

sf_status sf_steady_window(const double *t, const double *outflow, size_t n,
                           const sf_steady_options *opt, sf_steady_result *res, sf_error *err) {
  sf_steady_options o = opt ? *opt : sf_steady_default_options();
  memset(res, 0, sizeof *res);
  res->t_start = res->t_end = res->rate = res->rate_stderr = NAN;
  if (n < 2)
    return sf_error_set(err, SF_ERR_INPUT, "steady window: %zu samples, need at least 2", n);
  if (o.batches < 2 || o.batches > 1000)
    return sf_error_set(err, SF_ERR_INPUT, "steady window: batches = %d, accepted 2..1000",
                        o.batches);
  if (!(o.tolerance > 0 && o.tolerance < 1))
    return sf_error_set(err, SF_ERR_INPUT, "steady window: tolerance = %g, accepted (0, 1)",
                        o.tolerance);
  if (!(o.min_fraction > 0 && o.min_fraction <= 1))
    return sf_error_set(err, SF_ERR_INPUT, "steady window: min_fraction = %g, accepted (0, 1]",
                        o.min_fraction);
  for (size_t i = 0; i < n; i++) {
    if (!isfinite(t[i]) || !isfinite(outflow[i]))
      return sf_error_set(err, SF_ERR_INPUT, "steady window: sample %zu is not finite", i);
    if (i > 0 && !(t[i] > t[i - 1]))
      return sf_error_set(err, SF_ERR_INPUT,
                          "steady window: times must increase (sample %zu: %g after %g)", i, t[i],
                          t[i - 1]);
  }
  res->batches = o.batches;
  if (n < (size_t)(2 * o.batches)) {
    snprintf(res->reason, sizeof res->reason, "too few samples (%zu) for %d batches of at least 2",
             n, o.batches);
    return SF_OK;
  }

  series s = {t, n, NULL, NULL, NULL, NULL};
  double *buf = malloc((4 * (n + 1) + (size_t)o.batches) * sizeof *buf);
  if (!buf) return sf_error_set(err, SF_ERR_NOMEM, "steady window: out of memory");
  s.st = buf;
  s.sm = buf + (n + 1);
  s.stt = buf + 2 * (n + 1);
  s.stm = buf + 3 * (n + 1);
  double *rates = buf + 4 * (n + 1);
  s.st[0] = s.sm[0] = s.stt[0] = s.stm[0] = 0;
  for (size_t i = 0; i < n; i++) {
    double ti = t[i] - t[0], mi = outflow[i] - outflow[0];
    s.st[i + 1] = s.st[i] + ti;
    s.sm[i + 1] = s.sm[i] + mi;
    s.stt[i + 1] = s.stt[i] + ti * ti;
    s.stm[i + 1] = s.stm[i] + ti * mi;
  }
  /* Slopes are invariant under the shifts; lower_index searches the original times. */
  double T = t[n - 1] - t[0];
  int G = n - 1 < 200 ? (int)(n - 1) : 200;
  int min_span = (int)ceil(o.min_fraction * G - 1e-9);
  if (min_span < 1) min_span = 1;
  window_eval best = {0};
  int best_span = -1;
  bool any_flow = false;
  for (int a = 0; a + min_span <= G; a++) {
    for (int b = G; b >= a + min_span; b--) {
      if (b - a < best_span) break; /* shorter than the best found: cannot win */
      double ta = t[0] + T * a / G, tb = b == G ? t[n - 1] : t[0] + T * b / G;
      window_eval w = evaluate(&s, ta, tb, &o, rates);
      if (!w.no_flow && isfinite(w.rate)) any_flow = true;
      if (!w.valid) continue;
      if (b - a > best_span || w.max_dev < best.max_dev) {
        best = w;
        best_span = b - a;
      }
    }
  }
  if (best_span >= 0) {
    res->found = true;
    res->t_start = t[best.i0];
    res->t_end = t[best.i1 - 1];
    res->rate = best.rate;
    res->rate_stderr = best.stderr_rate;
  } else if (!any_flow) {
    snprintf(res->reason, sizeof res->reason,
             "no flow: the outflow does not grow faster than min_rate = %g", o.min_rate);
  } else {
    /* Distinguish a discharge that is still speeding up at the end from an unsteady one. */
    size_t i60 = lower_index(&s, t[0] + 0.6 * T), i80 = lower_index(&s, t[0] + 0.8 * T);
    double before = slope(&s, i60, i80), last = slope(&s, i80, n);
    if (isfinite(before) && isfinite(last) && last > (1 + o.tolerance) * fmax(before, 0.0))
      snprintf(res->reason, sizeof res->reason,
               "still accelerating at the end: the rate over the last 20%% of the series is %.3g, "
               "%.0f%% above the 20%% before",
               last, before > 0 ? 100 * (last / before - 1) : INFINITY);
    else
      snprintf(res->reason, sizeof res->reason,
               "the rate never stays within %.0f%% of its mean over %.0f%% of the series",
               100 * o.tolerance, 100 * o.min_fraction);
  }
  free(buf);
  return SF_OK;
}
