/* steady.h — the steady discharge window and the mean flow rate with its error.
 *
 * Input: a time series of the cumulative mass (or volume) that has left through the
 * orifice, sampled at increasing times. Output: the window [t_start, t_end] over which
 * the discharge is steady (found from the data by the documented rule in
 * docs/analysis.md), the mean rate over it (slope of the cumulative outflow) and its
 * standard error by batch means. A series that never becomes steady yields
 * found = false and a reason, never a number. */
#ifndef SILOFLOW_STEADY_H
#define SILOFLOW_STEADY_H

#include <stdbool.h>
#include <stddef.h>

#include "siloflow/status.h"

typedef struct sf_steady_options {
  int batches;         /* number of batches for the batch-means error (default 10) */
  double tolerance;    /* max relative deviation of batch rates from the mean (default 0.15) */
  double min_fraction; /* shortest acceptable window as a fraction of the series (default 0.2) */
  double min_rate;     /* rates below this are "no flow" (default 0) */
} sf_steady_options;

typedef struct sf_steady_result {
  bool found;
  double t_start, t_end; /* the window */
  double rate;           /* mean rate over the window (units of the input per second) */
  double rate_stderr;    /* batch-means standard error */
  int batches;           /* batches used */
  char reason[160];      /* when not found: why */
} sf_steady_result;

/* The defaults above. */
sf_steady_options sf_steady_default_options(void);
/* Finds the steady window of outflow(t). n >= 2. */
sf_status sf_steady_window(const double *t, const double *outflow, size_t n,
                           const sf_steady_options *opt, sf_steady_result *res, sf_error *err);

#endif
