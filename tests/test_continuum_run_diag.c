/* test_continuum_run_diag.c — the run diagnostics of diagnostics.h on synthetic data:
 * window averages accumulated by intervals and combined after the fact, outlet profiles
 * (rebinning, interpolation, means, flow angle) and the volume balance.
 *
 * Expected values are exact (hand-computed or an independent direct sum over the steps):
 * the operations are finite sums of products, so the tolerances are a few ulps of the
 * magnitudes involved (1e-13 relative), not discretisation errors. */
#include <math.h>
#include <stdlib.h>

#include "sf_test.h"
#include "siloflow/diagnostics.h"
#include "siloflow/rng.h"

/* Steps of irregular length over [0, 10], value v(t_mid) = 3 + sin(t_mid) per step and a
 * second component 2 v: the accumulator's window mean must equal the direct time average
 * of the piecewise-constant signal over the span of the intervals it combined. */
static void window_mean_matches_direct_average(sf_test *t) {
  sf_window_acc *acc = NULL;
  sf_error err;
  SF_CHECK(t, sf_window_acc_create(&acc, 10, 0.0, 10.0, 2, &err) == SF_OK);
  if (!acc) return;
  enum { NSTEPS = 997 };
  double ts[NSTEPS + 1], vs[NSTEPS];
  ts[0] = 0;
  for (int s = 0; s < NSTEPS; s++) ts[s + 1] = ts[s] + 10.0 / NSTEPS * (0.5 + (s % 7) / 6.0);
  double scale = 10.0 / ts[NSTEPS];
  for (int s = 0; s <= NSTEPS; s++) ts[s] *= scale;
  ts[NSTEPS] = 10.0;
  for (int s = 0; s < NSTEPS; s++) {
    vs[s] = 3 + sin(0.5 * (ts[s] + ts[s + 1]));
    double val[2] = {vs[s], 2 * vs[s]};
    sf_window_acc_add(acc, ts[s], ts[s + 1], val);
  }
  double mean[2], a = 0, b = 0;
  /* Midpoints 2.5 ... 7.5 lie in [2.3, 7.6]: intervals [2, 8]. */
  SF_CHECK(t, sf_window_acc_mean(acc, 2.3, 7.6, mean, &a, &b));
  SF_CHECK_CLOSE(t, a, 2.0, 1e-13);
  SF_CHECK_CLOSE(t, b, 8.0, 1e-13);
  double direct = 0;
  for (int s = 0; s < NSTEPS; s++) {
    double w = fmin(ts[s + 1], 8.0) - fmax(ts[s], 2.0);
    if (w > 0) direct += vs[s] * w;
  }
  direct /= 6.0;
  SF_CHECK_REL(t, mean[0], direct, 1e-13);
  SF_CHECK_REL(t, mean[1], 2 * direct, 1e-13);
  /* Every step's time is covered exactly once. */
  double covered = 0;
  for (int k = 0; k < 10; k++) covered += acc->covered[k];
  SF_CHECK_CLOSE(t, covered, 10.0, 1e-12);
  /* A window that holds no interval midpoint gives no mean. */
  SF_CHECK(t, !sf_window_acc_mean(acc, 3.6, 4.4, mean, NULL, NULL));
  sf_window_acc_destroy(&acc);
  SF_CHECK(t, acc == NULL);
}

/* Values constant over each interval (steps aligned or not) give that constant exactly. */
static void window_mean_of_interval_constants(sf_test *t) {
  sf_window_acc *acc = NULL;
  sf_error err;
  SF_CHECK(t, sf_window_acc_create(&acc, 4, 1.0, 3.0, 1, &err) == SF_OK);
  if (!acc) return;
  /* Intervals of 0.5: value k + 1 in interval k, steps of 0.125 (dyadic: exact sums). */
  for (int s = 0; s < 16; s++) {
    double ta = 1.0 + 0.125 * s, v = (double)(s / 4 + 1);
    sf_window_acc_add(acc, ta, ta + 0.125, &v);
  }
  double mean = 0;
  SF_CHECK(t, sf_window_acc_mean(acc, 2.0, 3.0, &mean, NULL, NULL));
  SF_CHECK_CLOSE(t, mean, 3.5, 1e-15);
  /* One step straddling two intervals is split by overlap; contributions outside are dropped. */
  sf_window_acc *b = NULL;
  SF_CHECK(t, sf_window_acc_create(&b, 2, 0.0, 2.0, 1, &err) == SF_OK);
  if (b) {
    double v = 4;
    sf_window_acc_add(b, -1.0, 1.5, &v);
    SF_CHECK_CLOSE(t, b->covered[0], 1.0, 1e-15);
    SF_CHECK_CLOSE(t, b->covered[1], 0.5, 1e-15);
    SF_CHECK_CLOSE(t, b->sums[1], 2.0, 1e-15);
  }
  sf_window_acc_destroy(&b);
  sf_window_acc_destroy(&acc);
  SF_CHECK(t, sf_window_acc_create(&acc, 0, 0.0, 1.0, 1, &err) == SF_ERR_INPUT);
}

/* Rebinning a piecewise-constant profile: hand-computed overlaps. */
static void profile_rebin_exact(sf_test *t) {
  const double v[4] = {1, 3, 5, 7}; /* faces [0,1], [1,2], [2,3], [3,4] */
  double out[4];
  sf_profile_rebin(v, 4, 0.0, 1.0, 0.5, 2.5, 2, out); /* bins [0.5,1.5], [1.5,2.5] */
  SF_CHECK_CLOSE(t, out[0], 2.0, 1e-15);
  SF_CHECK_CLOSE(t, out[1], 4.0, 1e-15);
  sf_profile_rebin(v, 4, 0.0, 1.0, 0.25, 1.25, 1, out); /* 0.75 * 1 + 0.25 * 3 */
  SF_CHECK_CLOSE(t, out[0], 1.5, 1e-15);
  sf_profile_rebin(v, 4, 0.0, 1.0, 0.0, 4.0, 4, out); /* identity */
  for (int k = 0; k < 4; k++) SF_CHECK_CLOSE(t, out[k], v[k], 1e-15);
  sf_profile_rebin(v, 4, 0.0, 1.0, 5.0, 6.0, 1, out); /* outside: no data */
  SF_CHECK(t, isnan(out[0]));
  /* 3 bins over 4 faces with an offset origin (y_first = 0.1): bin [0.1, 1.4333]. */
  sf_profile_rebin(v, 4, 0.1, 1.0, 0.1, 4.1, 3, out);
  double w = 4.0 / 3.0;
  SF_CHECK_CLOSE(t, out[0], (1 * 1.0 + 3 * (w - 1)) / w, 1e-14);
  SF_CHECK_CLOSE(t, out[2], (5 * (w - 1) + 7 * 1.0) / w, 1e-14);
}

/* A linear profile sampled at face centres is recovered exactly by the interpolation and
 * its mean over whole faces is the value at the middle. */
static void profile_interpolate_and_mean(sf_test *t) {
  double v[8];
  double y_first = 0.3, h = 0.05;
  for (int k = 0; k < 8; k++) v[k] = 2 - 4 * (y_first + (k + 0.5) * h);
  for (double y = y_first + 0.5 * h; y <= y_first + 7.5 * h; y += 0.013)
    SF_CHECK_CLOSE(t, sf_profile_interpolate(v, 8, y_first, h, y), 2 - 4 * y, 1e-13);
  SF_CHECK_CLOSE(t, sf_profile_interpolate(v, 8, y_first, h, 0.0), v[0], 0);
  SF_CHECK_CLOSE(t, sf_profile_interpolate(v, 8, y_first, h, 9.0), v[7], 0);
  SF_CHECK_CLOSE(t, sf_profile_mean(v, 8, y_first, h, y_first, y_first + 8 * h),
                 2 - 4 * (y_first + 4 * h), 1e-13);
  SF_CHECK_CLOSE(t, sf_flow_angle_from_vertical_deg(1, -1), 45, 1e-12);
  SF_CHECK_CLOSE(t, sf_flow_angle_from_vertical_deg(0, -2), 0, 1e-12);
  SF_CHECK_CLOSE(t, sf_flow_angle_from_vertical_deg(3, 0), 90, 1e-12);
  SF_CHECK_CLOSE(t, sf_flow_angle_from_vertical_deg(1, 1), 135, 1e-12);
}

/* A discharge whose steps conserve volume exactly balances to round-off; a leak of 1e-6 of
 * the content in one step shows up as a drift of 1e-6. */
static void balance_tracks_drift(sf_test *t) {
  sf_balance b;
  double inside = 2.0;
  sf_balance_init(&b, inside);
  sf_rng *rng = sf_rng_create(7);
  SF_CHECK(t, rng != NULL);
  if (!rng) return;
  for (int s = 0; s < 1000; s++) {
    double out = 1e-3 * sf_rng_uniform(rng), top = 1e-5 * sf_rng_uniform(rng), dil = 1e-17;
    inside = inside - out - top + dil;
    sf_balance_update(&b, inside, out, out + top, dil);
  }
  sf_rng_destroy(&rng);
  /* 1000 additions of O(1e-3) to O(1) sums: round-off about 1000 * 2^-53 ~ 1e-13. */
  SF_CHECK(t, b.max_drift < 1e-12);
  SF_CHECK(t, b.out_orifice > 0.4 && b.out_orifice < 0.6);
  double before = b.max_drift;
  inside -= 2e-6; /* lost without passing through a boundary */
  double rel = sf_balance_update(&b, inside, 0, 0, 0);
  SF_CHECK_REL(t, rel, -1e-6, 1e-6);
  SF_CHECK_REL(t, b.max_drift, 1e-6, 1e-6);
  SF_CHECK(t, b.max_drift > before);
}

int main(int argc, char **argv) {
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(window_mean_matches_direct_average),
      SF_TEST_ENTRY(window_mean_of_interval_constants), SF_TEST_ENTRY(profile_rebin_exact),
      SF_TEST_ENTRY(profile_interpolate_and_mean), SF_TEST_ENTRY(balance_tracks_drift)};
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
