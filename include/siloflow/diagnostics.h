/* diagnostics.h — solver-agnostic run diagnostics: time averages over a window that is only
 * known at the end of the run, outlet profiles on the orifice line, and the volume balance.
 *
 * Window averages. The steady window of a discharge is found from the data after the run
 * (steady.h), but the profiles and fields to average over it must be accumulated while the
 * run goes on. An sf_window_acc therefore keeps, for each of `intervals` equal intervals of
 * [t0, t1], the time integral of a vector of `width` values (the sum of value * dt over the
 * steps, a step's piecewise-constant value split exactly between the intervals it overlaps)
 * and the time covered. At the end the intervals whose midpoint lies in the window are
 * combined: mean = sum of integrals / sum of covered times. The window actually used
 * therefore differs from the requested one by at most half an interval at each end.
 *
 * Outlet profiles. The values on the orifice line are piecewise constant over the n faces
 * (cells) of side h that the opening spans, face k covering [y_first + k h, y_first + (k+1) h].
 * sf_profile_rebin averages such a profile exactly over nbins equal bins of [a, b] (overlap
 * weighted), sf_profile_interpolate interpolates it linearly between face centres, and
 * sf_profile_mean integrates it over [a, b].
 *
 * Volume balance. In a discharging silo the material inside plus everything that left must
 * equal the initial content: inside(t) + out(t) - dilation(t) = inside(0), where out is the
 * cumulative volume that left through every boundary and dilation the cumulative VOF
 * dilation term (vof.h; round-off for a divergence-free velocity). sf_balance tracks the
 * cumulative sums and the largest relative imbalance |inside + out - dilation - inside0| /
 * inside0 seen so far.
 *
 * Units: whatever the caller uses (the continuum driver passes dimensionless solver values);
 * times in the unit of t, integrals in value * time. Nothing here prints. */
#ifndef SILOFLOW_DIAGNOSTICS_H
#define SILOFLOW_DIAGNOSTICS_H

#include <stdbool.h>
#include <stddef.h>

#include "siloflow/status.h"

/* ---- Window averages by intervals ---- */

typedef struct sf_window_acc {
  int intervals;   /* number of equal intervals of [t0, t1] */
  double t0, t1;   /* time span, time unit; contributions outside it are dropped */
  size_t width;    /* values per interval */
  double *sums;    /* intervals * width: time integral of each value per interval */
  double *covered; /* intervals: time covered by contributions in each interval */
} sf_window_acc;

/* Allocates the accumulator (zeroed). Errors: SF_ERR_INPUT (intervals < 1, width 0,
 * t1 <= t0), SF_ERR_NOMEM. */
sf_status sf_window_acc_create(sf_window_acc **out, int intervals, double t0, double t1,
                               size_t width, sf_error *err);
/* Frees and sets *acc to NULL; safe with NULL. */
void sf_window_acc_destroy(sf_window_acc **acc);
/* Bytes of memory that an accumulator of these sizes needs (to choose `intervals`). */
size_t sf_window_acc_bytes(int intervals, size_t width);
/* Adds the values (width of them), constant over [ta, tb] (ta <= tb, time unit): each
 * interval overlapping [ta, tb] receives values * overlap length. Allocates nothing. */
void sf_window_acc_add(sf_window_acc *acc, double ta, double tb, const double *values);
/* The mean over the intervals whose midpoint lies in [t_start, t_end] (mean[width]).
 * *used_start, *used_end (may be NULL) receive the span of the intervals combined.
 * Returns false (mean untouched) when no interval with covered time > 0 qualifies. */
bool sf_window_acc_mean(const sf_window_acc *acc, double t_start, double t_end, double *mean,
                        double *used_start, double *used_end);

/* ---- Profiles on a line of faces ---- */

/* Averages the piecewise-constant profile values[n] (face k covers [y_first + k h,
 * y_first + (k + 1) h]) over nbins equal bins of [a, b] (a < b, lengths): out[nbins].
 * A bin that no face overlaps gets NaN. */
void sf_profile_rebin(const double *values, int n, double y_first, double h, double a, double b,
                      int nbins, double *out);
/* Linear interpolation between face centres y_first + (k + 1/2) h at y; constant beyond
 * the first and last centre. */
double sf_profile_interpolate(const double *values, int n, double y_first, double h, double y);
/* Mean of the piecewise-constant profile over [a, b] (the part covered by faces); NaN when
 * no face overlaps [a, b]. */
double sf_profile_mean(const double *values, int n, double y_first, double h, double a, double b);
/* Angle from the vertical, degrees, of a flow (u, v) leaving through a right-hand wall:
 * atan2(u, -v): 0 straight down, 90 horizontal outward, > 90 rising. */
double sf_flow_angle_from_vertical_deg(double u, double v);

/* ---- Volume balance ---- */

typedef struct sf_balance {
  double inside0;        /* content at the start */
  double out_orifice;    /* cumulative outflow through the orifice */
  double out_boundary;   /* cumulative outflow through every boundary */
  double dilation;       /* cumulative VOF dilation term */
  double last_imbalance; /* inside + out_boundary - dilation - inside0 of the last update */
  double max_drift;      /* largest |imbalance| / inside0 so far (absolute if inside0 == 0) */
} sf_balance;

/* Starts the balance with the initial content inside0. */
void sf_balance_init(sf_balance *b, double inside0);
/* Adds one step (the volumes of the step) and checks it against the content after it;
 * returns the relative imbalance of this step. */
double sf_balance_update(sf_balance *b, double inside, double out_orifice_step,
                         double out_boundary_step, double dilation_step);

#endif
