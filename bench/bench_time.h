/* bench_time.h — the wall clock and the min / median of repeated timings for the benchmark
 * programs (not part of the library). */
#ifndef SILOFLOW_BENCH_TIME_H
#define SILOFLOW_BENCH_TIME_H

#include <stdlib.h>
#include <time.h>

/* Monotonic wall clock, s (needs _POSIX_C_SOURCE >= 199309L before the first include). */
static inline double bench_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* CPU seconds of this process, all its threads. */
static inline double bench_cpu_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static inline int bench_compare_doubles(const void *a, const void *b) {
  const double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

/* Sorts the n > 0 times and returns their minimum; *median gets the median (the upper one for
 * an even n). */
static inline double bench_min_median(double *times, int n, double *median) {
  qsort(times, (size_t)n, sizeof *times, bench_compare_doubles);
  *median = times[n / 2];
  return times[0];
}

#endif
