/* test_steady.c — the steady-window rule on synthetic outflow series with known answers. */
#include <stdlib.h>

#include "sf_test.h"
#include "siloflow/rng.h"
#include "siloflow/steady.h"

/* Rate R (t/2)^2 for t < 2 (creep, then acceleration), R on [2, 8], then a linear decay
 * to 0.2 R at t = 10 (the column runs low); outflow is its exact integral. */
static double creep_plateau_decay(double t, double R) {
  if (t < 2) return R * t * t * t / 12.0;
  double m2 = R * 8.0 / 12.0;
  if (t < 8) return m2 + R * (t - 2);
  double m8 = m2 + 6 * R, s = t - 8;
  return m8 + R * (s - 0.2 * s * s);
}

static void creep_plateau_decay_window(sf_test *t) {
  enum { N = 2001 };
  double *tt = malloc(N * sizeof *tt), *m = malloc(N * sizeof *m);
  for (int i = 0; i < N; i++) {
    tt[i] = 10.0 * i / (N - 1);
    m[i] = creep_plateau_decay(tt[i], 3.0);
  }
  sf_steady_options o = sf_steady_default_options();
  sf_steady_result r;
  sf_error err;
  SF_CHECK_INT(t, sf_steady_window(tt, m, N, &o, &r, &err), SF_OK);
  SF_CHECK(t, r.found);
  /* Where the rule can put the ends: an end batch (a tenth of the ~7 s window, 0.7 s) may
   * deviate by up to 15 %. The creep rate R (t/2)^2 averages 0.85 R over a 0.7 s batch
   * that starts at t = 1.52, the decay R (1 - 0.4 (t - 8)) over one that ends at 8.75, so
   * the window cannot reach beyond about [1.5, 8.75] (grid step 0.05); the trend condition
   * (c) may keep it shorter, not by more than the transitions: start in [1.4, 2.0], end in
   * [8.0, 8.8]. */
  SF_CHECK(t, r.t_start >= 1.4 && r.t_start <= 2.0);
  SF_CHECK(t, r.t_end >= 8.0 && r.t_end <= 8.8);
  /* The least-squares slope weights the rate with the kernel 6 s (1 - s) (s the position
   * in the window), so end batches deviating by <= 15 % bias it by at most
   * 0.15 x 2 x 0.028 = 0.8 %: tolerance 1 %. */
  SF_CHECK_REL(t, r.rate, 3.0, 0.01);
  SF_CHECK(t, r.rate_stderr > 0 && r.rate_stderr < 0.05 * r.rate);
  SF_CHECK_INT(t, r.batches, 10);
  fprintf(stderr, "  window [%.3f, %.3f], rate %.5f +- %.5f\n", r.t_start, r.t_end, r.rate,
          r.rate_stderr);
  free(tt);
  free(m);
}

/* Constant rate R = 2 with rate fluctuations: outflow increments R dt + sigma sqrt(dt) xi
 * (a random walk around R t, like counting grains that leave in bursts), 1000 samples
 * over 10 s. sigma = 0.06: a 1 s batch has rate noise ~ 0.06 sqrt(6/5) = 0.066 = 3.3 % of
 * R, well inside the 15 % tolerance, so the whole series must be one steady window. */
static void constant_rate_noise_batch_means(sf_test *t) {
  enum { N = 1000, SEEDS = 200 };
  const double R = 2.0, sigma = 0.06, dt = 0.01;
  double *tt = malloc(N * sizeof *tt), *m = malloc(N * sizeof *m);
  sf_rng *rng = sf_rng_create(12345);
  sf_steady_options o = sf_steady_default_options();
  int found = 0, within = 0, whole = 0;
  double sum = 0, sum2 = 0, err_sum = 0;
  for (int k = 0; k < SEEDS; k++) {
    m[0] = 0;
    tt[0] = 0;
    for (int i = 1; i < N; i++) {
      tt[i] = i * dt;
      m[i] = m[i - 1] + R * dt + sigma * sqrt(dt) * sf_rng_gaussian(rng, 1.0);
    }
    sf_steady_result r;
    SF_CHECK_INT(t, sf_steady_window(tt, m, N, &o, &r, NULL), SF_OK);
    if (!r.found) continue;
    found++;
    whole += r.t_start == tt[0] && r.t_end == tt[N - 1];
    within += fabs(r.rate - R) <= 3 * r.rate_stderr;
    sum += r.rate;
    sum2 += r.rate * r.rate;
    err_sum += r.rate_stderr;
  }
  sf_rng_destroy(&rng);
  SF_CHECK_INT(t, found, SEEDS);
  SF_CHECK_INT(t, whole, SEEDS); /* a steady series is steady from end to end */
  /* 3 batch-means errors: a t-distribution with 9 degrees of freedom leaves 1.5 % outside,
   * so >= 95 % of the seeds must be within. */
  SF_CHECK(t, within >= 0.95 * SEEDS);
  double mean = sum / found, sd = sqrt((sum2 - found * mean * mean) / (found - 1));
  double mean_err = err_sum / found;
  fprintf(stderr, "  mean rate %.5f, scatter %.5f, mean batch-means error %.5f\n", mean, sd,
          mean_err);
  /* The batch-means error of the slope matches the scatter of the slope for a random walk
   * (both 6/5 sigma^2 / T in variance); E[std] is 0.97 of the true sd for 10 batches and the
   * empirical sd from 200 seeds is uncertain by 5 %: 30 % is a safe bound. */
  SF_CHECK_REL(t, mean_err, sd, 0.3);
  SF_CHECK_CLOSE(t, mean, R, 4 * sd / sqrt((double)found));
  free(tt);
  free(m);
}

static void never_steady_series(sf_test *t) {
  enum { N = 500 };
  double tt[N], m[N];
  for (int i = 0; i < N; i++) {
    tt[i] = 10.0 * i / (N - 1);
    m[i] = exp(tt[i]) - 1; /* still accelerating: the rate grows e-fold per second */
  }
  sf_steady_result r;
  SF_CHECK_INT(t, sf_steady_window(tt, m, N, NULL, &r, NULL), SF_OK);
  SF_CHECK(t, !r.found);
  SF_CHECK(t, isnan(r.rate));
  SF_CHECK(t, strstr(r.reason, "accelerating") != NULL);
  /* A slow exponential (e-folding over the whole series) is not steady either: over any
   * window of 20 % the rate changes by 22 %, more than the tolerance. */
  for (int i = 0; i < N; i++) m[i] = exp(tt[i] / 10.0) - 1;
  SF_CHECK_INT(t, sf_steady_window(tt, m, N, NULL, &r, NULL), SF_OK);
  SF_CHECK(t, !r.found);
  for (int i = 0; i < N; i++) m[i] = 0.0; /* no flow */
  SF_CHECK_INT(t, sf_steady_window(tt, m, N, NULL, &r, NULL), SF_OK);
  SF_CHECK(t, !r.found);
  SF_CHECK(t, strstr(r.reason, "no flow") != NULL);
  SF_CHECK_INT(t, sf_steady_window(tt, m, 10, NULL, &r, NULL), SF_OK);
  SF_CHECK(t, !r.found && strstr(r.reason, "too few") != NULL);
}

static void bad_series_are_errors(sf_test *t) {
  double tt[30], m[30];
  for (int i = 0; i < 30; i++) {
    tt[i] = i;
    m[i] = i;
  }
  tt[7] = tt[6];
  sf_steady_result r;
  sf_error err;
  SF_CHECK_INT(t, sf_steady_window(tt, m, 30, NULL, &r, &err), SF_ERR_INPUT);
  SF_CHECK(t, strstr(err.message, "increase") != NULL);
  tt[7] = 7;
  m[3] = NAN;
  SF_CHECK_INT(t, sf_steady_window(tt, m, 30, NULL, &r, &err), SF_ERR_INPUT);
  m[3] = 3;
  sf_steady_options o = sf_steady_default_options();
  o.batches = 1;
  SF_CHECK_INT(t, sf_steady_window(tt, m, 30, &o, &r, &err), SF_ERR_INPUT);
  SF_CHECK_INT(t, sf_steady_window(tt, m, 1, NULL, &r, &err), SF_ERR_INPUT);
  /* A perfectly linear series: exact rate, zero error. */
  SF_CHECK_INT(t, sf_steady_window(tt, m, 30, NULL, &r, &err), SF_OK);
  SF_CHECK(t, r.found);
  SF_CHECK_CLOSE(t, r.rate, 1.0, 1e-12);
  SF_CHECK_CLOSE(t, r.rate_stderr, 0.0, 1e-12);
}

int main(int argc, char **argv) {
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(creep_plateau_decay_window), SF_TEST_ENTRY(constant_rate_noise_batch_means),
      SF_TEST_ENTRY(never_steady_series), SF_TEST_ENTRY(bad_series_are_errors)};
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
