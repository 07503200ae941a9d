/* vof_plic.c — the geometry of one cell: exact area and volume under a line or plane and their
 * inverses (Scardovelli & Zaleski 2000, J. Comput. Phys. 164, 228), the MYC normals of
 * Aulisa, Manservisi, Scardovelli & Zaleski (2007, J. Comput. Phys. 225, 2301) in 2D and 3D
 * (Basilisk's `mycs`), and the segment of a line in a cell (for drawing).
 *
 * 2D: with m1 = min|m|, m2 = max|m| (reflected into the first quadrant, |m|_1 = 1),
 *     A(a) = a^2 / (2 m1 m2)             0 <= a < m1
 *          = (a - m1/2) / m2             m1 <= a <= m2
 *          = 1 - (1 - a)^2 / (2 m1 m2)   m2 < a <= 1
 * and A(1 - a) = 1 - A(a), which inverts in closed form.
 *
 * 3D: with 0 <= m1 <= m2 <= m3, m1 + m2 + m3 = 1 and 0 <= a <= 1/2 (V(1 - a) = 1 - V(a)), the
 * volume is the inclusion-exclusion sum V = [a^3 - sum_i (a - m_i)_+^3 + ...] / (6 m1 m2 m3),
 * written per interval so that no term divides by a vanishing m1 (docs/vof.md):
 *     V = a^3 / (6 m1 m2 m3)                                     0 <= a < m1
 *       = (3 a^2 - 3 a m1 + m1^2) / (6 m2 m3)                    m1 <= a < m2
 *       = (3 a^2 - 3 a m1 + m1^2) / (6 m2 m3)
 *           - (a - m2)^3 / (6 m1 m2 m3)                          m2 <= a < min(m3, m1 + m2)
 *       = the same - (a - m3)^3 / (6 m1 m2 m3)                   m3 <= a <= 1/2 if m3 < m1 + m2
 *       = (a - (m1 + m2)/2) / m3                                 m1 + m2 <= a <= 1/2 otherwise.
 * The first two and the last invert in closed form (cube root, quadratic, linear); the two
 * cubic pieces by Newton's method kept inside the interval by bisection, to round-off. */
#include <float.h>
#include <math.h>

#include "siloflow/assert.h"
#include "vof_internal.h"

/* ---------------------------------------------------------------- 2D */

sf_real sf_vof_plic_area(sf_real mx, sf_real my, sf_real alpha) {
  /* Reflect into m >= 0: X -> 1 - X turns mx X <= ... into |mx| X' <= ... + |mx|. */
  if (mx < 0) {
    alpha -= mx;
    mx = -mx;
  }
  if (my < 0) {
    alpha -= my;
    my = -my;
  }
  sf_real s = mx + my;
  if (!(s > 0)) return alpha >= 0 ? 1.0 : 0.0;
  sf_real a = alpha / s;
  if (a <= 0) return 0.0;
  if (a >= 1) return 1.0;
  sf_real m1 = fmin(mx, my) / s, m2 = 1.0 - m1;
  if (a < m1) return a * a / (2.0 * m1 * m2);
  if (a <= m2) return (a - 0.5 * m1) / m2;
  sf_real b = 1.0 - a;
  return 1.0 - b * b / (2.0 * m1 * m2);
}

sf_real sf_vof_plic_alpha(sf_real mx, sf_real my, sf_real area) {
  sf_real ax = fabs(mx), ay = fabs(my), s = ax + ay;
  SF_ASSERT(s > 0);
  sf_real m1 = fmin(ax, ay) / s, m2 = 1.0 - m1;
  sf_real v = area < 0 ? 0.0 : (area > 1 ? 1.0 : area);
  bool upper = v > 0.5;
  if (upper) v = 1.0 - v;
  /* v in [0, 1/2]: the triangle while v < A(m1) = m1 / (2 m2), then the trapezoid. */
  sf_real a = v < 0.5 * m1 / m2 ? sqrt(2.0 * m1 * m2 * v) : v * m2 + 0.5 * m1;
  if (upper) a = 1.0 - a;
  return a * s + fmin(mx, 0.0) + fmin(my, 0.0);
}

/* MYC normal of the cell whose ghosted index is k (row length w), |mx| + |my| = 1, pointing
 * from high f to low f. After Basilisk's mycs() (Aulisa et al. 2007). */
void sf_vof_mycs_2d(const sf_real *f, size_t k, size_t w, sf_real *nx_out, sf_real *ny_out) {
  const sf_real *r0 = f + k - w, *r1 = f + k, *r2 = f + k + w; /* rows below, at, above */
  sf_real c_t = r2[-1] + r2[0] + r2[1];
  sf_real c_b = r0[-1] + r0[0] + r0[1];
  sf_real c_r = r0[1] + r1[1] + r2[1];
  sf_real c_l = r0[-1] + r1[-1] + r2[-1];
  /* Centred candidates: sgn(my) Y = mx0 X + alpha, or sgn(mx) X = my0 Y + alpha. */
  sf_real mx0 = 0.5 * (c_l - c_r), my0 = 0.5 * (c_b - c_t);
  bool ix;
  if (fabs(mx0) <= fabs(my0)) {
    my0 = my0 > 0 ? 1.0 : -1.0;
    ix = true;
  } else {
    mx0 = mx0 > 0 ? 1.0 : -1.0;
    ix = false;
  }
  /* Youngs' normal (the 1e-30 avoids 0/0 in a uniform block). */
  sf_real mx1 = (r0[-1] + 2.0 * r1[-1] + r2[-1]) - (r0[1] + 2.0 * r1[1] + r2[1]) + 1e-30;
  sf_real my1 = (r0[-1] + 2.0 * r0[0] + r0[1]) - (r2[-1] + 2.0 * r2[0] + r2[1]) + 1e-30;
  if (ix) {
    if (fabs(mx1) / fabs(my1) > fabs(mx0)) {
      mx0 = mx1;
      my0 = my1;
    }
  } else {
    if (fabs(my1) / fabs(mx1) > fabs(my0)) {
      mx0 = mx1;
      my0 = my1;
    }
  }
  sf_real norm = fabs(mx0) + fabs(my0);
  *nx_out = mx0 / norm;
  *ny_out = my0 / norm;
}

bool sf_vof_cell_segment(sf_real mx, sf_real my, sf_real alpha, sf_real x0, sf_real y0, sf_real h,
                         sf_real seg[4]) {
  sf_real area = sf_vof_plic_area(mx, my, alpha);
  if (area <= 0 || area >= 1) return false;
  sf_real px[4], py[4];
  int n = 0;
  if (my != 0) {
    for (int e = 0; e < 2; e++) { /* edges X = 0, X = 1 */
      sf_real y = (alpha - mx * e) / my;
      if (y >= 0 && y <= 1) {
        px[n] = e;
        py[n] = y;
        n++;
      }
    }
  }
  if (mx != 0) {
    for (int e = 0; e < 2; e++) { /* edges Y = 0, Y = 1 */
      sf_real x = (alpha - my * e) / mx;
      if (x >= 0 && x <= 1) {
        px[n] = x;
        py[n] = e;
        n++;
      }
    }
  }
  if (n < 2) return false;
  /* A line through a corner is found twice: keep the pair farthest apart. */
  int best_a = 0, best_b = 1;
  sf_real best = -1;
  for (int a = 0; a < n; a++)
    for (int b = a + 1; b < n; b++) {
      sf_real d = (px[a] - px[b]) * (px[a] - px[b]) + (py[a] - py[b]) * (py[a] - py[b]);
      if (d > best) {
        best = d;
        best_a = a;
        best_b = b;
      }
    }
  seg[0] = x0 + h * px[best_a];
  seg[1] = y0 + h * py[best_a];
  seg[2] = x0 + h * px[best_b];
  seg[3] = y0 + h * py[best_b];
  return true;
}

/* ---------------------------------------------------------------- 3D */

/* Sorted, normalised |m| of a plane: 0 <= m1 <= m2 <= m3, m1 + m2 + m3 = 1 (m3 = 1 - m1 - m2). */
typedef struct cube_normal {
  sf_real m1, m2, m3;
} cube_normal;

static cube_normal cube_normal_of(sf_real a, sf_real b, sf_real c, sf_real s) {
  sf_real lo = fmin(a, fmin(b, c)), hi = fmax(a, fmax(b, c));
  sf_real mid = a + b + c - lo - hi;
  cube_normal n;
  n.m1 = lo / s;
  n.m2 = fmax(n.m1, fmin(mid / s, 0.5));
  n.m3 = 1.0 - n.m1 - n.m2;
  SF_ASSERT(n.m3 >= n.m2 - 1e-15);
  return n;
}

/* The volume below m . X = a for 0 <= a <= 1/2, and its derivative dV/da (the cut area). The
 * terms (a - m_i)^3 / m1 are written (r a_i^2), r = a_i / m1 in [0, 1], which stays finite for
 * any m1 > 0 (the pieces that need it are empty when m1 = 0). */
static sf_real cube_volume_lower(const cube_normal *n, sf_real a, sf_real *dvda) {
  const sf_real m1 = n->m1, m2 = n->m2, m3 = n->m3, q = 6.0 * m2 * m3;
  sf_real v, d;
  if (a < m1) {
    sf_real r = a / m1;
    v = r * a * a / q;
    d = 3.0 * r * a / q;
  } else if (a < m2 || a < fmin(m3, m1 + m2) || m3 < m1 + m2) {
    /* The two corner pieces (a - m2)_+^3 and (a - m3)_+^3 as far as a has passed them. */
    v = (3.0 * a * a - 3.0 * a * m1 + m1 * m1) / q;
    d = (6.0 * a - 3.0 * m1) / q;
    for (int e = 0; e < 2; e++) {
      sf_real ae = a - (e == 0 ? m2 : m3);
      if (ae <= 0) break;
      sf_real r = ae / m1;
      v -= r * ae * ae / q;
      d -= 3.0 * r * ae / q;
    }
  } else {
    v = (a - 0.5 * (m1 + m2)) / m3;
    d = 1.0 / m3;
  }
  if (dvda) *dvda = d;
  return v;
}

sf_real sf_vof_plane_volume(const sf_real m[3], sf_real alpha) {
  sf_real n[3];
  for (int d = 0; d < 3; d++) { /* reflect into m >= 0 (X -> 1 - X adds |m_d| to alpha) */
    n[d] = fabs(m[d]);
    if (m[d] < 0) alpha -= m[d];
  }
  sf_real s = n[0] + n[1] + n[2];
  if (!(s > 0)) return alpha >= 0 ? 1.0 : 0.0;
  sf_real a = alpha / s;
  if (a <= 0) return 0.0;
  if (a >= 1) return 1.0;
  cube_normal cn = cube_normal_of(n[0], n[1], n[2], s);
  if (a <= 0.5) return cube_volume_lower(&cn, a, NULL);
  return 1.0 - cube_volume_lower(&cn, 1.0 - a, NULL);
}

/* The a in [lo, hi] with V(a) = v, V increasing there: Newton from the secant guess, a step
 * that leaves the bracket is replaced by bisection; the bracket shrinks every iteration. */
static sf_real cube_alpha_newton(const cube_normal *n, sf_real v, sf_real lo, sf_real hi) {
  sf_real vlo = cube_volume_lower(n, lo, NULL), vhi = cube_volume_lower(n, hi, NULL);
  sf_real a = vhi > vlo ? lo + (hi - lo) * (v - vlo) / (vhi - vlo) : 0.5 * (lo + hi);
  for (int it = 0; it < 100; it++) {
    sf_real dv, r = cube_volume_lower(n, a, &dv) - v;
    if (r == 0) return a;
    if (r > 0)
      hi = a;
    else
      lo = a;
    sf_real next = dv > 0 ? a - r / dv : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (fabs(next - a) <= 2.0 * DBL_EPSILON * fabs(a) || next == lo || next == hi) return next;
    a = next;
  }
  return a;
}

sf_real sf_vof_plane_alpha(const sf_real m[3], sf_real volume) {
  sf_real n[3], shift = 0.0;
  for (int d = 0; d < 3; d++) {
    n[d] = fabs(m[d]);
    shift += fmin(m[d], 0.0);
  }
  sf_real s = n[0] + n[1] + n[2];
  SF_ASSERT(s > 0);
  cube_normal cn = cube_normal_of(n[0], n[1], n[2], s);
  const sf_real m1 = cn.m1, m2 = cn.m2, m3 = cn.m3, m12 = m1 + m2;
  sf_real v = volume < 0 ? 0.0 : (volume > 1 ? 1.0 : volume);
  bool upper = v > 0.5;
  if (upper) v = 1.0 - v;
  /* Volumes at the break points m1, m2 and min(m3, m1 + m2). */
  sf_real top = fmin(m3, m12);
  sf_real v1 = cube_volume_lower(&cn, m1, NULL), v2 = cube_volume_lower(&cn, m2, NULL);
  sf_real v3 = cube_volume_lower(&cn, top, NULL);
  sf_real a;
  if (v < v1)
    a = cbrt(6.0 * m1 * m2 * m3 * v);
  else if (v < v2)
    a = 0.5 * m1 + sqrt(fmax(2.0 * m2 * m3 * v - m1 * m1 / 12.0, 0.0));
  else if (v < v3)
    a = cube_alpha_newton(&cn, v, m2, top);
  else if (m3 < m12)
    a = cube_alpha_newton(&cn, v, m3, 0.5);
  else
    a = m3 * v + 0.5 * m12;
  if (upper) a = 1.0 - a;
  return a * s + shift;
}

/* 3D MYC (Aulisa et al. 2007; Basilisk's mycs in 3D). Centred candidates: for each direction d
 * taken as the height direction, the heights H of the 3-cell columns along d; the candidate is
 * (sign, -dH/dt1, -dH/dt2) by centred differences of the four neighbouring columns, the sign
 * from the two planes of the block across d. Of the three, the one with the largest component
 * along its own height direction (after |m|_1 = 1) is kept. Youngs' candidate is -grad f with
 * 1-2-1 weights in both transverse directions (1, 2, 4 on corners, edges, faces). Youngs'
 * replaces the centred one when it is steeper: its largest component is smaller than the
 * centred candidate's height component. */
void sf_vof_mycs_3d(const sf_real *f, size_t k, const ptrdiff_t s[3], sf_real m[3]) {
  static const sf_real w[3] = {1.0, 2.0, 1.0};
  const sf_real *c = f + k;
  sf_real best[3] = {0, 0, 0}, best_height = -1.0;
  sf_real young[3];
  for (int d = 0; d < 3; d++) {
    const int t1 = d == 0 ? 1 : 0, t2 = d == 2 ? 1 : 2;
    sf_real H[3][3], lowp = 0.0, highp = 0.0, g = 0.0;
    for (int b1 = -1; b1 <= 1; b1++)
      for (int b2 = -1; b2 <= 1; b2++) {
        const sf_real *col = c + b1 * s[t1] + b2 * s[t2];
        sf_real lo = col[-s[d]], mid = col[0], hi = col[s[d]];
        H[b1 + 1][b2 + 1] = lo + mid + hi;
        lowp += lo;
        highp += hi;
        g += w[b1 + 1] * w[b2 + 1] * (lo - hi);
      }
    young[d] = g;
    sf_real cand[3];
    cand[d] = lowp > highp ? 1.0 : -1.0;
    cand[t1] = 0.5 * (H[0][1] - H[2][1]);
    cand[t2] = 0.5 * (H[1][0] - H[1][2]);
    sf_real norm = fabs(cand[0]) + fabs(cand[1]) + fabs(cand[2]);
    sf_real height = 1.0 / norm; /* |cand[d]| / norm */
    if (height > best_height) {
      best_height = height;
      for (int e = 0; e < 3; e++) best[e] = cand[e] / norm;
    }
  }
  sf_real ynorm = fabs(young[0]) + fabs(young[1]) + fabs(young[2]);
  if (ynorm > 0) {
    sf_real ymax = fmax(fabs(young[0]), fmax(fabs(young[1]), fabs(young[2]))) / ynorm;
    if (best_height > ymax) {
      for (int e = 0; e < 3; e++) m[e] = young[e] / ynorm;
      return;
    }
  }
  for (int e = 0; e < 3; e++) m[e] = best[e];
}
