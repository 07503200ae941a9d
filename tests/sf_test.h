/* sf_test.h — the small test harness shared by every test executable.
 *
 * A test is `static void name(sf_test *t)`; checks record failures with file and line
 * and go on (a test reports all its failures at once). main() lists the tests:
 *
 *   int main(int argc, char **argv) {
 *     static const sf_test_entry tests[] = {SF_TEST_ENTRY(parses_units), ...};
 *     return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
 *   }
 *
 * `exe NAME` runs one test. The last line is "N passed, N failed". Comparisons of
 * floating-point values always take a tolerance. */
#ifndef SF_TEST_H
#define SF_TEST_H

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "siloflow/init.h"

typedef struct sf_test {
  const char *name;
  int failures;
} sf_test;

typedef struct sf_test_entry {
  const char *name;
  void (*fn)(sf_test *t);
} sf_test_entry;

#define SF_TEST_ENTRY(fn) \
  { #fn, fn }

static inline void sf_test_fail(sf_test *t, const char *file, int line, const char *what) {
  t->failures++;
  fprintf(stderr, "  %s:%d: %s: check failed: %s\n", file, line, t->name, what);
}

#define SF_CHECK(t, cond)                                      \
  do {                                                         \
    if (!(cond)) sf_test_fail((t), __FILE__, __LINE__, #cond); \
  } while (0)

/* |a - b| <= tol (absolute). */
#define SF_CHECK_CLOSE(t, a, b, tol)                                                            \
  do {                                                                                          \
    double sf_a_ = (a), sf_b_ = (b), sf_tol_ = (tol);                                           \
    if (!(fabs(sf_a_ - sf_b_) <= sf_tol_)) {                                                    \
      char sf_msg_[256];                                                                        \
      snprintf(sf_msg_, sizeof sf_msg_, "%s = %.10g, %s = %.10g, |diff| = %.3g > tol %.3g", #a, \
               sf_a_, #b, sf_b_, fabs(sf_a_ - sf_b_), sf_tol_);                                 \
      sf_test_fail((t), __FILE__, __LINE__, sf_msg_);                                           \
    }                                                                                           \
  } while (0)

/* |a - b| <= rtol |b| (relative to the expected value b). */
#define SF_CHECK_REL(t, a, b, rtol)                                                           \
  do {                                                                                        \
    double sf_a_ = (a), sf_b_ = (b), sf_rtol_ = (rtol);                                       \
    if (!(fabs(sf_a_ - sf_b_) <= sf_rtol_ * fabs(sf_b_))) {                                   \
      char sf_msg_[256];                                                                      \
      snprintf(sf_msg_, sizeof sf_msg_, "%s = %.10g, %s = %.10g, rel diff = %.3g > %.3g", #a, \
               sf_a_, #b, sf_b_, fabs(sf_a_ - sf_b_) / fabs(sf_b_), sf_rtol_);                \
      sf_test_fail((t), __FILE__, __LINE__, sf_msg_);                                         \
    }                                                                                         \
  } while (0)

#define SF_CHECK_INT(t, a, b)                                                                   \
  do {                                                                                          \
    long long sf_a_ = (long long)(a), sf_b_ = (long long)(b);                                   \
    if (sf_a_ != sf_b_) {                                                                       \
      char sf_msg_[256];                                                                        \
      snprintf(sf_msg_, sizeof sf_msg_, "%s = %lld, expected %s = %lld", #a, sf_a_, #b, sf_b_); \
      sf_test_fail((t), __FILE__, __LINE__, sf_msg_);                                           \
    }                                                                                           \
  } while (0)

static inline int sf_test_run(int argc, char **argv, const sf_test_entry *tests, size_t n) {
  sf_init();
  int passed = 0, failed = 0;
  for (size_t i = 0; i < n; i++) {
    if (argc > 1 && strcmp(argv[1], tests[i].name) != 0) continue;
    sf_test t = {tests[i].name, 0};
    tests[i].fn(&t);
    if (t.failures == 0) {
      passed++;
      printf("ok      %s\n", tests[i].name);
    } else {
      failed++;
      printf("FAILED  %s (%d checks)\n", tests[i].name, t.failures);
    }
    fflush(stdout);
  }
  printf("%d passed, %d failed\n", passed, failed);
  return (failed == 0 && passed > 0) ? 0 : 1;
}

#endif
