/* diag_profile.c — profiles on the orifice line (diagnostics.h): exact overlap-weighted
 * averages of a piecewise-constant face profile over bins, linear interpolation between face
 * centres, and the mean over an interval.
 *
 * A face profile is the finite-volume picture of the values on a line: face k of side h
 * holds the average over [y_first + k h, y_first + (k + 1) h]. Averaging it over a bin
 * [c, e] is sum_k value_k |face_k ∩ [c, e]| / sum_k |face_k ∩ [c, e]|, exact for that
 * picture; point values (the orifice centre) are the second-order linear interpolation
 * between face centres. */
#include <math.h>

#include "siloflow/diagnostics.h"

static double overlap(double a, double b, double c, double e) {
  double w = fmin(b, e) - fmax(a, c);
  return w > 0 ? w : 0;
}

static double weighted_mean(const double *values, int n, double y_first, double h, double a,
                            double b) {
  double sum = 0, weight = 0;
  int k0 = (int)floor((a - y_first) / h);
  if (k0 < 0) k0 = 0;
  for (int k = k0; k < n; k++) {
    double lo = y_first + k * h;
    if (lo >= b) break;
    double w = overlap(lo, lo + h, a, b);
    if (w > 0) {
      sum += values[k] * w;
      weight += w;
    }
  }
  return weight > 0 ? sum / weight : NAN;
}

void sf_profile_rebin(const double *values, int n, double y_first, double h, double a, double b,
                      int nbins, double *out) {
  double width = (b - a) / nbins;
  for (int m = 0; m < nbins; m++) {
    double lo = a + m * width, hi = m == nbins - 1 ? b : a + (m + 1) * width;
    out[m] = weighted_mean(values, n, y_first, h, lo, hi);
  }
}

double sf_profile_interpolate(const double *values, int n, double y_first, double h, double y) {
  if (n <= 0) return NAN;
  double s = (y - y_first) / h - 0.5; /* position in face-centre units */
  if (s <= 0) return values[0];
  if (s >= n - 1) return values[n - 1];
  int k = (int)floor(s);
  double w = s - k;
  return (1 - w) * values[k] + w * values[k + 1];
}

double sf_profile_mean(const double *values, int n, double y_first, double h, double a, double b) {
  return weighted_mean(values, n, y_first, h, a, b);
}

double sf_flow_angle_from_vertical_deg(double u, double v) {
  return atan2(u, -v) * (180.0 / 3.14159265358979323846);
}
