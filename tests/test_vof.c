/* test_vof.c — the VOF module against exact answers: PLIC geometry, exact initialisation and
 * free-surface heights, volume conservation to round-off, boundedness, convergence of the shape
 * error under translation, rotation (Zalesak's slotted disk) and LeVeque's reversed vortex, and
 * the boundary-flux budget of outflow, inflow and a compressive (non-solenoidal) field.
 *
 * The exact fraction of a disk in a cell is computed here analytically (integral of the chord
 * length between break points, with the antiderivative of sqrt(r^2 - x^2)), independently of
 * the module's PLIC code. */
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "sf_test.h"
#include "siloflow/vof.h"
#include "vof_exact.h"
#include "vof_run.h"

#define PI 3.14159265358979323846

/* ------------------------------------------------------------------ exact disk areas */

/* Exact fractions of a disk, optionally minus a slot rectangle (Zalesak's disk), in every cell. */
typedef struct shape {
  double cx, cy, r;
  bool slotted;
  double sx0, sx1, sy0, sy1; /* the slot, a rectangle cut out of the disk */
} shape;

static double shape_cell_fraction(const shape *s, double x0, double y0, double h) {
  double area = disk_rect_area(s->cx, s->cy, s->r, x0, x0 + h, y0, y0 + h);
  if (s->slotted) {
    double ax = fmax(x0, s->sx0), bx = fmin(x0 + h, s->sx1);
    double ay = fmax(y0, s->sy0), by = fmin(y0 + h, s->sy1);
    if (ax < bx && ay < by) area -= disk_rect_area(s->cx, s->cy, s->r, ax, bx, ay, by);
  }
  return area / (h * h);
}

static void shape_init(const sf_vof *v, sf_real *f, const shape *s) {
  const sf_vof_def *d = sf_vof_get_def(v);
  for (int j = 0; j < d->ny; j++)
    for (int i = 0; i < d->nx; i++)
      f[sf_vof_index(d->nx, i, j)] = shape_cell_fraction(s, i * d->h, j * d->h, d->h);
  sf_vof_fill_ghosts(v, f);
}

/* L1 shape error sum |f - f_exact| h^2 (area). */
static double shape_error(const sf_vof *v, const sf_real *f, const shape *s) {
  const sf_vof_def *d = sf_vof_get_def(v);
  double e = 0.0;
  for (int j = 0; j < d->ny; j++)
    for (int i = 0; i < d->nx; i++)
      e += fabs(f[sf_vof_index(d->nx, i, j)] - shape_cell_fraction(s, i * d->h, j * d->h, d->h));
  return e * d->h * d->h;
}

/* ------------------------------------------------------------------ running */

/* Face velocities at time t (the middle of a step) for a grid; NULL for a steady field. */
typedef void (*field_fn)(const sf_vof_def *d, double t, sf_real *uf, sf_real *vf, void *user);

typedef vof_run_stats run_stats;

static sf_vof *make_vof(int nx, int ny, double h, sf_vof_bc_kind kind) {
  return vof_make(sf_vof_default_def(nx, ny, h), kind);
}

static sf_real *new_field(const sf_vof *v) {
  return vof_new_field(v);
}

/* The 2D field function behind vof_run_checked's. */
typedef struct field_2d {
  field_fn fn;
  void *user;
} field_2d;

static void field_2d_call(const sf_vof *v, double t, sf_real *const vel[], void *user) {
  const field_2d *a = user;
  a->fn(sf_vof_get_def(v), t, vel[0], vel[1], a->user);
}

/* Advances f by nsteps steps of dt, from t = 0, with the velocity of `field` (sampled at the
 * middle of each step) or the fixed uf, vf when field is NULL. */
static run_stats run(sf_vof *v, sf_real *f, sf_real *uf, sf_real *vf, field_fn field, void *user,
                     double dt, long nsteps) {
  sf_real *const vel[2] = {uf, vf};
  field_2d a = {.fn = field, .user = user};
  return vof_run_checked(v, f, vel, field ? field_2d_call : NULL, &a, dt, nsteps);
}

static void uniform_field(const sf_vof_def *d, sf_real *uf, sf_real *vf, double u, double w) {
  for (size_t n = 0; n < (size_t)(d->nx + 1) * (size_t)d->ny; n++) uf[n] = u;
  for (size_t n = 0; n < (size_t)d->nx * (size_t)(d->ny + 1); n++) vf[n] = w;
}

/* Face velocities of the stream function psi (given at the grid nodes): u = dpsi/dy,
 * v = -dpsi/dx as node differences, so the discrete divergence telescopes to zero (up to the
 * round-off of the differences). */
static void field_from_stream(const sf_vof_def *d, double (*psi)(double x, double y, void *user),
                              void *user, double scale, sf_real *uf, sf_real *vf) {
  const int nx = d->nx, ny = d->ny;
  const double h = d->h;
  for (int j = 0; j < ny; j++)
    for (int i = 0; i <= nx; i++)
      uf[j * (nx + 1) + i] = scale * (psi(i * h, (j + 1) * h, user) - psi(i * h, j * h, user)) / h;
  for (int j = 0; j <= ny; j++)
    for (int i = 0; i < nx; i++)
      vf[j * nx + i] = -scale * (psi((i + 1) * h, j * h, user) - psi(i * h, j * h, user)) / h;
}

static double order(double e_coarse, double e_fine, double ratio) {
  return vof_order(e_coarse, e_fine, ratio);
}

/* ------------------------------------------------------------------ geometry tests */

/* The area function against hand values, and alpha(area) as its exact inverse for normals in
 * every quadrant: both are closed-form, so the tolerance is round-off (1e-14). */
static void plic_area_and_alpha_are_inverse(sf_test *t) {
  SF_CHECK_CLOSE(t, sf_vof_plic_area(1.0, 0.0, 0.3), 0.3, 1e-15);
  SF_CHECK_CLOSE(t, sf_vof_plic_area(0.0, -1.0, -0.25), 0.75, 1e-15);
  /* Diagonal line X + Y <= 1/2 in the unit square: triangle of legs 1/2. */
  SF_CHECK_CLOSE(t, sf_vof_plic_area(0.5, 0.5, 0.25), 0.125, 1e-15);
  SF_CHECK_CLOSE(t, sf_vof_plic_area(0.5, 0.5, 0.75), 0.875, 1e-15);
  /* 0.25 X + 0.75 Y <= 0.5: trapezoid, area = integral of (0.5 - 0.25 X)/0.75 = 0.5. */
  SF_CHECK_CLOSE(t, sf_vof_plic_area(0.25, 0.75, 0.5), 0.5, 1e-15);
  SF_CHECK_CLOSE(t, sf_vof_plic_area(0.3, 0.7, -0.1), 0.0, 0.0);
  SF_CHECK_CLOSE(t, sf_vof_plic_area(0.3, 0.7, 1.1), 1.0, 0.0);
  double worst = 0.0;
  for (int k = 0; k < 64; k++) {
    double theta = 2.0 * PI * (k + 0.37) / 64.0;
    double mx = cos(theta), my = sin(theta), s = fabs(mx) + fabs(my);
    for (int q = 0; q <= 20; q++) {
      double area = q / 20.0;
      double alpha = sf_vof_plic_alpha(mx / s, my / s, area);
      worst = fmax(worst, fabs(sf_vof_plic_area(mx / s, my / s, alpha) - area));
      /* Unnormalised normals describe the same line up to the scale of alpha. */
      double alpha2 = sf_vof_plic_alpha(3.0 * mx, 3.0 * my, area);
      worst = fmax(worst, fabs(sf_vof_plic_area(3.0 * mx, 3.0 * my, alpha2) - area));
    }
  }
  SF_CHECK(t, worst < 1e-14);
}

/* The segment of a known line: X + Y = 1/2 cuts the cell [2,3] x [1,2] (h = 1) at (2, 1.5)
 * and (2.5, 1); a full cell has no segment. */
static void cell_segment_of_a_known_line(sf_test *t) {
  sf_real seg[4];
  SF_CHECK(t, sf_vof_cell_segment(0.5, 0.5, 0.25, 2.0, 1.0, 1.0, seg));
  double xa = fmin(seg[0], seg[2]), xb = fmax(seg[0], seg[2]);
  double ya = fmax(seg[1], seg[3]), yb = fmin(seg[1], seg[3]);
  SF_CHECK_CLOSE(t, xa, 2.0, 1e-15);
  SF_CHECK_CLOSE(t, ya, 1.5, 1e-15);
  SF_CHECK_CLOSE(t, xb, 2.5, 1e-15);
  SF_CHECK_CLOSE(t, yb, 1.0, 1e-15);
  SF_CHECK(t, !sf_vof_cell_segment(0.0, 0.0, 1.0, 0.0, 0.0, 1.0, seg));
  /* Through a corner: X = Y (mx = 1/2, my = -1/2, alpha = 0) from (0,0) to (1,1). */
  SF_CHECK(t, sf_vof_cell_segment(0.5, -0.5, 0.0, 0.0, 0.0, 0.1, seg));
  SF_CHECK_CLOSE(t, fabs(seg[2] - seg[0]), 0.1, 1e-15);
  SF_CHECK_CLOSE(t, fabs(seg[3] - seg[1]), 0.1, 1e-15);
}

/* A flat fill and tilted planes: the initial fractions are exact areas, so the volume equals
 * the trapezoid's area and the height function returns the plane at every column centre, both
 * to round-off (1e-12 relative: sums of ~1e3 terms). */
static void surface_height_of_flat_and_tilted_fills(sf_test *t) {
  const int nx = 40, ny = 60;
  const double h = 0.025; /* domain 1 x 1.5 */
  sf_vof *v = make_vof(nx, ny, h, SF_VOF_BC_SYMMETRIC);
  sf_real *f = new_field(v);
  sf_real height[40];
  const double y0s[] = {0.9, 0.7375, 0.4, 0.3};
  const double slopes[] = {0.0, 0.0, 0.3, 1.0};
  for (int k = 0; k < 4; k++) {
    double y0 = y0s[k], s = slopes[k];
    sf_vof_init_half_plane(v, f, -s, 1.0, y0); /* y <= y0 + s x */
    SF_CHECK_REL(t, sf_vof_volume(v, f), y0 + 0.5 * s, 1e-12);
    sf_vof_surface_height(v, f, height);
    double worst = 0.0;
    for (int i = 0; i < nx; i++) worst = fmax(worst, fabs(height[i] - (y0 + s * (i + 0.5) * h)));
    SF_CHECK(t, worst < 1e-12);
  }
  /* A layer resting on light fluid (grains in y in [0.5, 0.81], empty below) still has its top
   * at 0.81; a sub-cell droplet above an empty cell is ignored. */
  sf_vof_init_half_plane(v, f, 0.0, 1.0, 0.81);
  for (int j = 0; j < 20; j++)
    for (int i = 0; i < nx; i++) f[sf_vof_index(nx, i, j)] = 0.0;
  f[sf_vof_index(nx, 5, 50)] = 0.7;
  sf_vof_surface_height(v, f, height);
  SF_CHECK_CLOSE(t, height[3], 0.81, 1e-12);
  SF_CHECK_CLOSE(t, height[5], 0.81, 1e-12);
  free(f);
  sf_vof_destroy(&v);
  SF_CHECK(t, v == NULL);
}

/* MYC on straight lines (slopes -1..1): the end points of every reconstructed segment must lie
 * within 0.005 h of the exact line. Neither ingredient alone achieves this: for a line, the
 * centred (height-function) normal is exact only while the line stays inside the 3-cell
 * columns of the block, and Youngs' normal is only first-order; MYC picks, per cell, the
 * better-behaved one. Measured on this set: MYC 0.002 h, Youngs alone 0.016 h, centred
 * alone 0.014 h, so the bound fails if the selection is broken. */
static void myc_reconstructs_lines_closely(sf_test *t) {
  const int n = 24;
  const double h = 1.0 / n;
  sf_vof *v = make_vof(n, n, h, SF_VOF_BC_SYMMETRIC);
  sf_real *f = new_field(v);
  sf_real *mx = calloc((size_t)n * n, sizeof *mx), *my = calloc((size_t)n * n, sizeof *my);
  sf_real *al = calloc((size_t)n * n, sizeof *al);
  double worst = 0.0;
  int cut = 0;
  for (int k = 0; k < 9; k++) {
    double s = -1.0 + 0.25 * k, y0 = 0.5 - 0.5 * s + 0.013;
    double nrm = sqrt(1.0 + s * s);
    sf_vof_init_half_plane(v, f, -s, 1.0, y0);
    sf_vof_reconstruct(v, f, mx, my, al);
    for (int j = 3; j < n - 3; j++)
      for (int i = 3; i < n - 3; i++) {
        double fc = f[sf_vof_index(n, i, j)];
        if (fc < 1e-6 || fc > 1 - 1e-6) continue;
        size_t c = (size_t)j * n + i;
        /* Distance (in h) of the PLIC segment's end points from the exact line. */
        sf_real seg[4];
        SF_CHECK(t, sf_vof_cell_segment(mx[c], my[c], al[c], i * h, j * h, h, seg));
        for (int e = 0; e < 2; e++) {
          double dist = fabs(seg[2 * e + 1] - y0 - s * seg[2 * e]) / nrm / h;
          worst = fmax(worst, dist);
        }
        cut++;
      }
  }
  SF_CHECK(t, cut > 100);
  SF_CHECK(t, worst < 0.005);
  printf("  MYC on lines: max end-point distance %.3g h over %d cut cells\n", worst, cut);
  free(mx);
  free(my);
  free(al);
  free(f);
  sf_vof_destroy(&v);
}

static double disk_phi(double x, double y, void *user) {
  const shape *s = user;
  return hypot(x - s->cx, y - s->cy) - s->r;
}

/* Sampled initialisation of a disk against the exact areas. With n x n midpoint samples, each
 * of the n sample rows of a cut cell misclassifies part of at most one sample, an error of
 * up to 1/(2 n^2) of the cell with a sign that varies from row to row: a cut cell's fraction
 * is off by ~ n^{-3/2} (random-walk sum), and the L1 error over the ~ 1.3 x perimeter / h cut
 * cells is ~ 1.3 (2 pi r) h n^{-3/2} / 2. We require < (2 pi r) h n^{-3/2}. A systematic
 * offset of the samples by half a spacing would shift the interface by h / (2n) and give
 * ~ (2 pi r) h / (2n), four times the bound at n = 16. The Lipschitz short-cut must give
 * exactly the field of full sampling. */
static void implicit_init_matches_exact_disk(sf_test *t) {
  const int n = 32, samples = 16;
  const double h = 1.0 / n;
  shape s = {.cx = 0.43, .cy = 0.52, .r = 0.27};
  sf_vof *v = make_vof(n, n, h, SF_VOF_BC_SYMMETRIC);
  sf_real *f = new_field(v), *g = new_field(v);
  sf_vof_init_implicit(v, f, disk_phi, &s, samples, 1.0);
  sf_vof_init_implicit(v, g, disk_phi, &s, samples, 0.0);
  SF_CHECK(t, memcmp(f, g, sf_vof_field_size(v) * sizeof *f) == 0);
  double e = shape_error(v, f, &s);
  double bound = 2.0 * PI * s.r * h / pow(samples, 1.5);
  printf("  sampled disk: L1 error %.3e, bound %.3e\n", e, bound);
  SF_CHECK(t, e < bound);
  SF_CHECK_CLOSE(t, sf_vof_volume(v, f), PI * s.r * s.r, bound);
  /* And the test's own exact areas add up to pi r^2. */
  shape_init(v, g, &s);
  SF_CHECK_REL(t, sf_vof_volume(v, g), PI * s.r * s.r, 1e-13);
  free(f);
  free(g);
  sf_vof_destroy(&v);
}

/* ------------------------------------------------------------------ advection tests */

/* A disk translated by (1, 1/2) for a period of the unit periodic box (T = 2): the volume is
 * conserved to round-off (1e-12 relative), f stays in [0, 1] to 1e-12, and the L1 shape error
 * converges. PLIC with a second-order normal (MYC) represents a smooth curve with O(h^2) error
 * per cut cell, and the split geometric fluxes are exact for the reconstructed line, so the
 * error over the O(1/h) cut cells behaves between O(h) and O(h^2) depending on how the
 * per-step reconstruction errors accumulate: we require an observed order > 1 on each
 * refinement (measured 1.8 and 2.4). */
static void translation_of_a_disk_converges(sf_test *t) {
  const int sizes[] = {32, 64, 128};
  double err[3];
  for (int k = 0; k < 3; k++) {
    int n = sizes[k];
    double h = 1.0 / n;
    shape s = {.cx = 0.35, .cy = 0.4, .r = 0.15};
    sf_vof *v = make_vof(n, n, h, SF_VOF_BC_PERIODIC);
    sf_real *f = new_field(v);
    sf_real *uf = calloc((size_t)(n + 1) * n, sizeof *uf),
            *vf = calloc((size_t)n * (n + 1), sizeof *vf);
    uniform_field(sf_vof_get_def(v), uf, vf, 1.0, 0.5);
    shape_init(v, f, &s);
    long steps = 5 * n; /* CFL 0.4 in x, 0.2 in y */
    run_stats st = run(v, f, uf, vf, NULL, NULL, 2.0 / steps, steps);
    SF_CHECK_INT(t, st.status, SF_OK);
    SF_CHECK(t, fabs(st.volume1 - st.volume0) <= 1e-12 * st.volume0);
    SF_CHECK(t, st.max_budget_error <= 1e-13 * st.volume0);
    SF_CHECK(t, st.f_min >= -1e-12 && st.f_max <= 1.0 + 1e-12);
    err[k] = shape_error(v, f, &s);
    printf("  translation N=%d: L1 error %.4e, volume drift %.2e, f in [%.2e, 1%+.2e]\n", n, err[k],
           (st.volume1 - st.volume0) / st.volume0, st.f_min, st.f_max - 1.0);
    free(uf);
    free(vf);
    free(f);
    sf_vof_destroy(&v);
  }
  double o1 = order(err[0], err[1], 2.0), o2 = order(err[1], err[2], 2.0);
  printf("  translation observed orders: %.2f, %.2f\n", o1, o2);
  SF_CHECK(t, o1 > 1.0);
  SF_CHECK(t, o2 > 1.0);
}

typedef struct rotation {
  double omega, x0, y0;
} rotation;

/* Solid-body rotation: psi = -omega ((x - x0)^2 + (y - y0)^2) / 2, so u = -omega (y - y0),
 * v = omega (x - x0). */
static double rotation_psi(double x, double y, void *user) {
  const rotation *r = user;
  return -0.5 * r->omega * ((x - r->x0) * (x - r->x0) + (y - r->y0) * (y - r->y0));
}

/* Zalesak's slotted disk (Zalesak 1979; Rudman 1997): domain 100 x 100, disk of radius 15 at
 * (50, 75), slot 5 wide from the bottom of the disk up to y = 85, one revolution about
 * (50, 50) in T = 628. The volume is conserved to round-off (the stream-function field is
 * divergence-free to the round-off of node differences) and f stays in [0, 1] to 1e-12. The
 * slot's corners are not smooth, so the expected order is lower than for the disk; we require
 * a decrease with order > 0.5 (measured 1.7) and, at N = 100 (slot 5 cells wide), an L1
 * error below 5% of the shape's area (measured 2.5%). */
/* One revolution of Zalesak's disk on an n x n grid: checks volume, budget and bounds, returns
 * the L1 shape error and the shape's area. */
static double zalesak_error(sf_test *t, int n, double *area) {
  double h = 100.0 / n;
  shape s = {.cx = 50,
             .cy = 75,
             .r = 15,
             .slotted = true,
             .sx0 = 47.5,
             .sx1 = 52.5,
             .sy0 = 0.0,
             .sy1 = 85.0};
  rotation rot = {.omega = 2.0 * PI / 628.0, .x0 = 50, .y0 = 50};
  sf_vof *v = make_vof(n, n, h, SF_VOF_BC_SYMMETRIC);
  sf_real *f = new_field(v);
  sf_real *uf = calloc((size_t)(n + 1) * n, sizeof *uf),
          *vf = calloc((size_t)n * (n + 1), sizeof *vf);
  field_from_stream(sf_vof_get_def(v), rotation_psi, &rot, 1.0, uf, vf);
  shape_init(v, f, &s);
  /* Largest speed on the grid is omega 50 sqrt(2) ~ 0.71; CFL 0.45 there. */
  long steps = (long)ceil(628.0 / (0.9 * sf_vof_max_dt(v, uf, vf)));
  run_stats st = run(v, f, uf, vf, NULL, NULL, 628.0 / steps, steps);
  SF_CHECK_INT(t, st.status, SF_OK);
  SF_CHECK(t, fabs(st.volume1 - st.volume0) <= 1e-12 * st.volume0);
  SF_CHECK(t, st.max_budget_error <= 1e-13 * st.volume0);
  SF_CHECK(t, st.f_min >= -1e-12 && st.f_max <= 1.0 + 1e-12);
  double err = shape_error(v, f, &s);
  *area = st.volume0;
  printf(
      "  Zalesak N=%d (%ld steps): L1 error %.4e (E/area %.4f), volume drift %.2e, "
      "f in [%.2e, 1%+.2e]\n",
      n, steps, err, err / *area, (st.volume1 - st.volume0) / st.volume0, st.f_min, st.f_max - 1.0);
  free(uf);
  free(vf);
  free(f);
  sf_vof_destroy(&v);
  return err;
}

static void zalesak_disk_rotates_and_converges(sf_test *t) {
  double area, e50 = zalesak_error(t, 50, &area), e100 = zalesak_error(t, 100, &area);
  double o = order(e50, e100, 2.0);
  printf("  Zalesak observed order: %.2f\n", o);
  SF_CHECK(t, o > 0.5);
  SF_CHECK(t, e100 / area < 0.05);
}

typedef struct vortex {
  double period;
  const sf_real *u0, *v0; /* face velocities of the unmodulated vortex */
} vortex;

/* LeVeque's single vortex, psi = sin^2(pi x) sin^2(pi y) / pi. */
static double vortex_psi(double x, double y, void *user) {
  (void)user;
  double sx = sin(PI * x), sy = sin(PI * y);
  return sx * sx * sy * sy / PI;
}

static void vortex_field(const sf_vof_def *d, double t, sf_real *uf, sf_real *vf, void *user) {
  const vortex *vx = user;
  double scale = cos(PI * t / vx->period);
  for (size_t n = 0; n < (size_t)(d->nx + 1) * (size_t)d->ny; n++) uf[n] = scale * vx->u0[n];
  for (size_t n = 0; n < (size_t)d->nx * (size_t)(d->ny + 1); n++) vf[n] = scale * vx->v0[n];
}

/* Sets up vx->u0, v0 for the grid of v (caller frees them). */
static void vortex_setup(vortex *vx, const sf_vof *v) {
  const sf_vof_def *d = sf_vof_get_def(v);
  sf_real *u0 = calloc((size_t)(d->nx + 1) * d->ny, sizeof *u0);
  sf_real *v0 = calloc((size_t)d->nx * (d->ny + 1), sizeof *v0);
  if (!u0 || !v0) abort();
  field_from_stream(d, vortex_psi, NULL, 1.0, u0, v0);
  vx->u0 = u0;
  vx->v0 = v0;
}

static void vortex_free(vortex *vx) {
  free((void *)vx->u0);
  free((void *)vx->v0);
  vx->u0 = vx->v0 = NULL;
}

/* The single vortex modulated by cos(pi t / T), T = 2: the disk of radius 0.15 at (0.5, 0.75)
 * is stretched into a spiral until t = T/2 and returns to its initial shape at t = T. Volume
 * to round-off, f in [0, 1] to 1e-12, and the L1 error of the returned shape converging with
 * order > 1 (the exact return makes the error purely numerical; the same argument as for the
 * translation gives an order between 1 and 2; measured 2.2). */
/* The reversed vortex of period T on an n x n grid: checks volume, budget and bounds, returns
 * the L1 error of the returned shape. */
static double vortex_error(sf_test *t, int n, double period) {
  double h = 1.0 / n;
  vortex vx = {.period = period};
  shape s = {.cx = 0.5, .cy = 0.75, .r = 0.15};
  sf_vof *v = make_vof(n, n, h, SF_VOF_BC_SYMMETRIC);
  sf_real *f = new_field(v);
  sf_real *uf = calloc((size_t)(n + 1) * n, sizeof *uf),
          *vf = calloc((size_t)n * (n + 1), sizeof *vf);
  shape_init(v, f, &s);
  vortex_setup(&vx, v);
  long steps = (long)(period * n / 0.4); /* |u| <= 1: CFL <= 0.4 */
  run_stats st = run(v, f, uf, vf, vortex_field, &vx, period / steps, steps);
  SF_CHECK_INT(t, st.status, SF_OK);
  SF_CHECK(t, fabs(st.volume1 - st.volume0) <= 1e-12 * st.volume0);
  SF_CHECK(t, st.max_budget_error <= 1e-13 * st.volume0);
  SF_CHECK(t, st.f_min >= -1e-12 && st.f_max <= 1.0 + 1e-12);
  double err = shape_error(v, f, &s);
  printf("  vortex T=%g N=%d: L1 error %.4e, volume drift %.2e, f in [%.2e, 1%+.2e]\n", period, n,
         err, (st.volume1 - st.volume0) / st.volume0, st.f_min, st.f_max - 1.0);
  vortex_free(&vx);
  free(uf);
  free(vf);
  free(f);
  sf_vof_destroy(&v);
  return err;
}

static void single_vortex_returns_and_converges(sf_test *t) {
  double e32 = vortex_error(t, 32, 2.0), e64 = vortex_error(t, 64, 2.0),
         e128 = vortex_error(t, 128, 2.0);
  double o1 = order(e32, e64, 2.0), o2 = order(e64, e128, 2.0);
  printf("  vortex observed orders: %.2f, %.2f\n", o1, o2);
  SF_CHECK(t, o1 > 1.0);
  SF_CHECK(t, o2 > 1.0);
}

#ifdef SF_VOF_SLOW
/* Slow tier (make validate): finer grids. Zalesak at N = 100 and 200 (slot 5 and 10 cells):
 * order > 0.5 again. The vortex with T = 8 (the filament thins below a cell at coarse
 * resolution, Rider & Kothe 1998's hard case) at N = 32, 64, 128: the error must decrease,
 * with order > 1 on the finest pair, where the filament is resolved. */
static void slow_zalesak_fine(sf_test *t) {
  double area, e100 = zalesak_error(t, 100, &area), e200 = zalesak_error(t, 200, &area);
  double o = order(e100, e200, 2.0);
  printf("  Zalesak observed order (100 -> 200): %.2f\n", o);
  SF_CHECK(t, o > 0.5);
}

static void slow_vortex_long(sf_test *t) {
  double e32 = vortex_error(t, 32, 8.0), e64 = vortex_error(t, 64, 8.0),
         e128 = vortex_error(t, 128, 8.0);
  double o1 = order(e32, e64, 2.0), o2 = order(e64, e128, 2.0);
  printf("  vortex T=8 observed orders: %.2f, %.2f\n", o1, o2);
  SF_CHECK(t, e64 < e32);
  SF_CHECK(t, o2 > 1.0);
}
#endif

/* ------------------------------------------------------------------ boundary budget */

/* A disk carried by (1, 0.4) out of a 2 x 1 box through the right and top sides (open,
 * light fluid entering): every step the volume lost equals the boundary outflow to round-off,
 * the disk leaves completely (final volume 0 to round-off), and the outflow summed over the
 * steps and faces equals the initial volume. Left and bottom are open too (light fluid
 * enters there). */
static void outflow_budget_closes(sf_test *t) {
  const int nx = 64, ny = 32;
  const double h = 2.0 / nx;
  sf_vof_def def = sf_vof_default_def(nx, ny, h);
  for (int s = 0; s < SF_VOF_SIDES; s++) def.bc[s] = (sf_vof_bc){SF_VOF_BC_OUTFLOW, 0.0};
  sf_vof *v = NULL;
  SF_CHECK_INT(t, sf_vof_create(&def, NULL, &v, NULL), SF_OK);
  sf_real *f = new_field(v);
  sf_real *uf = calloc((size_t)(nx + 1) * ny, sizeof *uf),
          *vf = calloc((size_t)nx * (ny + 1), sizeof *vf);
  uniform_field(&def, uf, vf, 1.0, 0.4);
  shape s = {.cx = 1.3, .cy = 0.6, .r = 0.3};
  shape_init(v, f, &s);
  const double dt = 0.4 * h;
  const long steps = (long)ceil(1.3 / dt); /* the disk's back edge passes x = 2 at t = 1 */
  double v0 = sf_vof_volume(v, f), right = 0.0, top = 0.0, vol = v0, worst = 0.0;
  for (long n = 0; n < steps; n++) {
    sf_vof_fluxes fx;
    SF_CHECK_INT(t, sf_vof_advect(v, f, uf, vf, dt, n, &fx, NULL), SF_OK);
    double r = 0.0, tp = 0.0, l = 0.0, b = 0.0;
    for (int j = 0; j < ny; j++) {
      r += fx.right[j];
      l += fx.left[j];
    }
    for (int i = 0; i < nx; i++) {
      tp += fx.top[i];
      b += fx.bottom[i];
    }
    SF_CHECK(t, l == 0.0 && b == 0.0); /* only light fluid enters */
    SF_CHECK_CLOSE(t, fx.outflow, r + tp, 1e-15);
    SF_CHECK(t, fabs(fx.dilation) == 0.0); /* uniform field: a_out - a_in = 0 exactly */
    right += r;
    top += tp;
    double after = sf_vof_volume(v, f);
    worst = fmax(worst, fabs((vol - after) - (r + tp)));
    vol = after;
  }
  SF_CHECK(t, worst <= 1e-14 * v0);
  SF_CHECK(t, fabs(vol) <= 1e-14 * v0);
  SF_CHECK_REL(t, right + top, v0, 1e-13);
  SF_CHECK(t, right > 0.5 * v0 && top > 0.0);
  printf("  outflow: V0 = %.6f, right %.6f, top %.6f, final V %.2e\n", v0, right, top, vol);
  free(uf);
  free(vf);
  free(f);
  sf_vof_destroy(&v);
}

/* Grains entering through the left side (value 1) at u = 1 into an empty channel: the ghost
 * is uniform, so the inflow is exactly u dt per face and the volume after time t is exactly
 * L_y t (to round-off), with the inflow reported as negative outflow on the left. */
static void inflow_of_a_given_fraction(sf_test *t) {
  const int nx = 32, ny = 8;
  const double h = 1.0 / nx;
  sf_vof_def def = sf_vof_default_def(nx, ny, h);
  def.bc[SF_VOF_LEFT] = (sf_vof_bc){SF_VOF_BC_VALUE, 1.0};
  def.bc[SF_VOF_RIGHT] = (sf_vof_bc){SF_VOF_BC_OUTFLOW, 0.0};
  sf_vof *v = NULL;
  SF_CHECK_INT(t, sf_vof_create(&def, NULL, &v, NULL), SF_OK);
  sf_real *f = new_field(v);
  sf_real *uf = calloc((size_t)(nx + 1) * ny, sizeof *uf),
          *vf = calloc((size_t)nx * (ny + 1), sizeof *vf);
  uniform_field(&def, uf, vf, 1.0, 0.0);
  sf_vof_fill_ghosts(v, f);
  const double dt = 0.3 * h;
  double inflow = 0.0;
  const long steps = 50;
  for (long n = 0; n < steps; n++) {
    sf_vof_fluxes fx;
    SF_CHECK_INT(t, sf_vof_advect(v, f, uf, vf, dt, n, &fx, NULL), SF_OK);
    for (int j = 0; j < ny; j++) inflow -= fx.left[j];
  }
  double exact = ny * h * steps * dt;
  SF_CHECK_REL(t, sf_vof_volume(v, f), exact, 1e-13);
  SF_CHECK_REL(t, inflow, exact, 1e-13);
  double lo, hi;
  sf_vof_range(v, f, &lo, &hi);
  SF_CHECK(t, lo >= 0.0 && hi <= 1.0 + 1e-15);
  free(uf);
  free(vf);
  free(f);
  sf_vof_destroy(&v);
}

/* A compressive, non-solenoidal field u = -x/2 (v = 0) on a disk: the c term now removes
 * volume from the full cells (their content is compressed), and the budget
 * V_after = V_before - outflow + dilation must still close to round-off. The first step's
 * dilation is checked against its definition, sum over cells with f > 1/2 of
 * (u_e - u_w) dt h, computed here from the initial field. */
static void dilation_budget_of_a_compressive_field(sf_test *t) {
  const int n = 32;
  const double h = 1.0 / n;
  sf_vof_def def = sf_vof_default_def(n, n, h);
  def.bc[SF_VOF_RIGHT] = (sf_vof_bc){SF_VOF_BC_OUTFLOW, 0.0};
  sf_vof *v = NULL;
  SF_CHECK_INT(t, sf_vof_create(&def, NULL, &v, NULL), SF_OK);
  sf_real *f = new_field(v);
  sf_real *uf = calloc((size_t)(n + 1) * n, sizeof *uf),
          *vf = calloc((size_t)n * (n + 1), sizeof *vf);
  for (int j = 0; j < n; j++)
    for (int i = 0; i <= n; i++) uf[j * (n + 1) + i] = -0.5 * i * h;
  shape s = {.cx = 0.6, .cy = 0.5, .r = 0.3};
  shape_init(v, f, &s);
  const double dt = 0.4 * h / 0.5;
  double expected = 0.0;
  for (int j = 0; j < n; j++)
    for (int i = 0; i < n; i++)
      if (f[sf_vof_index(n, i, j)] > 0.5)
        expected += (uf[j * (n + 1) + i + 1] - uf[j * (n + 1) + i]) * dt * h;
  sf_real *g = new_field(v);
  memcpy(g, f, sf_vof_field_size(v) * sizeof *f);
  sf_vof_fluxes fx;
  SF_CHECK_INT(t, sf_vof_advect(v, g, uf, vf, dt, 0, &fx, NULL), SF_OK);
  SF_CHECK_REL(t, fx.dilation, expected, 1e-12);
  free(g);
  run_stats st = run(v, f, uf, vf, NULL, NULL, dt, 20);
  SF_CHECK_INT(t, st.status, SF_OK);
  SF_CHECK(t, st.max_budget_error <= 1e-14 * st.volume0);
  SF_CHECK(t, st.f_min >= -1e-12 && st.f_max <= 1.0 + 1e-12);
  SF_CHECK(t, st.total_dilation < -1e-3 * st.volume0); /* compression of c = 1 cells */
  SF_CHECK(t, st.total_outflow == 0.0); /* only light fluid (value 0) enters on the right */
  SF_CHECK_CLOSE(t, st.volume1, st.volume0 - st.total_outflow + st.total_dilation,
                 1e-13 * st.volume0);
  free(uf);
  free(vf);
  free(f);
  sf_vof_destroy(&v);
}

/* ------------------------------------------------------------------ contract */

/* True when the interior values of two fields are equal (==, so -0 equals +0). */
static bool same_interior(const sf_vof *v, const sf_real *a, const sf_real *b) {
  const sf_vof_def *d = sf_vof_get_def(v);
  for (int j = 0; j < d->ny; j++)
    for (int i = 0; i < d->nx; i++)
      if (a[sf_vof_index(d->nx, i, j)] != b[sf_vof_index(d->nx, i, j)]) return false;
  return true;
}

/* Ghost layers: mirror on a symmetric side, copy of the last cell on an outflow side, the
 * value on a value side, the opposite interior on periodic sides; corners from the y rule
 * applied to the x ghosts. */
static void ghosts_follow_boundary_conditions(sf_test *t) {
  const int nx = 6, ny = 5;
  sf_vof_def def = sf_vof_default_def(nx, ny, 0.1);
  def.bc[SF_VOF_RIGHT] = (sf_vof_bc){SF_VOF_BC_OUTFLOW, 0.0};
  def.bc[SF_VOF_BOTTOM] = (sf_vof_bc){SF_VOF_BC_VALUE, 0.25};
  def.bc[SF_VOF_TOP] = (sf_vof_bc){SF_VOF_BC_VALUE, 0.75};
  for (int pass = 0; pass < 2; pass++) {
    if (pass == 1) def.bc[SF_VOF_LEFT].kind = def.bc[SF_VOF_RIGHT].kind = SF_VOF_BC_PERIODIC;
    sf_vof *v = NULL;
    SF_CHECK_INT(t, sf_vof_create(&def, NULL, &v, NULL), SF_OK);
    sf_real *f = new_field(v);
    for (int j = 0; j < ny; j++)
      for (int i = 0; i < nx; i++) f[sf_vof_index(nx, i, j)] = (i + 10.0 * j) / 100.0;
    sf_vof_fill_ghosts(v, f);
#define F(i, j) f[sf_vof_index(nx, (i), (j))]
    for (int j = 0; j < ny; j++) {
      if (pass == 0) {
        SF_CHECK(t, F(-1, j) == F(0, j) && F(-2, j) == F(1, j));
        SF_CHECK(t, F(nx, j) == F(nx - 1, j) && F(nx + 1, j) == F(nx - 1, j));
      } else {
        SF_CHECK(t, F(-1, j) == F(nx - 1, j) && F(-2, j) == F(nx - 2, j));
        SF_CHECK(t, F(nx, j) == F(0, j) && F(nx + 1, j) == F(1, j));
      }
    }
    for (int i = -2; i < nx + 2; i++) {
      SF_CHECK(t, F(i, -1) == 0.25 && F(i, -2) == 0.25);
      SF_CHECK(t, F(i, ny) == 0.75 && F(i, ny + 1) == 0.75);
    }
#undef F
    free(f);
    sf_vof_destroy(&v);
  }
}

/* The sweep order alternates with the step's parity. With a uniform field the c term vanishes
 * and a sweep with zero velocity is the identity, so one step with (u, v) must equal, bit for
 * bit, a step with (u, 0) followed by one with (0, v) on even steps (x then y), and the reverse
 * on odd steps; and the two orders differ for an oblique interface. */
static void sweep_order_alternates_with_parity(sf_test *t) {
  const int n = 16;
  const double h = 1.0 / n, dt = 0.5 * h;
  sf_vof *v = make_vof(n, n, h, SF_VOF_BC_PERIODIC);
  const sf_vof_def *d = sf_vof_get_def(v);
  sf_real *f0 = new_field(v), *a = new_field(v), *b = new_field(v);
  sf_real *result[2] = {new_field(v), new_field(v)};
  sf_real *uf = calloc((size_t)(n + 1) * n, sizeof *uf),
          *vf = calloc((size_t)n * (n + 1), sizeof *vf);
  sf_real *zu = calloc((size_t)(n + 1) * n, sizeof *zu),
          *zv = calloc((size_t)n * (n + 1), sizeof *zv);
  uniform_field(d, uf, vf, 0.7, 0.4);
  shape s = {.cx = 0.45, .cy = 0.55, .r = 0.23};
  shape_init(v, f0, &s);
  size_t bytes = sf_vof_field_size(v) * sizeof *f0;
  for (int parity = 0; parity < 2; parity++) {
    memcpy(a, f0, bytes);
    memcpy(b, f0, bytes);
    SF_CHECK_INT(t, sf_vof_advect(v, a, uf, vf, dt, parity, NULL, NULL), SF_OK);
    if (parity == 0) {
      SF_CHECK_INT(t, sf_vof_advect(v, b, uf, zv, dt, 0, NULL, NULL), SF_OK);
      SF_CHECK_INT(t, sf_vof_advect(v, b, zu, vf, dt, 0, NULL, NULL), SF_OK);
    } else {
      SF_CHECK_INT(t, sf_vof_advect(v, b, zu, vf, dt, 0, NULL, NULL), SF_OK);
      SF_CHECK_INT(t, sf_vof_advect(v, b, uf, zv, dt, 0, NULL, NULL), SF_OK);
    }
    SF_CHECK(t, same_interior(v, a, b));
    memcpy(result[parity], a, bytes);
  }
  SF_CHECK(t, !same_interior(v, result[0], result[1]));
  free(zu);
  free(zv);
  free(uf);
  free(vf);
  free(f0);
  free(a);
  free(b);
  free(result[0]);
  free(result[1]);
  sf_vof_destroy(&v);
}

/* Same field with 1 and 2 OpenMP threads: bit-identical (the sweeps are row-parallel and every
 * sum is formed in a fixed order). Also: with an arena the context lives in it. (The grid must
 * be large enough for the module to use threads at all.) */
static void advection_is_deterministic_across_threads(sf_test *t) {
  const int n = 256; /* large enough for the sweeps to run in parallel (>= 65536 cells) */
  const double h = 1.0 / n;
  vortex vx = {.period = 2.0};
  sf_real *result[2];
  double dil[2];
  int saved = omp_get_max_threads();
  sf_arena *arena = sf_arena_create(1 << 16);
  for (int k = 0; k < 2; k++) {
    omp_set_num_threads(k + 1);
    sf_vof_def def = sf_vof_default_def(n, n, h);
    sf_vof *v = NULL;
    SF_CHECK_INT(t, sf_vof_create(&def, k == 1 ? arena : NULL, &v, NULL), SF_OK);
    sf_real *f = new_field(v);
    sf_real *uf = calloc((size_t)(n + 1) * n, sizeof *uf),
            *vf = calloc((size_t)n * (n + 1), sizeof *vf);
    shape s = {.cx = 0.5, .cy = 0.75, .r = 0.15};
    shape_init(v, f, &s);
    vortex_setup(&vx, v);
    run_stats st = run(v, f, uf, vf, vortex_field, &vx, 0.0015, 12); /* CFL 0.38 */
    vortex_free(&vx);
    dil[k] = st.total_dilation;
    result[k] = f;
    free(uf);
    free(vf);
    sf_vof_destroy(&v);
  }
  omp_set_num_threads(saved);
  SF_CHECK(t, memcmp(result[0], result[1], (size_t)(n + 4) * (n + 4) * sizeof(sf_real)) == 0);
  SF_CHECK(t, dil[0] == dil[1]);
  free(result[0]);
  free(result[1]);
  sf_arena_destroy(&arena);
}

/* Bad definitions are input errors with a message; a time step beyond the CFL limit is a
 * numerical error that leaves f untouched and names the largest acceptable dt. */
static void rejects_bad_input_and_large_steps(sf_test *t) {
  sf_error err;
  sf_vof *v = NULL;
  sf_vof_def def = sf_vof_default_def(1, 10, 0.1);
  SF_CHECK_INT(t, sf_vof_create(&def, NULL, &v, &err), SF_ERR_INPUT);
  SF_CHECK(t, v == NULL && strstr(err.message, "2 cells") != NULL);
  def = sf_vof_default_def(10, 10, -1.0);
  SF_CHECK_INT(t, sf_vof_create(&def, NULL, &v, &err), SF_ERR_INPUT);
  def = sf_vof_default_def(10, 10, 0.1);
  def.bc[SF_VOF_LEFT].kind = SF_VOF_BC_PERIODIC;
  SF_CHECK_INT(t, sf_vof_create(&def, NULL, &v, &err), SF_ERR_INPUT);
  SF_CHECK(t, strstr(err.message, "periodic") != NULL);
  def = sf_vof_default_def(10, 10, 0.1);
  def.bc[SF_VOF_TOP].value = 1.5;
  SF_CHECK_INT(t, sf_vof_create(&def, NULL, &v, &err), SF_ERR_INPUT);

  def = sf_vof_default_def(10, 10, 0.1);
  SF_CHECK_INT(t, sf_vof_create(&def, NULL, &v, &err), SF_OK);
  sf_real *f = new_field(v), *g = new_field(v);
  sf_real uf[11 * 10], vf[10 * 11];
  uniform_field(&def, uf, vf, 2.0, -1.0);
  sf_vof_init_half_plane(v, f, 0.3, 1.0, 0.55);
  memcpy(g, f, sf_vof_field_size(v) * sizeof *f);
  double dt_max = sf_vof_max_dt(v, uf, vf);
  SF_CHECK_CLOSE(t, dt_max, 0.5 * 0.1 / 2.0, 1e-15);
  SF_CHECK_INT(t, sf_vof_advect(v, f, uf, vf, 1.5 * dt_max, 0, NULL, &err), SF_ERR_NUMERIC);
  SF_CHECK(t, strstr(err.message, "reduce the time step") != NULL);
  SF_CHECK(t, memcmp(f, g, sf_vof_field_size(v) * sizeof *f) == 0);
  uf[7] = NAN;
  SF_CHECK_INT(t, sf_vof_advect(v, f, uf, vf, 0.1 * dt_max, 0, NULL, &err), SF_ERR_NUMERIC);
  free(f);
  free(g);
  sf_vof_destroy(&v);
}

int main(int argc, char **argv) {
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(plic_area_and_alpha_are_inverse),
      SF_TEST_ENTRY(cell_segment_of_a_known_line),
      SF_TEST_ENTRY(surface_height_of_flat_and_tilted_fills),
      SF_TEST_ENTRY(myc_reconstructs_lines_closely),
      SF_TEST_ENTRY(implicit_init_matches_exact_disk),
      SF_TEST_ENTRY(translation_of_a_disk_converges),
      SF_TEST_ENTRY(zalesak_disk_rotates_and_converges),
      SF_TEST_ENTRY(single_vortex_returns_and_converges),
      SF_TEST_ENTRY(outflow_budget_closes),
      SF_TEST_ENTRY(inflow_of_a_given_fraction),
      SF_TEST_ENTRY(dilation_budget_of_a_compressive_field),
      SF_TEST_ENTRY(ghosts_follow_boundary_conditions),
      SF_TEST_ENTRY(sweep_order_alternates_with_parity),
      SF_TEST_ENTRY(advection_is_deterministic_across_threads),
      SF_TEST_ENTRY(rejects_bad_input_and_large_steps),
#ifdef SF_VOF_SLOW /* the slow tier runs the fast list too */
      SF_TEST_ENTRY(slow_zalesak_fine),
      SF_TEST_ENTRY(slow_vortex_long),
#endif
  };
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
