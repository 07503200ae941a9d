/* test_coarse_grain3d.c — coarse-grained fields of sphere packings (coarse_grain3d.h) against
 * exact answers: sphere–box volumes (a sphere inside a box, half spheres, caps, octants, and
 * random boxes against an independent quadrature), conservation of the spheres' volume on
 * tilings of space, the solid fraction of a cubic lattice, the velocity of a uniform
 * translation and the kinetic stress of two streams, the virial of one contact split between
 * slabs and cells, the vertical stress across horizontal cuts of a column at rest (exact
 * forces), the crossing-count flux of a synthetic outlet stream, the height map and the
 * stagnant zone. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sf_test.h"
#include "siloflow/coarse_grain.h"
#include "siloflow/coarse_grain3d.h"
#include "siloflow/rng.h"
#include "siloflow/shapes3d.h"
#include "siloflow/spheres.h"

static const double pi = 3.14159265358979323846;

static double sphere_volume(double r) {
  return 4.0 / 3.0 * pi * r * r * r;
}

/* ---- Independent quadrature of the sphere–box volume --------------------------------------
 * The slice z = zc + R sin(t) is a disk of radius rho = R cos(t) whose area in the box's
 * rectangle is coarse_grain.h's exact disk–rectangle area (tested on its own). The area as a
 * function of t has kinks where rho equals the distance from the centre to a face line or a
 * corner of the rectangle, with (rho - d)^(3/2) terms there; the t range is split at the kinks
 * and each piece mapped by t = ta + (tb - ta)(1 - cos(pi u))/2, which makes those terms
 * smooth in u, then integrated by Gauss–Legendre (sub x 5 points per piece; its error falls
 * from 6e-11 R^3 at sub = 12 to 1.5e-12 at 24 and 1.5e-14 at 48). No part of the closed form
 * under test is used. */
static double slice_area(double t, const double c[3], double R, const double lo[3],
                         const double hi[3]) {
  const double rho = R * cos(t);
  return rho > 0.0 ? sf_cg_disk_rect_area(c[0], c[1], rho, lo[0], hi[0], lo[1], hi[1]) : 0.0;
}

/* Sorts the n cut points of a quadrature in increasing order (insertion: n is small). */
static void sort_cuts(double *cuts, int n) {
  for (int i = 1; i < n; i++)
    for (int j = i; j > 0 && cuts[j] < cuts[j - 1]; j--) {
      const double tmp = cuts[j];
      cuts[j] = cuts[j - 1];
      cuts[j - 1] = tmp;
    }
}

static double quadrature_volume(const double c[3], double R, const double lo[3], const double hi[3],
                                int sub) {
  static const double gx[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                               0.9061798459386640};
  static const double gw[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                               0.4786286704993665, 0.2369268850561891};
  const double t0 = asin(fmax(-1.0, fmin(1.0, (lo[2] - c[2]) / R))),
               t1 = asin(fmax(-1.0, fmin(1.0, (hi[2] - c[2]) / R)));
  if (!(t1 > t0)) return 0.0;
  double cuts[24];
  int nc = 0;
  cuts[nc++] = t0;
  cuts[nc++] = t1;
  double dist[8];
  int nd = 0;
  const double dx[2] = {fabs(lo[0] - c[0]), fabs(hi[0] - c[0])},
               dy[2] = {fabs(lo[1] - c[1]), fabs(hi[1] - c[1])};
  for (int a = 0; a < 2; a++) {
    dist[nd++] = dx[a];
    dist[nd++] = dy[a];
    for (int b = 0; b < 2; b++) dist[nd++] = hypot(dx[a], dy[b]);
  }
  for (int k = 0; k < nd; k++) {
    if (!(dist[k] < R)) continue;
    const double th = acos(dist[k] / R);
    if (th > t0 && th < t1) cuts[nc++] = th;
    if (-th > t0 && -th < t1) cuts[nc++] = -th;
  }
  sort_cuts(cuts, nc);
  double vol = 0.0;
  for (int s = 0; s + 1 < nc; s++) {
    const double ta = cuts[s], tb = cuts[s + 1];
    if (!(tb > ta)) continue;
    for (int m = 0; m < sub; m++)
      for (int g = 0; g < 5; g++) {
        const double u = (m + 0.5 + 0.5 * gx[g]) / sub, w = 0.5 * gw[g] / sub;
        const double t = ta + (tb - ta) * 0.5 * (1.0 - cos(pi * u));
        const double dtdu = (tb - ta) * 0.5 * pi * sin(pi * u);
        vol += w * dtdu * R * cos(t) * slice_area(t, c, R, lo, hi);
      }
  }
  return vol;
}

/* round-off of a volume of order R^3: a few ulps of each corner term */
#define VOL_TOL(R) (1e-14 * (R) * (R) * (R))

static void sphere_box_volume_is_exact(sf_test *t) {
  const double R = 0.6e-3, c[3] = {1e-3, 2e-3, 1.5e-3};
  const double inf = INFINITY;
  /* inside a box */
  {
    const double lo[3] = {0.0, 0.0, 0.0}, hi[3] = {3e-3, 3e-3, 3e-3};
    SF_CHECK_CLOSE(t, sf_cg3_sphere_box_volume(c, R, lo, hi), sphere_volume(R), VOL_TOL(R));
  }
  /* half spheres beyond a plane through the centre, along each axis */
  for (int d = 0; d < 3; d++) {
    double lo[3] = {-inf, -inf, -inf}, hi[3] = {inf, inf, inf};
    lo[d] = c[d];
    SF_CHECK_CLOSE(t, sf_cg3_sphere_box_volume(c, R, lo, hi), 0.5 * sphere_volume(R), VOL_TOL(R));
  }
  /* caps of height h beyond a plane: pi h^2 (3R - h)/3, on both sides of the centre */
  for (int k = 0; k <= 12; k++) {
    const double h = k / 6.0 * R;
    for (int d = 0; d < 3; d++) {
      double lo[3] = {-inf, -inf, -inf}, hi[3] = {inf, inf, inf};
      lo[d] = c[d] + R - h;
      SF_CHECK_CLOSE(t, sf_cg3_sphere_box_volume(c, R, lo, hi), pi * h * h * (3.0 * R - h) / 3.0,
                     VOL_TOL(R));
    }
  }
  /* octants and quarters: a corner of the box at the centre */
  for (int e = 0; e < 8; e++) {
    double lo[3], hi[3];
    for (int d = 0; d < 3; d++) {
      lo[d] = (e >> d) & 1 ? c[d] : -inf;
      hi[d] = (e >> d) & 1 ? inf : c[d];
    }
    SF_CHECK_CLOSE(t, sf_cg3_sphere_box_volume(c, R, lo, hi), sphere_volume(R) / 8.0, VOL_TOL(R));
    lo[2] = -inf;
    hi[2] = inf;
    SF_CHECK_CLOSE(t, sf_cg3_sphere_box_volume(c, R, lo, hi), sphere_volume(R) / 4.0, VOL_TOL(R));
  }
  /* a box outside, and an empty box */
  {
    const double lo[3] = {c[0] + R, 0.0, 0.0}, hi[3] = {1.0, 1.0, 1.0};
    SF_CHECK(t, sf_cg3_sphere_box_volume(c, R, lo, hi) == 0.0);
    const double lo2[3] = {0.0, 0.0, 0.0}, hi2[3] = {1.0, 0.0, 1.0};
    SF_CHECK(t, sf_cg3_sphere_box_volume(c, R, lo2, hi2) == 0.0);
  }
  /* random boxes (thin slabs, straddling corners and edges, inside the sphere) against the
   * quadrature at sub = 48, whose own error is estimated by the change from sub = 24 */
  sf_rng *rng = sf_rng_create(11);
  double worst = 0.0, quad_change = 0.0;
  for (int k = 0; k < 300; k++) {
    double lo[3], hi[3];
    for (int d = 0; d < 3; d++) {
      lo[d] = c[d] + sf_rng_uniform_range(rng, -1.4 * R, 1.1 * R);
      hi[d] = lo[d] + sf_rng_uniform_range(rng, 0.01 * R, 2.6 * R);
    }
    const double exact = sf_cg3_sphere_box_volume(c, R, lo, hi);
    const double quad = quadrature_volume(c, R, lo, hi, 48);
    worst = fmax(worst, fabs(exact - quad));
    quad_change = fmax(quad_change, fabs(quad - quadrature_volume(c, R, lo, hi, 24)));
  }
  sf_rng_destroy(&rng);
  printf(
      "  300 random boxes: largest |closed form - quadrature| = %.2g R^3 (quadrature's change "
      "from 24 to 48 sub-intervals %.2g R^3)\n",
      worst / (R * R * R), quad_change / (R * R * R));
  SF_CHECK(t, worst <= 1e-13 * R * R * R);
}

/* The sphere inside a vertical cylinder, independently: over the sphere's horizontal disk in
 * polar coordinates (s, phi) about its centre, the vertical chord clipped to [y0, y1] times s,
 * over the s where the point lies in the cylinder's disk; phi cut where that set changes
 * (tangent rays, the cylinder's circle crossing the sphere's), s cut where the chord's clip
 * changes, with an end-clustering substitution on every piece and `n` Gauss points each. */
static double chord(double s, double r, double yc, double y0, double y1) {
  const double h = sqrt(fmax(r * r - s * s, 0.0));
  return fmax(0.0, fmin(yc + h, y1) - fmax(yc - h, y0));
}

/* Gauss–Legendre of order n (<= 64) on [0, 1] by Newton on P_n (nodes x[k], weights w[k]). */
static void gauss_legendre01(int n, double *x, double *w) {
  for (int k = 0; k < n; k++) {
    double z = cos(pi * (k + 0.75) / (n + 0.5)), dp = 1.0;
    for (int it = 0; it < 100; it++) {
      double p0 = 1.0, p1 = z;
      for (int j = 2; j <= n; j++) {
        const double p2 = ((2.0 * j - 1.0) * z * p1 - (j - 1.0) * p0) / j;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (z * p1 - p0) / (z * z - 1.0);
      const double dz = p1 / dp;
      z -= dz;
      if (fabs(dz) < 1e-16) break;
    }
    x[k] = 0.5 * (1.0 - z);
    w[k] = 1.0 / ((1.0 - z * z) * dp * dp);
  }
}

static double gauss_clustered(double (*f)(double, const void *), const void *ctx, double a,
                              double b, int n) {
  /* x = a + (b - a)(1 - cos(pi u))/2 (a square-root end becomes smooth), Gauss in u */
  double gx[64], gw[64], sum = 0.0;
  gauss_legendre01(n, gx, gw);
  for (int k = 0; k < n; k++) {
    const double u = gx[k], x = a + (b - a) * 0.5 * (1.0 - cos(pi * u));
    sum += gw[k] * f(x, ctx) * (b - a) * 0.5 * pi * sin(pi * u);
  }
  return sum;
}

typedef struct cyl_ref {
  double r, yc, y0, y1, ex, ez, a;
  int n;
} cyl_ref;

static double chord_s(double s, const void *ctx) {
  const cyl_ref *q = ctx;
  return chord(s, q->r, q->yc, q->y0, q->y1) * s;
}

static double ray(double phi, const void *ctx) {
  const cyl_ref *q = ctx;
  const double eu = q->ex * cos(phi) + q->ez * sin(phi);
  const double disc = eu * eu - (q->ex * q->ex + q->ez * q->ez) + q->a * q->a;
  if (!(disc > 0.0)) return 0.0;
  const double lo = fmax(0.0, -eu - sqrt(disc)), hi = fmin(q->r, -eu + sqrt(disc));
  if (!(hi > lo)) return 0.0;
  double cuts[6] = {lo, hi};
  int nc = 2;
  const double ys[2] = {q->y0, q->y1};
  for (int k = 0; k < 2; k++) {
    const double dy = ys[k] - q->yc, s = sqrt(fmax(q->r * q->r - dy * dy, 0.0));
    if (fabs(dy) < q->r && s > lo && s < hi) cuts[nc++] = s;
  }
  sort_cuts(cuts, nc);
  double v = 0.0;
  for (int i = 0; i + 1 < nc; i++) v += gauss_clustered(chord_s, q, cuts[i], cuts[i + 1], q->n);
  return v;
}

static double cylinder_reference(const double c[3], double r, double a, double y0, double y1,
                                 int n) {
  /* the axis at the origin: e = the centre's horizontal offset */
  const cyl_ref q = {r, c[1], y0, y1, c[0], c[2], a, n};
  const double delta = hypot(c[0], c[2]), pe = atan2(c[2], c[0]);
  double cuts[12];
  int nc = 0;
  cuts[nc++] = pe - pi;
  cuts[nc++] = pe + pi;
  /* tangent rays; the cylinder's circle crossing the circles s = r and s = s_k (the chord's
   * clip changes: y0 or y1 at the sphere's surface) */
  double cs[4] = {delta > a ? -sqrt(delta * delta - a * a) / delta : 2.0, 2.0, 2.0, 2.0};
  const double rings[3] = {r, sqrt(fmax(r * r - (y0 - c[1]) * (y0 - c[1]), 0.0)),
                           sqrt(fmax(r * r - (y1 - c[1]) * (y1 - c[1]), 0.0))};
  for (int k = 0; k < 3; k++)
    if (delta > 0.0 && rings[k] > 0.0)
      cs[k + 1] = (a * a - delta * delta - rings[k] * rings[k]) / (2.0 * delta * rings[k]);
  for (int k = 0; k < 4; k++)
    if (fabs(cs[k]) < 1.0) {
      cuts[nc++] = pe + acos(cs[k]);
      cuts[nc++] = pe - acos(cs[k]);
    }
  sort_cuts(cuts, nc);
  double v = 0.0;
  for (int i = 0; i + 1 < nc; i++)
    if (cuts[i + 1] > cuts[i]) v += gauss_clustered(ray, &q, cuts[i], cuts[i + 1], n);
  return v;
}

static void sphere_cylinder_volume_is_exact(sf_test *t) {
  const double R = 0.6e-3, a = 2e-3, inf = INFINITY;
  /* wholly inside the disk: the sphere, and a slab of it (pi (R^2 t - t^3/3)) */
  {
    const double c[3] = {0.5e-3, 1e-3, -0.3e-3};
    SF_CHECK_CLOSE(t, sf_cg3_sphere_cylinder_volume(c, R, 0.0, 0.0, a, -inf, inf), sphere_volume(R),
                   VOL_TOL(R));
    const double t0 = -0.2e-3, t1 = 0.5e-3;
    SF_CHECK_CLOSE(t, sf_cg3_sphere_cylinder_volume(c, R, 0.0, 0.0, a, c[1] + t0, c[1] + t1),
                   pi * (R * R * (t1 - t0) - (t1 * t1 * t1 - t0 * t0 * t0) / 3.0), VOL_TOL(R));
  }
  /* coaxial, the cylinder thinner than the sphere: 4 pi/3 (R^3 - (R^2 - a^2)^(3/2)), and its
   * slab through the centre of half-height b below sqrt(R^2 - a^2): pi a^2 2 b */
  for (int k = 1; k <= 5; k++) {
    const double ac = k / 6.0 * R, c[3] = {1e-3, 2e-3, -1e-3};
    const double ring = 4.0 * pi / 3.0 * (pow(R, 3) - pow(R * R - ac * ac, 1.5));
    SF_CHECK_CLOSE(t, sf_cg3_sphere_cylinder_volume(c, R, c[0], c[2], ac, -inf, inf), ring,
                   1e-13 * pow(R, 3));
    const double b = 0.9 * sqrt(R * R - ac * ac);
    SF_CHECK_CLOSE(t, sf_cg3_sphere_cylinder_volume(c, R, c[0], c[2], ac, c[1] - b, c[1] + b),
                   2.0 * pi * ac * ac * b, 1e-13 * pow(R, 3));
  }
  /* apart, and an empty slab */
  {
    const double c[3] = {a + R + 1e-9, 0.0, 0.0};
    SF_CHECK(t, sf_cg3_sphere_cylinder_volume(c, R, 0.0, 0.0, a, -inf, inf) == 0.0);
    const double c2[3] = {0.0, 0.0, 0.0};
    SF_CHECK(t, sf_cg3_sphere_cylinder_volume(c2, R, 0.0, 0.0, a, 1e-3, 1e-3) == 0.0);
  }
  /* random spheres across the cylinder's wall and slabs, against the polar quadrature at
   * n = 48, whose own error is estimated by its change from n = 32: each volume within
   * 1e-10 R^3 plus twice that change (near delta = a the reference converges slowly, the
   * formula not), and most of the references resolved to 1e-11 R^3 */
  sf_rng *rng = sf_rng_create(12);
  double worst = 0.0;
  int bad = 0, resolved = 0;
  for (int k = 0; k < 24; k++) {
    const double rad = sf_rng_uniform_range(rng, a - 1.3 * R, a + 1.1 * R);
    const double ang = sf_rng_uniform_range(rng, -pi, pi);
    const double c[3] = {rad * cos(ang), sf_rng_uniform_range(rng, -R, R), rad * sin(ang)};
    const double y0 = sf_rng_uniform_range(rng, -1.5 * R, 0.5 * R);
    const double y1 = y0 + sf_rng_uniform_range(rng, 0.1 * R, 2.5 * R);
    const double v = sf_cg3_sphere_cylinder_volume(c, R, 0.0, 0.0, a, y0, y1);
    const double ref = cylinder_reference(c, R, a, y0, y1, 48);
    const double change = fabs(ref - cylinder_reference(c, R, a, y0, y1, 32));
    if (change <= 1e-11 * pow(R, 3)) {
      resolved++;
      worst = fmax(worst, fabs(v - ref));
    }
    if (!(fabs(v - ref) <= 1e-10 * pow(R, 3) + 2.0 * change)) bad++;
  }
  sf_rng_destroy(&rng);
  printf(
      "  40 random spheres, %d with the reference resolved to 1e-11 R^3: largest |volume - "
      "reference| there %.2g R^3\n",
      resolved, worst / pow(R, 3));
  SF_CHECK_INT(t, bad, 0);
  SF_CHECK(t, resolved >= 18 && worst <= 1e-10 * pow(R, 3));
}

/* Random spheres (overlaps allowed: the volume identity does not care) in [0, L]^2 x [0, W]. */
static void random_spheres(int n, uint64_t seed, double L, double W, double *x, double *v,
                           double *r) {
  sf_rng *rng = sf_rng_create(seed);
  for (int k = 0; k < n; k++) {
    r[k] = sf_rng_uniform_range(rng, 0.4e-3, 0.6e-3);
    x[3 * k] = sf_rng_uniform_range(rng, 0.0, L);
    x[3 * k + 1] = sf_rng_uniform_range(rng, 0.0, L);
    x[3 * k + 2] = sf_rng_uniform_range(rng, 0.0, W);
    for (int d = 0; d < 3; d++) v[3 * k + d] = sf_rng_uniform_range(rng, -0.1, 0.1);
  }
  sf_rng_destroy(&rng);
}

enum { NS = 60 };

static void volume_is_conserved_on_tilings(sf_test *t) {
  double x[3 * NS], v[3 * NS], r[NS];
  const double L = 8e-3, W = 3.5e-3;
  random_spheres(NS, 3, L, W, x, v, r);
  const sf_cg3_spheres s = {NS, x, v, r};
  double total = 0.0;
  for (int k = 0; k < NS; k++) total += sphere_volume(r[k]);
  /* cells of 1.1 d, 0.3 d and 0.05 d (the box-by-box path), slabs tiling [-1 mm, W + 1 mm],
   * each of the three normals */
  const double cells[3] = {1.1e-3, 0.3e-3, 0.05e-3};
  const double cuts[5] = {-1e-3, 0.5e-3, 1.75e-3, 2.0e-3, W + 1e-3};
  double worst = 0.0;
  for (int normal = 0; normal < 3; normal++)
    for (int h = 0; h < 3; h++) {
      const double lo_plane = -1e-3; /* every in-plane axis covers [-1, L + 1] mm */
      const int n = (int)ceil((L + 2e-3) / cells[h]);
      double sum = 0.0;
      double *out = malloc((size_t)SF_CG3_WIDTH * n * n * sizeof(double));
      for (int sl = 0; sl < 4; sl++) {
        double slab_lo = cuts[sl], slab_hi = cuts[sl + 1];
        if (normal != 2) { /* the normal is x or y: slabs tile [-1, L + 1] mm */
          slab_lo = -1e-3 + sl * (L + 2e-3) / 4;
          slab_hi = -1e-3 + (sl + 1) * (L + 2e-3) / 4;
        }
        const sf_cg3_grid g = {normal,   n,        n,       lo_plane, lo_plane,
                               cells[h], cells[h], slab_lo, slab_hi};
        sf_cg3_sample(&g, &s, NULL, out);
        for (int k = 0; k < n * n; k++) sum += out[SF_CG3_WIDTH * k];
      }
      free(out);
      worst = fmax(worst, fabs(sum / total - 1.0));
    }
  printf("  tilings (3 normals x 3 cell sizes x 4 slabs): largest relative volume error %.2g\n",
         worst);
  SF_CHECK(t, worst <= 1e-12);

  /* a simple cubic lattice of touching spheres (pitch 2r), cells of 2r: every cell holds one
   * sphere, or eight octants when the cells' corners are the centres: phi = pi/6 */
  enum { M = 4 };
  const double rr = 0.5e-3;
  double lx[3 * M * M], lr[M * M];
  for (int j = 0; j < M; j++)
    for (int i = 0; i < M; i++) {
      lx[3 * (j * M + i)] = (2 * i + 1) * rr;
      lx[3 * (j * M + i) + 1] = (2 * j + 1) * rr;
      lx[3 * (j * M + i) + 2] = rr;
      lr[j * M + i] = rr;
    }
  const sf_cg3_spheres lattice = {M * M, lx, NULL, lr};
  double out[SF_CG3_WIDTH * M * M], phi[M * M];
  double vel[4][M * M], tens[18][M * M], pr[M * M];
  const sf_cg3_fields f = {phi,
                           vel[0],
                           vel[1],
                           vel[2],
                           vel[3],
                           {tens[0], tens[1], tens[2], tens[3], tens[4], tens[5]},
                           {tens[6], tens[7], tens[8], tens[9], tens[10], tens[11]},
                           {tens[12], tens[13], tens[14], tens[15], tens[16], tens[17]},
                           pr};
  const sf_cg3_grid aligned = {2, M, M, 0.0, 0.0, 2 * rr, 2 * rr, 0.0, 2 * rr};
  sf_cg3_sample(&aligned, &lattice, NULL, out);
  sf_cg3_fields_from_sums(&aligned, 2500.0, out, &f);
  for (int k = 0; k < M * M; k++) SF_CHECK_CLOSE(t, phi[k], pi / 6.0, 1e-14);
  /* cells whose corners are the centres, slab [r, 3r] over the layer's upper halves: each
   * cell holds four eighths of spheres in 8 r^3, phi = pi/12 */
  const sf_cg3_grid shifted = {2, M - 1, M - 1, rr, rr, 2 * rr, 2 * rr, rr, 3 * rr};
  sf_cg3_sample(&shifted, &lattice, NULL, out);
  sf_cg3_fields_from_sums(&shifted, 2500.0, out, &f);
  for (int k = 0; k < (M - 1) * (M - 1); k++) SF_CHECK_CLOSE(t, phi[k], pi / 12.0, 1e-14);
  /* a cell inside a sphere is full, to the round-off of the eight corner terms (of order
   * R^3) over the box's volume */
  const double big_x[3] = {0.0, 0.0, 0.0}, big_r = 1e-3;
  const sf_cg3_spheres big = {1, big_x, NULL, &big_r};
  const sf_cg3_grid inner = {2, 2, 2, -0.2e-3, -0.2e-3, 0.2e-3, 0.2e-3, -0.3e-3, 0.1e-3};
  sf_cg3_sample(&inner, &big, NULL, out);
  sf_cg3_fields_from_sums(&inner, 2500.0, out, &f);
  const double box = 0.2e-3 * 0.2e-3 * 0.4e-3;
  for (int k = 0; k < 4; k++) SF_CHECK_CLOSE(t, phi[k], 1.0, VOL_TOL(big_r) / box);
}

/* fields arrays for n cells (malloc'ed in one block) */
typedef struct fields_buf {
  double *block;
  sf_cg3_fields f;
} fields_buf;

static fields_buf fields_alloc(int n) {
  fields_buf b;
  b.block = calloc((size_t)24 * n, sizeof(double));
  double *p = b.block;
  b.f.phi = p;
  b.f.u = p + n;
  b.f.v = p + 2 * n;
  b.f.w = p + 3 * n;
  b.f.speed = p + 4 * n;
  for (int k = 0; k < 6; k++) {
    b.f.kin[k] = p + (5 + k) * n;
    b.f.con[k] = p + (11 + k) * n;
    b.f.stress[k] = p + (17 + k) * n;
  }
  b.f.p = p + 23 * n;
  return b;
}

static void uniform_translation_gives_the_velocity(sf_test *t) {
  double x[3 * NS], v[3 * NS], r[NS];
  random_spheres(NS, 4, 8e-3, 3.5e-3, x, v, r);
  const double V[3] = {0.13, -0.71, 0.029};
  for (int k = 0; k < NS; k++)
    for (int d = 0; d < 3; d++) v[3 * k + d] = V[d];
  const sf_cg3_spheres s = {NS, x, v, r};
  const double rho = 2500.0;
  for (int normal = 0; normal < 3; normal++) {
    const int n = 12;
    const sf_cg3_grid g = {normal, n, n, -1e-3, -1e-3, 0.8e-3, 0.8e-3, 1.0e-3, 2.5e-3};
    double *out = malloc((size_t)SF_CG3_WIDTH * n * n * sizeof(double));
    fields_buf b = fields_alloc(n * n);
    sf_cg3_sample(&g, &s, NULL, out);
    sf_cg3_fields_from_sums(&g, rho, out, &b.f);
    int filled = 0;
    for (int k = 0; k < n * n; k++) {
      if (!(b.f.phi[k] > 0.0)) {
        SF_CHECK(t, b.f.u[k] == 0.0 && b.f.speed[k] == 0.0);
        continue;
      }
      filled++;
      SF_CHECK_CLOSE(t, b.f.u[k], V[0], 1e-14 * fabs(V[0]));
      SF_CHECK_CLOSE(t, b.f.v[k], V[1], 1e-14 * fabs(V[1]));
      SF_CHECK_CLOSE(t, b.f.w[k], V[2], 1e-14 * fabs(V[2]));
      /* no fluctuation, no streaming stress: sum V v v - V u u cancels to round-off of
       * rho phi |V|^2 */
      for (int c = 0; c < 6; c++)
        SF_CHECK_CLOSE(t, b.f.kin[c][k], 0.0, 1e-13 * rho * b.f.phi[k] * 0.52);
    }
    SF_CHECK(t, filled > 10);
    free(out);
    free(b.block);
  }
  /* two streams: two spheres in one cell at +-U along x: u = 0, s_kin_xx = -rho 2 V_s U^2 / V */
  const double U = 0.3, rs[2] = {0.4e-3, 0.4e-3};
  const double xs[6] = {1e-3, 1e-3, 1e-3, 2e-3, 2e-3, 1e-3}, vs[6] = {U, 0, 0, -U, 0, 0};
  const sf_cg3_spheres two = {2, xs, vs, rs};
  const sf_cg3_grid g = {2, 1, 1, 0.0, 0.0, 3e-3, 3e-3, 0.0, 2e-3};
  double out[SF_CG3_WIDTH];
  fields_buf b = fields_alloc(1);
  sf_cg3_sample(&g, &two, NULL, out);
  sf_cg3_fields_from_sums(&g, rho, out, &b.f);
  const double Vbox = 3e-3 * 3e-3 * 2e-3,
               expect = -rho * 2.0 * sphere_volume(0.4e-3) * U * U / Vbox;
  SF_CHECK_CLOSE(t, b.f.u[0], 0.0, 1e-16);
  SF_CHECK_CLOSE(t, b.f.kin[0][0], expect, 1e-14 * fabs(expect));
  for (int c = 1; c < 6; c++) SF_CHECK_CLOSE(t, b.f.kin[c][0], 0.0, 1e-14 * fabs(expect));
  SF_CHECK_CLOSE(t, b.f.p[0], -expect / 3.0, 1e-14 * fabs(expect));
  free(b.block);
}

static void one_contact_gives_the_virial_stress(sf_test *t) {
  /* an inclined branch inside one box: s_con = -sym(f (x) l) / V */
  const double end[3] = {1.7e-3, 1.6e-3, 1.4e-3}, l[3] = {0.5e-3, 0.3e-3, -0.2e-3};
  const double F[3] = {-0.02, 0.05, 0.013};
  const sf_cg3_contacts c = {1, end, l, F};
  const sf_cg3_spheres none = {0, NULL, NULL, NULL};
  const double sym[6] = {
      F[0] * l[0], 0.5 * (F[0] * l[1] + F[1] * l[0]), 0.5 * (F[0] * l[2] + F[2] * l[0]),
      F[1] * l[1], 0.5 * (F[1] * l[2] + F[2] * l[1]), F[2] * l[2]};
  fields_buf b = fields_alloc(64);
  double out[SF_CG3_WIDTH * 64];
  {
    const sf_cg3_grid g = {2, 1, 1, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 2e-3};
    const double V = 1e-9;
    sf_cg3_sample(&g, &none, &c, out);
    sf_cg3_fields_from_sums(&g, 2500.0, out, &b.f);
    for (int k = 0; k < 6; k++) SF_CHECK_CLOSE(t, b.f.con[k][0], -sym[k] / V, 1e-14 * 1e5);
  }
  /* the slab's face z = 1.5 mm cuts the branch (z from 1.6 to 1.4 mm) in half */
  {
    const sf_cg3_grid g = {2, 1, 1, 1e-3, 1e-3, 1e-3, 1e-3, 1.5e-3, 2e-3};
    sf_cg3_sample(&g, &none, &c, out);
    for (int k = 0; k < 6; k++) SF_CHECK_CLOSE(t, out[10 + k], 0.5 * sym[k], 1e-16);
    /* and the slab below it the other half */
    const sf_cg3_grid below = {2, 1, 1, 1e-3, 1e-3, 1e-3, 1e-3, 1.0e-3, 1.5e-3};
    sf_cg3_sample(&below, &none, &c, out);
    for (int k = 0; k < 6; k++) SF_CHECK_CLOSE(t, out[10 + k], 0.5 * sym[k], 1e-16);
  }
  /* cells of 0.11 mm along the branch, each normal: the moments sum to the whole one, and a
   * cell gets its share of the length: sum of shares = 1 */
  for (int normal = 0; normal < 3; normal++) {
    const sf_cg3_grid g = {normal, 8, 8, 1.15e-3, 1.15e-3, 0.11e-3, 0.11e-3, 0.0, 3e-3};
    sf_cg3_sample(&g, &none, &c, out);
    double sum[6] = {0};
    for (int k = 0; k < 64; k++)
      for (int q = 0; q < 6; q++) sum[q] += out[SF_CG3_WIDTH * k + 10 + q];
    for (int q = 0; q < 6; q++) SF_CHECK_CLOSE(t, sum[q], sym[q], 1e-15 * fabs(sym[q]) + 1e-22);
  }
  free(b.block);
}

/* A column of N spheres of radius r stacked on the floor at (xc, zc): contact k joins sphere
 * k + 1 (i) to sphere k (j) and carries the weight of the N - 1 - k spheres above; the floor
 * carries all N. The contacts are built as a world's contact list (impulses = force dt) plus
 * one contact with r_n = 0 (skipped), and turned into forces by sf_cg3_contacts_of_step. */
enum { NCOL = 8 };

static void column_at_rest_carries_its_weight(sf_test *t) {
  const double r = 0.5e-3, rho = 2500.0, grav = 9.81, dt = 2e-4, W = 3.5e-3;
  const double m = rho * sphere_volume(r), weight = NCOL * m * grav;
  const double xc = 2.3e-3, zc = W / 2;
  double x[3 * NCOL], rr[NCOL];
  for (int k = 0; k < NCOL; k++) {
    x[3 * k] = xc;
    x[3 * k + 1] = r + 2 * r * k;
    x[3 * k + 2] = zc;
    rr[k] = r;
  }
  enum { NC = NCOL + 1 };
  int bi[NC], bj[NC];
  double frame[9 * NC], gap[NC], imp[3 * NC];
  for (int q = 0; q < NC; q++) {
    /* n = +y (from j below to i above), t1 = +z, t2 = +x: right-handed */
    const double fr[9] = {0, 1, 0, 0, 0, 1, 1, 0, 0};
    memcpy(frame + 9 * q, fr, sizeof fr);
    gap[q] = 0.0;
    imp[3 * q + 1] = imp[3 * q + 2] = 0.0;
    if (q == 0) { /* the floor (wall 0) under sphere 0 */
      bi[q] = 0;
      bj[q] = -1;
      imp[0] = weight * dt;
    } else if (q < NCOL) {
      bi[q] = q;
      bj[q] = q - 1;
      imp[3 * q] = (NCOL - q) * m * grav * dt;
    } else { /* an open contact with a tangential impulse left over: no force */
      bi[q] = NCOL - 1;
      bj[q] = -2;
      imp[3 * q] = 0.0;
      imp[3 * q + 1] = 1.0;
    }
  }
  const sf_spheres_contacts wc = {NC, bi, bj, frame, gap, imp};
  double end[3 * NC], branch[3 * NC], force[3 * NC];
  const int nact = sf_cg3_contacts_of_step(&wc, x, rr, dt, end, branch, force);
  SF_CHECK_INT(t, nact, NCOL);
  SF_CHECK_CLOSE(t, branch[1], r, 1e-18);
  SF_CHECK_CLOSE(t, force[1], weight, 1e-12 * weight);
  const sf_cg3_contacts c = {nact, end, branch, force};
  const sf_cg3_spheres s = {NCOL, x, NULL, rr};
  /* rows of 0.7 r from the floor, not aligned with the centres; cells of 1.2 mm across x; the
   * whole thickness, and the mid-plane slab of half-width a = 0.6 r holding the column */
  const double dy = 0.7 * r, dxc = 1.2e-3;
  const int n1 = 4, n2 = (int)ceil(2 * r * NCOL / dy) + 1;
  double *out = malloc((size_t)SF_CG3_WIDTH * n1 * n2 * sizeof(double));
  fields_buf b = fields_alloc(n1 * n2);
  const double slabs[2][2] = {{0.0, W}, {zc - 0.6 * r, zc + 0.6 * r}};
  double worst = 0.0;
  for (int sl = 0; sl < 2; sl++) {
    const double thick = slabs[sl][1] - slabs[sl][0];
    const sf_cg3_grid g = {2, n1, n2, 0.0, 0.0, dxc, dy, slabs[sl][0], slabs[sl][1]};
    sf_cg3_sample(&g, &s, &c, out);
    sf_cg3_fields_from_sums(&g, rho, out, &b.f);
    for (int j = 0; j < n2; j++) {
      double integral = 0.0; /* sum over the row of s_yy times the cut's area per cell */
      for (int i = 0; i < n1; i++) integral += b.f.stress[3][j * n1 + i] * dxc * thick;
      /* the force across the cut at height Y: N m g below the first centre, then the weight
       * of the centres above Y; its mean over the row [ya, yb] */
      const double ya = j * dy, yb = ya + dy;
      double expect = 0.0;
      for (int k = 0; k <= NCOL; k++) {
        const double lo = k == 0 ? 0.0 : x[3 * (k - 1) + 1],
                     hi = k < NCOL ? x[3 * k + 1] : INFINITY;
        const double overlap = fmin(hi, yb) - fmax(lo, ya);
        if (overlap > 0.0) expect += overlap * (NCOL - k) * m * grav;
      }
      expect /= dy;
      worst = fmax(worst, fabs(integral + expect));
      SF_CHECK_CLOSE(t, integral, -expect, 1e-12 * weight);
      /* at rest: no kinetic stress; only s_yy of the contact stress */
      for (int i = 0; i < n1; i++) {
        SF_CHECK(t, b.f.kin[3][j * n1 + i] == 0.0);
        SF_CHECK(t, b.f.con[0][j * n1 + i] == 0.0 && b.f.con[1][j * n1 + i] == 0.0);
      }
    }
  }
  printf("  column of %d: largest |row integral of s_yy + force across| = %.2g of the weight\n",
         NCOL, worst / weight);
  free(out);
  free(b.block);
}

/* A world's contact list as forces: f = (r_n n + r_t1 t1 + r_t2 t2) / dt on body i, the
 * branch x_i - x_j, or (r_i + gap) n for a wall; open contacts (r_n = 0) are left out. */
static void contacts_of_step_give_forces_and_branches(sf_test *t) {
  const double x[6] = {1e-3, 2e-3, 3e-3, 1.5e-3, 1.1e-3, 3.2e-3}, r[2] = {0.5e-3, 0.6e-3};
  const double dt = 1e-4, g = -2e-6;
  const int bi[3] = {1, 0, 1}, bj[3] = {0, -3, -1};
  /* contact 0 and 1: n = (0, 1, 0), t1 = (0, 0, 1), t2 = (1, 0, 0); contact 2 open */
  double frame[27] = {0};
  for (int q = 0; q < 3; q++) {
    frame[9 * q + 1] = 1.0;
    frame[9 * q + 5] = 1.0;
    frame[9 * q + 6] = 1.0;
  }
  const double gap[3] = {0.0, g, 0.0};
  const double imp[9] = {2.0 * dt, 0.3 * dt, -0.5 * dt, 1.0 * dt, 0.0, 0.25 * dt, 0.0, dt, dt};
  const sf_spheres_contacts c = {3, bi, bj, frame, gap, imp};
  double end[9], branch[9], force[9];
  SF_CHECK_INT(t, sf_cg3_contacts_of_step(&c, x, r, dt, end, branch, force), 2);
  const double f0[3] = {-0.5, 2.0, 0.3}, l0[3] = {0.5e-3, -0.9e-3, 0.2e-3};
  const double f1[3] = {0.25, 1.0, 0.0}, l1[3] = {0.0, r[0] + g, 0.0};
  for (int d = 0; d < 3; d++) {
    SF_CHECK_CLOSE(t, force[d], f0[d], 1e-14);
    SF_CHECK_CLOSE(t, branch[d], l0[d], 1e-18);
    SF_CHECK_CLOSE(t, end[d], x[3 + d], 0.0);
    SF_CHECK_CLOSE(t, force[3 + d], f1[d], 1e-14);
    SF_CHECK_CLOSE(t, branch[3 + d], l1[d], 1e-18);
    SF_CHECK_CLOSE(t, end[3 + d], x[d], 0.0);
  }
}

/* The same cut on a column the sphere world holds at rest on its floor (radii alternating
 * 0.5 and 0.6 mm, touching): its contacts, as sf_cg3_contacts_of_step turns them into forces
 * and branches (normals from j to i, the wall's branch from its contact point), carry the
 * weight above each cut, to the solver's tolerance. */
static void solved_column_carries_its_weight(sf_test *t) {
  enum { N = 6 };
  sf_spheres_params p = sf_spheres_default_params();
  p.capacity = N;
  p.max_radius = 0.6e-3;
  p.theta = 1.0;
  p.tolerance = 1e-12;
  p.max_iterations = 100000;
  for (int a = 0; a < 3; a++) {
    p.lo[a] = -0.05;
    p.hi[a] = 0.05;
  }
  sf_spheres *w = NULL;
  sf_error err;
  SF_CHECK(t, sf_spheres_create(&p, &w, &err) == SF_OK);
  if (!w) return;
  const double o[3] = {0, 0, 0}, n[3] = {0, 1, 0}, e1[3] = {0, 0, 1};
  sf_shape3 floor;
  SF_CHECK(t, sf_shape3_plate(o, n, e1, -INFINITY, INFINITY, -INFINITY, INFINITY, 0.5e-3, &floor,
                              &err) == SF_OK);
  SF_CHECK(t, sf_spheres_add_wall(w, &floor, 0.5) == 0);
  double y = 0.0, weight = 0.0, wk[N];
  const double W = 3.5e-3, xc = 1.3e-3;
  for (int k = 0; k < N; k++) {
    const double r = k % 2 ? 0.6e-3 : 0.5e-3;
    y += r;
    const double x[3] = {xc, y, W / 2};
    y += r;
    SF_CHECK(t, sf_spheres_add(w, x, r, NULL, &err) == SF_OK);
  }
  sf_spheres_step_stats st;
  for (int s = 0; s < 20; s++) SF_CHECK(t, sf_spheres_step(w, &st, &err) == SF_OK);
  SF_CHECK(t, st.solve.converged);
  const sf_spheres_bodies b = sf_spheres_get_bodies(w);
  const sf_spheres_contacts wc = sf_spheres_get_contacts(w);
  for (int k = 0; k < N; k++) {
    wk[k] = b.m[k] * 9.81;
    weight += wk[k];
  }
  double end[3 * 16], branch[3 * 16], force[3 * 16];
  SF_CHECK(t, wc.n <= 16);
  const int nact = sf_cg3_contacts_of_step(&wc, b.x, b.r, p.dt, end, branch, force);
  SF_CHECK_INT(t, nact, N);
  const sf_cg3_contacts c = {nact, end, branch, force};
  const sf_cg3_spheres s = {N, b.x, b.v, b.r};
  const double dy = 0.37e-3, dxc = 1.0e-3;
  enum { N1 = 3, N2 = 20 };
  double out[SF_CG3_WIDTH * N1 * N2];
  fields_buf fb = fields_alloc(N1 * N2);
  const sf_cg3_grid g = {2, N1, N2, 0.0, 0.0, dxc, dy, 0.0, W};
  sf_cg3_sample(&g, &s, &c, out);
  sf_cg3_fields_from_sums(&g, p.rho, out, &fb.f);
  double worst = 0.0;
  for (int j = 0; j < N2; j++) {
    double integral = 0.0;
    for (int i = 0; i < N1; i++) integral += fb.f.stress[3][j * N1 + i] * dxc * W;
    const double ya = j * dy, yb = ya + dy;
    double expect = 0.0;
    for (int k = 0; k <= N; k++) { /* [centre k - 1, centre k): the weight of k .. N - 1 */
      const double lo = k == 0 ? 0.0 : b.x[3 * (k - 1) + 1], hi = k < N ? b.x[3 * k + 1] : INFINITY;
      const double overlap = fmin(hi, yb) - fmax(lo, ya);
      double above = 0.0;
      for (int q = k; q < N; q++) above += wk[q];
      if (overlap > 0.0) expect += overlap * above;
    }
    expect /= dy;
    worst = fmax(worst, fabs(integral + expect));
  }
  printf(
      "  solved column of %d: largest |row integral of s_yy + weight above| = %.2g of the "
      "weight\n",
      N, worst / weight);
  SF_CHECK(t, worst <= 1e-9 * weight);
  free(fb.block);
  sf_spheres_destroy(&w);
}

/* ---- Outlet: crossing counts of a synthetic stream ------------------------------------------ */

static void outlet_flux_of_a_uniform_stream(sf_test *t) {
  /* window y in [5, 11] mm, z in [0, 3.5] mm, 6 x 2 bins; in each bin four lines of spheres
   * along x (2 in y by 2 in z), spacing delta along x, two lines at U_b and two at 2 U_b,
   * U_b = (1 + b) 1 cm/s. Over T = 1.2 s a line at speed U delivers exactly U T / delta
   * spheres (an integer), so the flux is 6 m U_b / (delta A) and the mass-weighted velocity
   * (2 U U + 2 (2U) 2U) / (2 U + 2 (2U)) = 5 U_b / 3: the flux-weighted mean, not the
   * lines' mean 1.5 U_b. */
  const sf_cg3_window win = {6, 2, 5e-3, 6e-3, 0.0, 3.5e-3};
  const double delta = 1.2e-3, T = 1.2, m = 1.9e-6;
  const double by = win.D / win.ny, bz = win.W / win.nz, A = by * bz;
  double sums[SF_CG3_OUT_WIDTH * 12] = {0}, thick[SF_CG3_OUT_WIDTH * 6] = {0};
  const sf_cg3_window win1 = {6, 1, 5e-3, 6e-3, 0.0, 3.5e-3};
  double total = 0.0;
  for (int l = 0; l < win.nz; l++)
    for (int j = 0; j < win.ny; j++) {
      const int b = l * win.ny + j;
      const double Ub = (1 + b) * 0.01;
      for (int line = 0; line < 4; line++) {
        const double y = win.y0 + (j + 0.25 + 0.5 * (line % 2)) * by,
                     z = win.z0 + (l + 0.25 + 0.5 * (line / 2)) * bz;
        const double U = line % 2 ? 2.0 * Ub : Ub;
        /* spheres at delta (n + 1/2) behind the outlet plane, crossing at delta (n + 1/2)/U */
        for (int n = 0;; n++) {
          const double tc = delta * (n + 0.5) / U;
          if (!(tc < T)) break;
          const double vel[3] = {U, 0.0, 0.0};
          SF_CHECK(t, sf_cg3_outlet_add(&win, y, z, m, vel, sums));
          SF_CHECK(t, sf_cg3_outlet_add(&win1, y, z, m, vel, thick));
          total += m;
        }
      }
    }
  const double v0[3] = {1.0, 0.0, 0.0};
  SF_CHECK(t, !sf_cg3_outlet_add(&win, 4.9e-3, 1e-3, m, v0, sums));
  SF_CHECK(t, !sf_cg3_outlet_add(&win, 6e-3, 3.6e-3, m, v0, sums));
  double flux[12], vel[36];
  sf_cg3_outlet_profiles(&win, sums, T, flux, vel);
  double mass_rate = 0.0;
  for (int b = 0; b < 12; b++) {
    const double Ub = (1 + b) * 0.01;
    SF_CHECK_CLOSE(t, flux[b], 6.0 * m * Ub / (delta * A), 1e-12 * flux[b]);
    SF_CHECK_CLOSE(t, vel[3 * b], 5.0 * Ub / 3.0, 1e-14);
    SF_CHECK(t, vel[3 * b + 1] == 0.0 && vel[3 * b + 2] == 0.0);
    mass_rate += flux[b] * A;
  }
  SF_CHECK_CLOSE(t, mass_rate, total / T, 1e-12 * total / T);
  /* thickness-averaged profile: the mean of the two z bins' fluxes */
  double flux1[6];
  sf_cg3_outlet_profiles(&win1, thick, T, flux1, NULL);
  for (int j = 0; j < 6; j++)
    SF_CHECK_CLOSE(t, flux1[j], 0.5 * (flux[j] + flux[6 + j]), 1e-12 * flux1[j]);
  /* an empty bin: flux 0, velocity NaN */
  double empty[SF_CG3_OUT_WIDTH * 6] = {0}, f0[6], v0s[18];
  sf_cg3_outlet_profiles(&win1, empty, T, f0, v0s);
  SF_CHECK(t, f0[2] == 0.0 && isnan(v0s[6]));
}

/* ---- Free surface and stagnant zone --------------------------------------------------------- */

static void surface_is_the_top_of_loaded_spheres(sf_test *t) {
  /* 3 x 2 column bins of 2 mm x 1.75 mm; spheres inside their bins (fill exact); sphere 6 in
   * bin 0 flies above the others with no contact and is not the surface */
  const double r = 0.4e-3;
  const double x[] = {1e-3,   1e-3,   0.5e-3, 3e-3,   2e-3,   0.9e-3, 5e-3,
                      1.5e-3, 0.8e-3, 1e-3,   3e-3,   2.6e-3, 3e-3,   4e-3,
                      2.7e-3, 5e-3,   1.2e-3, 2.6e-3, 1e-3,   9e-3,   0.9e-3};
  const double rr[7] = {r, r, r, r, r, r, r};
  const sf_cg3_spheres s = {7, x, NULL, rr};
  /* loaded: 0, 1, 2 on the floor, 4 on 5; sphere 3 (bin 3) has an open contact only */
  const int bi[5] = {0, 1, 2, 4, 3}, bj[5] = {-1, -1, -1, 5, -1};
  double frame[45] = {0}, gap[5] = {0}, imp[15] = {0};
  imp[0] = imp[3] = imp[6] = imp[9] = 1e-6;
  imp[12] = 0.0; /* sphere 3's contact is open: bin (0, 1) has no surface */
  const sf_spheres_contacts c = {5, bi, bj, frame, gap, imp};
  double top[6], fill[6];
  const double phi_b = 0.55, dx = 2e-3, dz = 1.75e-3;
  sf_cg3_surface(&s, &c, 3, 0.0, dx, 2, 0.0, dz, phi_b, top, fill);
  SF_CHECK_CLOSE(t, top[0], 1e-3 + r, 1e-18);
  SF_CHECK_CLOSE(t, top[1], 2e-3 + r, 1e-18);
  SF_CHECK_CLOSE(t, top[2], 1.5e-3 + r, 1e-18);
  SF_CHECK(t, top[3] == 0.0);
  SF_CHECK_CLOSE(t, top[4], 4e-3 + r, 1e-18);
  SF_CHECK_CLOSE(t, top[5], 1.2e-3 + r, 1e-18);
  const double one = sphere_volume(r) / (phi_b * dx * dz);
  const double count[6] = {2, 1, 1, 1, 1, 1};
  for (int b = 0; b < 6; b++) SF_CHECK_CLOSE(t, fill[b], count[b] * one, 1e-14 * one);
  /* h(x) over the thickness: one bin across z */
  double top1[3];
  sf_cg3_surface(&s, &c, 3, 0.0, dx, 1, 0.0, 3.5e-3, phi_b, top1, NULL);
  SF_CHECK_CLOSE(t, top1[1], 4e-3 + r, 1e-18);
  SF_CHECK_CLOSE(t, top1[0], 1e-3 + r, 1e-18);
}

static void stagnant_zone_of_a_linear_field(sf_test *t) {
  /* 4 x 10 cells of 1 mm from y0 = 0; grains in the bottom 7 rows; speed a y_centre in columns
   * 0 .. 2 (column i: a = (1 + i) 0.1 s^-1), 0 in column 3. Threshold 0.25 mm/s: the speed is
   * linear, so the interpolated height is exactly threshold / a in a column where it lies
   * inside the grains; column 3 never reaches it: the layer ends at the grains' top (7 mm),
   * half-way to the first empty centre counted as moving at 2 thresholds. */
  enum { N1 = 4, N2 = 10 };
  const sf_cg3_grid g = {2, N1, N2, 0.0, 0.0, 1e-3, 1e-3, 0.0, 3.5e-3};
  double phi[N1 * N2], speed[N1 * N2], work[N1 * N2], height[N1];
  unsigned char st[N1 * N2];
  for (int j = 0; j < N2; j++)
    for (int i = 0; i < N1; i++) {
      const double yc = (j + 0.5) * 1e-3;
      phi[j * N1 + i] = j < 7 ? 0.58 : 0.01;
      speed[j * N1 + i] = i < 3 ? (1 + i) * 0.1 * yc : 0.0;
    }
  const double thr = 0.25e-3, phi_min = 0.29;
  sf_cg3_stagnant(&g, phi, speed, phi_min, thr, st, height, work);
  for (int i = 0; i < 3; i++) SF_CHECK_CLOSE(t, height[i], thr / ((1 + i) * 0.1), 1e-15);
  SF_CHECK_CLOSE(t, height[3], 7e-3, 1e-15);
  int count = 0;
  for (int k = 0; k < N1 * N2; k++) count += st[k];
  /* column 0: centres below 2.5 mm (rows 0, 1); column 1: below 1.25 mm (row 0); column 2:
   * below 0.833 mm (row 0); column 3: the 7 grain rows; the empty cells never */
  SF_CHECK_INT(t, count, 2 + 1 + 1 + 7);
  SF_CHECK(t, st[8 * N1 + 3] == 0);
}

int main(int argc, char **argv) {
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(sphere_box_volume_is_exact),
      SF_TEST_ENTRY(sphere_cylinder_volume_is_exact),
      SF_TEST_ENTRY(volume_is_conserved_on_tilings),
      SF_TEST_ENTRY(uniform_translation_gives_the_velocity),
      SF_TEST_ENTRY(one_contact_gives_the_virial_stress),
      SF_TEST_ENTRY(column_at_rest_carries_its_weight),
      SF_TEST_ENTRY(solved_column_carries_its_weight),
      SF_TEST_ENTRY(contacts_of_step_give_forces_and_branches),
      SF_TEST_ENTRY(outlet_flux_of_a_uniform_stream),
      SF_TEST_ENTRY(surface_is_the_top_of_loaded_spheres),
      SF_TEST_ENTRY(stagnant_zone_of_a_linear_field),
  };
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
