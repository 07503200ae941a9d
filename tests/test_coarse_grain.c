/* test_coarse_grain.c — coarse-grained fields of disk packings (coarse_grain.h) against exact
 * answers: disk–cell areas (a disk inside a cell, on a cell corner, cut by a face, and any
 * rectangle against an independent quadrature), conservation of the grains' area with
 * phi <= 1 on a dense random packing (where binning by centre gives phi > 1), the virial
 * stress of one contact, the kinetic stress of two streams, the vertical stress across
 * horizontal cuts of a column at rest (exact forces, and the forces the contact solver finds),
 * and the free surface of a layer. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sf_test.h"
#include "siloflow/coarse_grain.h"
#include "siloflow/discrete.h"
#include "siloflow/rng.h"

static const double pi = 3.14159265358979323846;

/* Area of the disk (xc, yc, R) in [xa, xb] x [ya, yb] by Gauss–Legendre quadrature in
 * x = xc + R sin(theta) (no square-root singularity), the interval split at every kink of
 * the chord length: an answer independent of the closed form under test. */
static double chord_in_band(double x, double xc, double yc, double R, double ya, double yb) {
  double s = sqrt(fmax(0.0, R * R - (x - xc) * (x - xc)));
  double lo = fmax(yc - s, ya), hi = fmin(yc + s, yb);
  return hi > lo ? hi - lo : 0.0;
}

static double quadrature_area(double xc, double yc, double R, double xa, double xb, double ya,
                              double yb) {
  static const double gx[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                               0.9061798459386640};
  static const double gw[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                               0.4786286704993665, 0.2369268850561891};
  double t0 = asin(fmax(-1.0, fmin(1.0, (xa - xc) / R))),
         t1 = asin(fmax(-1.0, fmin(1.0, (xb - xc) / R)));
  if (t1 <= t0) return 0.0;
  /* kinks: where yc +- R cos(theta) crosses ya or yb */
  double cuts[8];
  int nc = 0;
  cuts[nc++] = t0;
  cuts[nc++] = t1;
  const double levels[2] = {ya, yb};
  for (int k = 0; k < 2; k++) {
    double q = fabs(levels[k] - yc) / R;
    if (q < 1.0)
      for (int sgn = -1; sgn <= 1; sgn += 2) {
        double th = sgn * acos(q);
        if (th > t0 && th < t1) cuts[nc++] = th;
      }
  }
  for (int a = 1; a < nc; a++)
    for (int b = a; b > 0 && cuts[b] < cuts[b - 1]; b--) {
      double tmp = cuts[b];
      cuts[b] = cuts[b - 1];
      cuts[b - 1] = tmp;
    }
  double area = 0.0;
  for (int seg = 0; seg + 1 < nc; seg++) {
    const int sub = 200;
    double h = (cuts[seg + 1] - cuts[seg]) / sub;
    for (int m = 0; m < sub; m++) {
      double mid = cuts[seg] + (m + 0.5) * h;
      for (int g = 0; g < 5; g++) {
        double th = mid + 0.5 * h * gx[g];
        double x = xc + R * sin(th);
        area += 0.5 * h * gw[g] * chord_in_band(x, xc, yc, R, ya, yb) * R * cos(th);
      }
    }
  }
  return area;
}

/* Round-off of a sum of areas of order R^2: a few ulps per term. */
#define AREA_TOL(R) (1e-14 * (R) * (R))

static void disk_cell_area_is_exact(sf_test *t) {
  const double R = 1e-3;
  /* inside a cell: the whole disk */
  SF_CHECK_CLOSE(t, sf_cg_disk_rect_area(0.5e-2, 0.5e-2, R, 0.0, 1e-2, 0.0, 1e-2), pi * R * R,
                 AREA_TOL(R));
  /* centred on a corner: a quarter in each of the four cells */
  for (int q = 0; q < 4; q++) {
    double xa = q % 2 ? 0.0 : -1e-2, ya = q / 2 ? 0.0 : -1e-2;
    SF_CHECK_CLOSE(t, sf_cg_disk_rect_area(0.0, 0.0, R, xa, xa + 1e-2, ya, ya + 1e-2),
                   0.25 * pi * R * R, AREA_TOL(R));
  }
  /* cut by a vertical face at distance delta from the centre: the circular segment
   * R^2 acos(delta/R) - delta sqrt(R^2 - delta^2) lies beyond it */
  for (int k = 0; k <= 10; k++) {
    double delta = (k - 5) * 0.19 * R, xface = 2e-3 + delta;
    double beyond = sf_cg_disk_rect_area(2e-3, 3e-3, R, xface, 1.0, -1.0, 1.0);
    double seg =
        delta >= 0 ? R * R * acos(delta / R) - delta * sqrt(R * R - delta * delta)
                   : pi * R * R - (R * R * acos(-delta / R) + delta * sqrt(R * R - delta * delta));
    SF_CHECK_CLOSE(t, beyond, seg, AREA_TOL(R));
  }
  /* a face that touches the disk to a few ulps (a disk resting on a wall): the segment beyond
   * it is below 1e-20 of the disk, so the area inside is the whole disk to round-off (with
   * sqrt(R^2 - x^2) and asin(x / R) it lost up to 3e-9 of it) */
  double touch = 0.0;
  for (int k = 0; k <= 40; k++) {
    const double xc = 0.0350475, yc = 0.0227304, r = 0.000952485;
    const double xb = xc + r * (1.0 - k * 1e-16), yb = yc + r * (1.0 - k * 3e-16);
    touch =
        fmax(touch, fabs(sf_cg_disk_rect_area(xc, yc, r, 0.0, xb, 0.0, 1.0) / (pi * r * r) - 1));
    touch =
        fmax(touch, fabs(sf_cg_disk_rect_area(xc, yc, r, 0.0, 1.0, 0.0, yb) / (pi * r * r) - 1));
  }
  printf("  disk touching a face to a few ulps: relative area error %.2g\n", touch);
  SF_CHECK(t, touch <= 1e-14);
  /* any rectangle (straddling a corner, thin slabs, inside the disk) against the quadrature */
  sf_rng *rng = sf_rng_create(5);
  double worst = 0.0;
  for (int k = 0; k < 200; k++) {
    double xa = sf_rng_uniform_range(rng, -1.5 * R, 1.2 * R),
           ya = sf_rng_uniform_range(rng, -1.5 * R, 1.2 * R);
    double xb = xa + sf_rng_uniform_range(rng, 0.01 * R, 2.5 * R),
           yb = ya + sf_rng_uniform_range(rng, 0.01 * R, 2.5 * R);
    double exact = sf_cg_disk_rect_area(0.0, 0.0, R, xa, xb, ya, yb);
    double quad = quadrature_area(0.0, 0.0, R, xa, xb, ya, yb);
    worst = fmax(worst, fabs(exact - quad));
  }
  sf_rng_destroy(&rng);
  printf("  largest difference to the quadrature: %.3g of the disk's area\n", worst / (pi * R * R));
  /* the 5-point rule on 200 panels per smooth piece: error ~1e-15 of the area */
  SF_CHECK(t, worst <= 1e-12 * pi * R * R);
}

/* A dense random packing: disks of diameters uniform in [0.9, 1.1] d on a jittered
 * hexagonal lattice of pitch 1.12 d (phi about 0.73), none overlapping: each centre moves by
 * less than (1.12 - 1.1) d / 2 from its lattice site. */
typedef struct packing {
  int n;
  double x[2000], y[2000], r[2000], m[2000], vx[2000], vy[2000], w[2000];
} packing;

static void dense_packing(packing *p, int cols, int rows, double d, double rho) {
  sf_rng *rng = sf_rng_create(11);
  const double a = 1.12 * d;
  p->n = 0;
  for (int j = 0; j < rows; j++)
    for (int i = 0; i < cols; i++) {
      int k = p->n++;
      double r = 0.5 * d * sf_rng_uniform_range(rng, 0.9, 1.1);
      /* jitter: |displacement| <= sqrt(2) room < (a - 1.1 d) / 2, so that two neighbours
       * (r_i + r_j <= 1.1 d) never overlap */
      double room = 0.5 * (a - 1.1 * d) / sqrt(2.0) * 0.99;
      p->x[k] = (i + 0.5 + 0.5 * (j % 2)) * a + sf_rng_uniform_range(rng, -room, room);
      p->y[k] = (j + 0.5) * a * sqrt(3.0) / 2.0 + sf_rng_uniform_range(rng, -room, room);
      p->r[k] = r;
      p->m[k] = rho * pi * r * r;
      p->vx[k] = sf_rng_uniform_range(rng, -0.1, 0.1);
      p->vy[k] = sf_rng_uniform_range(rng, -0.1, 0.1);
      p->w[k] = 0.0;
    }
  sf_rng_destroy(&rng);
}

static sf_dem_bodies bodies_of(packing *p) {
  return (sf_dem_bodies){p->n, p->x, p->y, p->vx, p->vy, p->w, p->r, p->m};
}

static void phi_conserves_area_and_stays_below_one(sf_test *t) {
  static packing p;
  const double d = 2e-3;
  dense_packing(&p, 30, 40, d, 2500);
  double total = 0.0;
  for (int k = 0; k < p.n; k++) total += pi * p.r[k] * p.r[k];
  /* cells of size d, of 0.3 d (many lie entirely inside one disk: phi = 1) and of 0.08 d (a
   * disk spans more cells than the table of corners holds: cell by cell) */
  const double sizes[3] = {d, 0.3 * d, 0.08 * d};
  for (int s = 0; s < 3; s++) {
    const double h = sizes[s];
    sf_cg_grid g = {(int)ceil(36 * d / h), (int)ceil(40 * d / h), -d, -d, h, h};
    const size_t nc = (size_t)g.nx * g.ny;
    double *sums = malloc(nc * SF_CG_WIDTH * sizeof *sums);
    double *centre = calloc(nc, sizeof *centre);
    sf_dem_bodies b = bodies_of(&p);
    sf_cg_sample(&g, &b, NULL, 1e-3, sums);
    double sum = 0.0, phi_max = 0.0, centre_max = 0.0;
    for (size_t k = 0; k < nc; k++) {
      sum += sums[SF_CG_WIDTH * k];
      phi_max = fmax(phi_max, sums[SF_CG_WIDTH * k] / (h * h));
    }
    /* binning by centre, the old method, for comparison */
    for (int k = 0; k < p.n; k++) {
      int i = (int)floor((p.x[k] - g.x0) / h), j = (int)floor((p.y[k] - g.y0) / h);
      centre[(size_t)j * g.nx + i] += pi * p.r[k] * p.r[k] / (h * h);
    }
    for (size_t k = 0; k < nc; k++) centre_max = fmax(centre_max, centre[k]);
    printf("  cells of %.2g d: sum phi A / disk area - 1 = %.2e, max phi %.6f (by centre: %.3f)\n",
           h / d, sum / total - 1.0, phi_max, centre_max);
    /* conserved to round-off: a few ulps of r^2 per cell a disk covers ((1.1 d / h + 1)^2
     * cells: 4 to 210 here) */
    const double per_disk = (1.1 * d / h + 1.0) * (1.1 * d / h + 1.0);
    SF_CHECK_REL(t, sum, total, 1e-14 * per_disk);
    /* disks that do not overlap cover at most the whole cell; small cells inside a disk are
     * covered exactly */
    SF_CHECK(t, phi_max <= 1.0 + 1e-13);
    if (s >= 1) SF_CHECK(t, phi_max >= 1.0 - 1e-13);
    if (s == 0) SF_CHECK(t, centre_max > 1.0); /* the artefact the exact areas remove */
    free(sums);
    free(centre);
  }
}

/* Fields of a single sample (helper: allocates the arrays). */
typedef struct field_set {
  double *mem;
  sf_cg_fields f;
} field_set;

static void fields_alloc(field_set *s, size_t nc) {
  s->mem = calloc(15 * nc, sizeof(double));
  double *m = s->mem;
  s->f = (sf_cg_fields){m,           m + nc,      m + 2 * nc,  m + 3 * nc, m + 4 * nc,
                        m + 5 * nc,  m + 6 * nc,  m + 7 * nc,  m + 8 * nc, m + 9 * nc,
                        m + 10 * nc, m + 11 * nc, m + 12 * nc, m + 13 * nc};
}

/* Two disks in contact (branch l = x_j - x_i at 30 degrees) inside one cell, normal and
 * tangential impulses given: the contact stress is the virial F (x) l / A, symmetrised (F the
 * force on i). A branch cut in half by a cell face gives half of it to each cell. */
static void one_contact_gives_the_virial_stress(sf_test *t) {
  const double r = 1e-3, dt = 1e-3, A = 1e-4;
  const double ang = pi / 6.0, nx = cos(ang), ny = sin(ang); /* from j to i */
  packing p = {0};
  p.n = 2;
  p.x[1] = 5e-3;
  p.y[1] = 5e-3;
  p.x[0] = p.x[1] + 2 * r * nx;
  p.y[0] = p.y[1] + 2 * r * ny;
  p.r[0] = p.r[1] = r;
  p.m[0] = p.m[1] = 2500 * pi * r * r;
  const int bi[1] = {0}, bj[1] = {1};
  const double cnx[1] = {nx}, cny[1] = {ny}, gap[1] = {0.0}, rn[1] = {3e-4}, rt[1] = {-1e-4};
  sf_dem_contacts c = {1, bi, bj, cnx, cny, gap, rn, rt};
  sf_dem_bodies b = bodies_of(&p);
  sf_cg_grid g = {1, 1, 0.0, 0.0, 1e-2, 1e-2};
  double sums[SF_CG_WIDTH];
  sf_cg_sample(&g, &b, &c, dt, sums);
  field_set fs;
  fields_alloc(&fs, 1);
  sf_cg_fields_from_sums(&g, 2500, sums, &fs.f);
  const double Fx = (rn[0] * nx - rt[0] * ny) / dt, Fy = (rn[0] * ny + rt[0] * nx) / dt;
  const double lx = p.x[1] - p.x[0], ly = p.y[1] - p.y[0];
  const double tol = 1e-12 * hypot(Fx, Fy) * 2 * r / A;
  SF_CHECK_CLOSE(t, fs.f.con_xx[0], Fx * lx / A, tol);
  SF_CHECK_CLOSE(t, fs.f.con_yy[0], Fy * ly / A, tol);
  SF_CHECK_CLOSE(t, fs.f.con_xy[0], 0.5 * (Fx * ly + Fy * lx) / A, tol);
  /* compression: the normal stress along the branch is negative, p > 0 */
  SF_CHECK(t, fs.f.p[0] > 0.0);
  SF_CHECK_CLOSE(t, fs.f.kin_xx[0], 0.0, 0.0); /* at rest */
  free(fs.mem);
  /* a horizontal branch from x = 0.8 h to 1.2 h: half in each of two cells */
  p.x[1] = 0.8e-2;
  p.y[1] = 0.5e-2;
  p.x[0] = 0.8e-2 + 2 * r * 2; /* r = 1 mm: the disks of radius 2 mm touch */
  p.y[0] = 0.5e-2;
  p.r[0] = p.r[1] = 2 * r;
  const double hn[1] = {1.0}, hy[1] = {0.0};
  sf_dem_contacts ch = {1, bi, bj, hn, hy, gap, rn, rt};
  sf_cg_grid g2 = {2, 1, 0.0, 0.0, 1e-2, 1e-2};
  double sums2[2 * SF_CG_WIDTH];
  b = bodies_of(&p);
  sf_cg_sample(&g2, &b, &ch, dt, sums2);
  const double mxx = (rn[0] / dt) * (p.x[0] - p.x[1]);
  SF_CHECK_CLOSE(t, sums2[6], 0.5 * mxx, 1e-12 * mxx);
  SF_CHECK_CLOSE(t, sums2[SF_CG_WIDTH + 6], 0.5 * mxx, 1e-12 * mxx);
}

/* Two streams of equal disks in one cell, +V and -V along x: the mean velocity is 0 and the
 * kinetic stress is -(sum m V^2)/A in xx, 0 elsewhere; all moving together: 0. */
static void two_streams_give_the_kinetic_stress(sf_test *t) {
  packing p = {0};
  const double r = 1e-3, V = 0.3, A = 1e-4;
  p.n = 4;
  for (int k = 0; k < 4; k++) {
    p.x[k] = (2 + 2 * (k % 2)) * 1e-3 + 1e-3;
    p.y[k] = (2 + 3 * (k / 2)) * 1e-3 + 1e-3;
    p.r[k] = r;
    p.m[k] = 2500 * pi * r * r;
    p.vx[k] = k % 2 ? V : -V;
  }
  sf_cg_grid g = {1, 1, 0.0, 0.0, 1e-2, 1e-2};
  double sums[SF_CG_WIDTH];
  sf_dem_bodies b = bodies_of(&p);
  sf_cg_sample(&g, &b, NULL, 1e-3, sums);
  field_set fs;
  fields_alloc(&fs, 1);
  sf_cg_fields_from_sums(&g, 2500, sums, &fs.f);
  const double expect = -4 * p.m[0] * V * V / A;
  SF_CHECK_CLOSE(t, fs.f.u[0], 0.0, 1e-15);
  SF_CHECK_CLOSE(t, fs.f.kin_xx[0], expect, 1e-12 * fabs(expect));
  SF_CHECK_CLOSE(t, fs.f.kin_xy[0], 0.0, 1e-12 * fabs(expect));
  SF_CHECK_CLOSE(t, fs.f.kin_yy[0], 0.0, 1e-12 * fabs(expect));
  SF_CHECK_CLOSE(t, fs.f.phi[0], 4 * pi * r * r / A, 1e-14);
  for (int k = 0; k < 4; k++) p.vx[k] = V;
  sf_cg_sample(&g, &b, NULL, 1e-3, sums);
  sf_cg_fields_from_sums(&g, 2500, sums, &fs.f);
  SF_CHECK_CLOSE(t, fs.f.u[0], V, 1e-15);
  SF_CHECK_CLOSE(t, fs.f.kin_xx[0], 0.0, 1e-12 * fabs(expect));
  free(fs.mem);
}

/* Integral of s_yy over row j of the grid (sum over the row's cells of s_yy dx dy), which is
 * the mean over the row's height of the integral along the cut y = Y. */
static double row_integral(const sf_cg_grid *g, const double *syy, int j) {
  double s = 0.0;
  for (int i = 0; i < g->nx; i++) s += syy[(size_t)j * g->nx + i] * g->dx * g->dy;
  return s;
}

/* The same for the exact answer: a cut at Y carries the weight of the disks whose centre is
 * above Y (the floor's contact included: it carries every disk across 0 < Y < y_0), so its
 * integral over [ya, yb] is m g sum_k max(0, min(yb, y_k) - max(ya, 0)). */
static double weight_above(const packing *p, double g_acc, double ya, double yb) {
  double s = 0.0;
  for (int k = 0; k < p->n; k++)
    s += p->m[k] * g_acc * fmax(0.0, fmin(yb, p->y[k]) - fmax(ya, 0.0));
  return s;
}

/* A column of 12 equal disks stacked on the floor, at rest: the contact between disks k and
 * k + 1 carries the weight of the 11 - k disks above, the floor all 12. Rows of the grid do
 * not line up with the disks. The vertical stress integrated over a row equals minus the
 * weight above each cut, averaged over the row (to round-off); s_xx = s_xy = 0. */
static void column_at_rest_carries_its_weight(sf_test *t) {
  const int n = 12;
  const double r = 1e-3, g_acc = 9.81, dt = 5e-4, rho = 2500;
  packing p = {0};
  p.n = n;
  for (int k = 0; k < n; k++) {
    p.x[k] = 3.3e-3;
    p.y[k] = r + 2 * r * k;
    p.r[k] = r;
    p.m[k] = rho * pi * r * r;
  }
  int bi[13], bj[13];
  double cnx[13], cny[13], gap[13], rn[13], rt[13];
  for (int k = 0; k < n; k++) {
    /* contact k: disk k on what is below it (disk k - 1, or the floor: wall 0) */
    bi[k] = k;
    bj[k] = k > 0 ? k - 1 : -1;
    cnx[k] = 0.0;
    cny[k] = 1.0;
    gap[k] = 0.0;
    rn[k] = (n - k) * p.m[0] * g_acc * dt;
    rt[k] = 0.0;
  }
  sf_dem_contacts c = {n, bi, bj, cnx, cny, gap, rn, rt};
  sf_dem_bodies b = bodies_of(&p);
  sf_cg_grid g = {3, 17, 0.0, -0.37e-3, 2.2e-3, 1.7e-3};
  const size_t nc = (size_t)g.nx * g.ny;
  double *sums = malloc(nc * SF_CG_WIDTH * sizeof *sums);
  field_set fs;
  fields_alloc(&fs, nc);
  sf_cg_sample(&g, &b, &c, dt, sums);
  sf_cg_fields_from_sums(&g, rho, sums, &fs.f);
  double worst = 0.0;
  for (int j = 0; j < g.ny; j++) {
    double ya = g.y0 + j * g.dy, yb = ya + g.dy;
    double got = row_integral(&g, fs.f.stress_yy, j), want = -weight_above(&p, g_acc, ya, yb);
    worst = fmax(worst, fabs(got - want));
  }
  const double W = n * p.m[0] * g_acc;
  printf("  exact forces: largest row error %.3g of the weight x dy\n", worst / (W * g.dy));
  SF_CHECK(t, worst <= 1e-12 * W * g.dy);
  double off = 0.0;
  for (size_t k = 0; k < nc; k++)
    off = fmax(off, fabs(fs.f.stress_xx[k]) + fabs(fs.f.stress_xy[k]));
  SF_CHECK(t, off <= 1e-12 * W / g.dx);
  free(sums);
  free(fs.mem);
}

/* The same column in the contact-dynamics world: one step from rest with a tight NLGS
 * tolerance, and the contacts the solver finds (their orientation, normals, gaps, impulses)
 * carry the weight across every cut within the solver's tolerance. */
static void solved_column_carries_its_weight(sf_test *t) {
  const int n = 12;
  const double r = 1e-3;
  sf_dem_params dp = sf_dem_default_params();
  dp.capacity = n;
  dp.max_radius = r;
  dp.xmin = -0.01;
  dp.xmax = 0.01;
  dp.ymin = -0.01;
  dp.ymax = 0.05;
  dp.nlgs_tolerance = 1e-12;
  dp.nlgs_max_iterations = 100000;
  sf_dem *w = NULL;
  SF_CHECK(t, sf_dem_create(&dp, &w, NULL) == SF_OK);
  if (!w) return;
  sf_dem_add_segment(w, -0.01, 0.0, 0.01, 0.0, 0.5);
  for (int k = 0; k < n; k++)
    SF_CHECK(t, sf_dem_add_disk(w, 0.0, r + 2 * r * k, r, NULL, NULL) == SF_OK);
  sf_dem_step_stats st;
  SF_CHECK(t, sf_dem_step(w, &st, NULL) == SF_OK);
  SF_CHECK_INT(t, st.active, n);
  sf_dem_bodies b = sf_dem_get_bodies(w);
  sf_dem_contacts c = sf_dem_get_contacts(w);
  packing p = {0};
  p.n = n;
  for (int k = 0; k < n; k++) {
    p.y[k] = b.y[k];
    p.m[k] = b.m[k];
  }
  sf_cg_grid g = {2, 15, -1.9e-3, -0.61e-3, 1.9e-3, 1.9e-3};
  const size_t nc = (size_t)g.nx * g.ny;
  double *sums = malloc(nc * SF_CG_WIDTH * sizeof *sums);
  field_set fs;
  fields_alloc(&fs, nc);
  sf_cg_sample(&g, &b, &c, dp.dt, sums);
  sf_cg_fields_from_sums(&g, dp.rho, sums, &fs.f);
  double worst = 0.0;
  for (int j = 0; j < g.ny; j++) {
    double ya = g.y0 + j * g.dy, yb = ya + g.dy;
    worst =
        fmax(worst, fabs(row_integral(&g, fs.f.stress_yy, j) + weight_above(&p, -dp.gy, ya, yb)));
  }
  const double W = n * b.m[0] * -dp.gy;
  printf("  solved contacts (%d sweeps): largest row error %.3g of the weight x dy\n",
         st.nlgs.iterations, worst / (W * g.dy));
  /* the impulses are exact to the relative change 1e-12 of the last sweep (linear
   * convergence: the error is a few times that); the positions moved by g dt^2 theta at most */
  SF_CHECK(t, worst <= 1e-9 * W * g.dy);
  free(sums);
  free(fs.mem);
  sf_dem_destroy(&w);
}

/* A layer of touching disks of radius r on the floor, one per strip of width 2 r: top = 2 r,
 * fill = pi r^2 / (phi_b 2 r); a disk falling above (no contact) changes fill, not top. */
static void layer_has_a_flat_surface(sf_test *t) {
  const int n = 6;
  const double r = 1e-3, dx = 2 * r, phi_b = 0.8;
  packing p = {0};
  p.n = n + 1;
  int bi[6], bj[6];
  double cnx[6], cny[6], gap[6], rn[6], rt[6];
  for (int k = 0; k < n; k++) {
    p.x[k] = (k + 0.5) * dx;
    p.y[k] = r;
    p.r[k] = r;
    bi[k] = k;
    bj[k] = -1;
    cnx[k] = 0.0;
    cny[k] = 1.0;
    gap[k] = 0.0;
    rn[k] = 1e-6;
    rt[k] = 0.0;
  }
  p.x[n] = 2.5 * dx;
  p.y[n] = 10 * r;
  p.r[n] = r;
  sf_dem_contacts c = {n, bi, bj, cnx, cny, gap, rn, rt};
  sf_dem_bodies b = bodies_of(&p);
  double top[6], fill[6];
  sf_cg_surface(&b, &c, n, 0.0, dx, phi_b, top, fill);
  for (int i = 0; i < n; i++) {
    SF_CHECK_CLOSE(t, top[i], 2 * r, 1e-15);
    double expect = (i == 2 ? 2 : 1) * pi * r * r / (phi_b * dx);
    SF_CHECK_CLOSE(t, fill[i], expect, 1e-14 * expect);
  }
}

int main(int argc, char **argv) {
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(disk_cell_area_is_exact),
      SF_TEST_ENTRY(phi_conserves_area_and_stays_below_one),
      SF_TEST_ENTRY(one_contact_gives_the_virial_stress),
      SF_TEST_ENTRY(two_streams_give_the_kinetic_stress),
      SF_TEST_ENTRY(column_at_rest_carries_its_weight),
      SF_TEST_ENTRY(solved_column_carries_its_weight),
      SF_TEST_ENTRY(layer_has_a_flat_surface),
  };
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
