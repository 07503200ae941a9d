/* vof_exact.c — exact areas and volumes of disks and spheres in boxes, for the VOF tests;
 * independent of the module's PLIC code. */
#include "vof_exact.h"

#include <math.h>
#include <stdbool.h>
#include <stdlib.h>

/* Antiderivative of sqrt(r^2 - x^2) on [-r, r]. */
static double chord_primitive(double x, double r) {
  double s = sqrt(fmax(r * r - x * x, 0.0));
  double q = fmax(-1.0, fmin(1.0, x / r));
  return 0.5 * (x * s + r * r * asin(q));
}

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

/* Area of the disk (cx, cy, r) inside the rectangle [x0, x1] x [y0, y1], exact to round-off. */
double disk_rect_area(double cx, double cy, double r, double x0, double x1, double y0, double y1) {
  x0 -= cx;
  x1 -= cx;
  y0 -= cy;
  y1 -= cy;
  double a = fmax(x0, -r), b = fmin(x1, r);
  if (a >= b || y0 >= r || y1 <= -r) return 0.0;
  /* Break points: where the circle crosses y = y0 or y = y1. */
  double pts[6];
  int n = 0;
  pts[n++] = a;
  pts[n++] = b;
  double ys[2] = {y0, y1};
  for (int k = 0; k < 2; k++)
    if (fabs(ys[k]) < r) {
      double xb = sqrt(r * r - ys[k] * ys[k]);
      if (xb > a && xb < b) pts[n++] = xb;
      if (-xb > a && -xb < b) pts[n++] = -xb;
    }
  qsort(pts, (size_t)n, sizeof pts[0], cmp_double);
  double area = 0.0;
  for (int k = 0; k + 1 < n; k++) {
    double p = pts[k], q = pts[k + 1];
    if (q <= p) continue;
    double m = 0.5 * (p + q), s = sqrt(r * r - m * m);
    bool upper_is_circle = s<y1, lower_is_circle = -s> y0;
    double up = upper_is_circle ? s : y1, lo = lower_is_circle ? -s : y0;
    if (up <= lo) continue;
    double chord = chord_primitive(q, r) - chord_primitive(p, r);
    area += (upper_is_circle ? chord : y1 * (q - p)) - (lower_is_circle ? -chord : y0 * (q - p));
  }
  return area;
}

/* Gauss-Legendre nodes and weights on [0, 1], n points (Newton on P_n from Chebyshev guesses). */
#define GL_N 16
static void gauss_legendre(double x[GL_N], double w[GL_N]) {
  const double pi = 3.14159265358979323846;
  for (int i = 0; i < GL_N; i++) {
    double z = cos(pi * (i + 0.75) / (GL_N + 0.5)), dp = 1.0;
    for (int it = 0; it < 100; it++) {
      double p0 = 1.0, p1 = z;
      for (int k = 2; k <= GL_N; k++) {
        double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = GL_N * (z * p1 - p0) / (z * z - 1.0);
      double dz = p1 / dp;
      z -= dz;
      if (fabs(dz) < 1e-16) break;
    }
    x[i] = 0.5 * (1.0 - z);
    w[i] = 1.0 / ((1.0 - z * z) * dp * dp) * 2.0 * 0.5;
  }
}

/* Cross-section area at x of the ball inside the box. */
static double section(const double c[3], double r, const double lo[3], const double hi[3],
                      double x) {
  double q = r * r - (x - c[0]) * (x - c[0]);
  if (q <= 0) return 0.0;
  return disk_rect_area(c[1], c[2], sqrt(q), lo[1], hi[1], lo[2], hi[2]);
}

double ball_box_volume(const double c[3], double r, const double lo[3], const double hi[3]) {
  double a = fmax(lo[0], c[0] - r), b = fmin(hi[0], c[0] + r);
  if (a >= b) return 0.0;
  /* Break points: x where the section's radius equals the distance from (cy, cz) to an edge
   * line or a corner of the rectangle. */
  double pts[2 + 2 * 8];
  int n = 0;
  pts[n++] = a;
  pts[n++] = b;
  double dy[2] = {lo[1] - c[1], hi[1] - c[1]}, dz[2] = {lo[2] - c[2], hi[2] - c[2]};
  double dist[8];
  int nd = 0;
  for (int k = 0; k < 2; k++) {
    dist[nd++] = fabs(dy[k]);
    dist[nd++] = fabs(dz[k]);
  }
  for (int k = 0; k < 2; k++)
    for (int l = 0; l < 2; l++) dist[nd++] = hypot(dy[k], dz[l]);
  for (int k = 0; k < nd; k++)
    if (dist[k] < r) {
      double xb = sqrt(r * r - dist[k] * dist[k]);
      for (int sgn = -1; sgn <= 1; sgn += 2) {
        double x = c[0] + sgn * xb;
        if (x > a && x < b) pts[n++] = x;
      }
    }
  qsort(pts, (size_t)n, sizeof pts[0], cmp_double);
  double gx[GL_N], gw[GL_N];
  gauss_legendre(gx, gw);
  double vol = 0.0;
  for (int k = 0; k + 1 < n; k++) {
    double p = pts[k], q = pts[k + 1];
    if (q <= p) continue;
    double m = 0.5 * (p + q), L = m - p;
    /* [p, m] by x = p + L t^2 and [m, q] by x = q - L t^2, dx = 2 L t dt. */
    for (int i = 0; i < GL_N; i++) {
      double t = gx[i], jac = 2.0 * L * t * gw[i];
      vol += jac * (section(c, r, lo, hi, p + L * t * t) + section(c, r, lo, hi, q - L * t * t));
    }
  }
  return vol;
}

double cube_plane_volume(const double m[3], double alpha) {
  long double sum = 0.0L;
  for (int v = 0; v < 8; v++) {
    int bits = (v & 1) + ((v >> 1) & 1) + ((v >> 2) & 1);
    long double s = (long double)alpha - (long double)m[0] * (v & 1) -
                    (long double)m[1] * ((v >> 1) & 1) - (long double)m[2] * ((v >> 2) & 1);
    if (s > 0) sum += (bits % 2 ? -1.0L : 1.0L) * s * s * s;
  }
  return (double)(sum / (6.0L * m[0] * m[1] * m[2]));
}
