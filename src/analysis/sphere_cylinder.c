/* sphere_cylinder.c — the volume of a sphere inside a vertical cylinder and a horizontal slab
 * (coarse_grain3d.h).
 *
 * With the sphere's centre at height yc and horizontal distance delta from the axis, the cut
 * y = yc + r sin(theta) is a disk of radius rho = r cos(theta) at distance delta from the
 * axis; its part inside the cylinder's disk (radius a) is the lens of two circles,
 *
 *   A = pi rho^2                     rho + delta <= a     (inside)
 *   A = pi a^2                       a + delta <= rho     (the cylinder inside the cut)
 *   A = 0                            rho + a <= delta     (apart)
 *   A = rho^2 acos(c1) + a^2 acos(c2) - sqrt(k)/2          otherwise,
 *   c1 = (delta^2 + rho^2 - a^2) / (2 delta rho),  c2 = (delta^2 + a^2 - rho^2) / (2 delta a),
 *   k = (-delta + rho + a)(delta + rho - a)(delta - rho + a)(delta + rho + a),
 *
 * and V = int A(theta) r cos(theta) dtheta over the slab's angles. The substitution y = r sin
 * theta takes away the square-root behaviour of rho at the poles; A has kinks where the case
 * changes, at rho = |a - delta| and rho = a + delta, so the integral is cut there and each
 * piece is integrated, after a substitution that clusters the points at its ends, by 4
 * sub-intervals of 16-point Gauss–Legendre (tests/test_coarse_grain3d.c gives its accuracy). A
 * sphere wholly inside the cylinder's disk (delta + r
 * <= a) takes the closed form pi (r^2 t - t^3/3) between the slab's ends t = y - yc. */
#include <math.h>

#include "siloflow/coarse_grain3d.h"

static const double pi = 3.14159265358979323846;

/* 16-point Gauss–Legendre on [-1, 1]: the positive nodes and their weights */
static const double gl_x[8] = {0.0950125098376374, 0.2816035507792589, 0.4580167776572274,
                               0.6178762444026438, 0.7554044083550030, 0.8656312023878318,
                               0.9445750230732326, 0.9894009349916499};
static const double gl_w[8] = {0.1894506104550685, 0.1826034150449236, 0.1691565193950025,
                               0.1495959888165767, 0.1246289712555339, 0.0951585116824928,
                               0.0622535239386479, 0.0271524594117541};

static double lens(double rho, double a, double delta) {
  if (rho + delta <= a) return pi * rho * rho;
  if (a + delta <= rho) return pi * a * a;
  if (rho + a <= delta) return 0.0;
  const double c1 =
      fmax(-1.0, fmin(1.0, (delta * delta + rho * rho - a * a) / (2.0 * delta * rho)));
  const double c2 = fmax(-1.0, fmin(1.0, (delta * delta + a * a - rho * rho) / (2.0 * delta * a)));
  const double k = (-delta + rho + a) * (delta + rho - a) * (delta - rho + a) * (delta + rho + a);
  return rho * rho * acos(c1) + a * a * acos(c2) - 0.5 * sqrt(fmax(k, 0.0));
}

/* int A r cos(theta) dtheta over [t0, t1]: theta = t0 + (t1 - t0)(1 - cos(pi u))/2, which
 * smooths the lens' kinks ((theta - theta_k)^(3/2)) at the ends, then 4 sub-intervals of u of
 * 16-point Gauss–Legendre */
static double piece(double r, double a, double delta, double t0, double t1) {
  const int sub = 4;
  const double h = 1.0 / sub, half = 0.5 * h;
  double sum = 0.0;
  for (int s = 0; s < sub; s++) {
    const double mid = (s + 0.5) * h;
    for (int g = 0; g < 8; g++)
      for (int sign = -1; sign <= 1; sign += 2) {
        const double u = mid + sign * half * gl_x[g];
        const double th = t0 + (t1 - t0) * 0.5 * (1.0 - cos(pi * u)), rho = r * cos(th);
        sum += gl_w[g] * half * lens(rho, a, delta) * rho * (t1 - t0) * 0.5 * pi * sin(pi * u);
      }
  }
  return sum;
}

double sf_cg3_sphere_cylinder_volume(const double c[3], double r, double ax, double az, double a,
                                     double y0, double y1) {
  const double delta = hypot(c[0] - ax, c[2] - az);
  const double lo = fmax(y0, c[1] - r) - c[1], hi = fmin(y1, c[1] + r) - c[1];
  if (!(hi > lo) || !(a > 0.0) || !(delta < r + a)) return 0.0;
  if (delta + r <= a) return pi * (r * r * (hi - lo) - (hi * hi * hi - lo * lo * lo) / 3.0);
  const double t0 = asin(fmax(-1.0, fmin(1.0, lo / r))), t1 = asin(fmax(-1.0, fmin(1.0, hi / r)));
  double cuts[6] = {t0, t1};
  int n = 2;
  const double kinks[2] = {fabs(a - delta), a + delta};
  for (int k = 0; k < 2; k++) {
    if (!(kinks[k] < r)) continue;
    const double th = acos(kinks[k] / r);
    if (th > t0 && th < t1) cuts[n++] = th;
    if (-th > t0 && -th < t1) cuts[n++] = -th;
  }
  for (int i = 1; i < n; i++)
    for (int j = i; j > 0 && cuts[j] < cuts[j - 1]; j--) {
      const double tmp = cuts[j];
      cuts[j] = cuts[j - 1];
      cuts[j - 1] = tmp;
    }
  double v = 0.0;
  for (int i = 0; i + 1 < n; i++)
    if (cuts[i + 1] > cuts[i]) v += piece(r, a, delta, cuts[i], cuts[i + 1]);
  return v;
}
