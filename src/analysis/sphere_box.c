/* sphere_box.c — the exact volume of a sphere inside a box (coarse_grain3d.h).
 *
 * With the sphere of radius R centred at the origin, T(a, b, c) is the volume of the part
 * beyond three perpendicular planes, {x > a, y > b, z > c}. The box [xa, xb] x [ya, yb] x
 * [za, zb] holds sum over its eight corners of (-1)^(number of upper bounds) T(corner), and
 * summed over boxes that tile space these differences telescope to T(-R, -R, -R) = 4/3 pi R^3:
 * the volume is conserved to round-off.
 *
 * T for a, b >= 0 and any c: a slice z = const is a disk of radius rho, rho^2 = R^2 - z^2,
 * whose part in the quadrant {x > a, y > b} has, for a^2 + b^2 < rho^2, the area
 *
 *   A(z) = rho^2/2 (pi/2 - asin(a/rho) - asin(b/rho)) - (a s_a + b s_b)/2 + a b,
 *   s_a = sqrt(rho^2 - a^2),  s_b = sqrt(rho^2 - b^2),
 *
 * so T = int_c^zm A dz with zm = sqrt(R^2 - a^2 - b^2) (0 if a^2 + b^2 + c^2 >= R^2). The
 * terms of one plane, (rho^2/2) asin(a/rho) + (a/2) s_a, integrate by parts (asin(a/rho) =
 * atan(a/s_a), d/dz atan(a/s_a) = a z / (s_a rho^2)) and with the elementary integrals of
 * 1/s, z^2/s, s and 1/(rho^2 s) (the last by z = k sin t, k^2 = R^2 - a^2) to
 *
 *   F_a(z) = (R^2 z - z^3/3)/2 atan(a/s_a) - (R^3/3) atan(a z/(R s_a))
 *            + a (R^2/3 + k^2/6) atan(z/s_a) + a z s_a / 3,
 *
 * and T = [pi/4 (R^2 z - z^3/3) + a b z - F_a(z) - F_b(z)] from c to zm (at zm, s_a = b and
 * s_b = a exactly). Negative a or b reflect: T(a, b, c) = D(b, c) - T(-a, b, c) with
 * D(b, c) = T(b, c, -R) the volume beyond two planes, and D(a, b) = C(b) - D(-a, b) with C
 * the cap beyond one plane, pi (R - a)^2 (2R + a)/3. The angles are atan2 of exact-sign
 * arguments, so nothing is evaluated outside its domain at the limits (s = 0). */
#include "sphere_box.h"

#include <math.h>

#include "siloflow/coarse_grain3d.h"

static const double sb_pi = 3.14159265358979323846;

/* sqrt(R^2 - a^2 - z^2) >= 0, the first difference as a product (no cancellation near a = R) */
static double chord(double R, double a, double z) {
  const double q = (R - fabs(a)) * (R + fabs(a)) - z * z;
  return q > 0.0 ? sqrt(q) : 0.0;
}

static double plane_primitive(double R, double a, double z, double s) {
  const double k2 = (R - a) * (R + a);
  return 0.5 * (R * R * z - z * z * z / 3.0) * atan2(a, s) - R * R * R / 3.0 * atan2(a * z, R * s) +
         a * (R * R / 3.0 + k2 / 6.0) * atan2(z, s) + a * z * s / 3.0;
}

/* volume beyond {x > a} of the sphere, a in any range */
static double cap(double R, double a) {
  if (a >= R) return 0.0;
  if (a <= -R) a = -R;
  return sb_pi * (R - a) * (R - a) * (2.0 * R + a) / 3.0;
}

/* T(a, b, c) for a, b >= 0 */
static double corner_pos(double R, double a, double b, double c) {
  const double zm = chord(R, a, b);
  if (!(zm > 0.0) || c >= zm) return 0.0;
  const double hi = 0.25 * sb_pi * (R * R * zm - zm * zm * zm / 3.0) + a * b * zm -
                    plane_primitive(R, a, zm, b) - plane_primitive(R, b, zm, a);
  /* the primitives are odd in z: from -zm the integral is twice the upper value (the volume
   * beyond two planes, the common case of a sphere inside the slab) */
  if (c <= -zm) return hi > 0.0 ? 2.0 * hi : 0.0;
  const double lo = 0.25 * sb_pi * (R * R * c - c * c * c / 3.0) + a * b * c -
                    plane_primitive(R, a, c, chord(R, a, c)) -
                    plane_primitive(R, b, c, chord(R, b, c));
  const double T = hi - lo;
  return T > 0.0 ? T : 0.0;
}

/* D(a, b): volume beyond {x > a, y > b}, any signs */
static double wedge(double R, double a, double b) {
  if (a < 0.0) return cap(R, b) - wedge(R, -a, b);
  if (b < 0.0) return cap(R, a) - wedge(R, a, -b);
  return corner_pos(R, a, b, -R);
}

/* T(a, b, c), any signs; the bounds clipped to [-R, R] */
static double corner(double R, double a, double b, double c) {
  if (a < 0.0) return wedge(R, b, c) - corner(R, -a, b, c);
  if (b < 0.0) return wedge(R, a, c) - corner(R, a, -b, c);
  return corner_pos(R, a, b, c);
}

static double clip(double t, double R) {
  return t < -R ? -R : t > R ? R : t;
}

double sf_cg3_sphere_box_volume(const double c[3], double r, const double lo[3],
                                const double hi[3]) {
  if (!(r > 0.0)) return 0.0;
  double a[2][3];
  for (int d = 0; d < 3; d++) {
    if (!(hi[d] > lo[d]) || hi[d] <= c[d] - r || lo[d] >= c[d] + r) return 0.0;
    a[0][d] = clip(lo[d] - c[d], r);
    a[1][d] = clip(hi[d] - c[d], r);
  }
  double v = 0.0;
  for (int e = 0; e < 8; e++) {
    const int ex = e & 1, ey = (e >> 1) & 1, ez = (e >> 2) & 1;
    const double t = corner(r, a[ex][0], a[ey][1], a[ez][2]);
    v += (ex + ey + ez) % 2 ? -t : t;
  }
  return v > 0.0 ? v : 0.0;
}

double sf_cg3_corner_volume(double r, double a, double b, double c) {
  return corner(r, a, b, c);
}
