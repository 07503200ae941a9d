/* test_vof3d.c — the VOF module in 3D against exact answers: the plane volume and its inverse,
 * a plane reconstructed and advected exactly, the free-surface height map of a tilted plane,
 * ghost layers of the six sides, the rotating sweep order, volume conservation to round-off and
 * convergence of the shape error under translation of a sphere and LeVeque's 3D deformation,
 * the boundary-flux budget, a z-independent 3D field against the 2D code, and determinism
 * across threads.
 *
 * Exact sphere fractions come from vof_exact.c (the integral over x of exact disk-rectangle
 * areas), independently of the module's PLIC code. */
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "sf_test.h"
#include "siloflow/vof.h"
#include "vof_exact.h"
#include "vof_run.h"

#define PI 3.14159265358979323846

/* ------------------------------------------------------------------ helpers */

static sf_vof *make_vof3(int nx, int ny, int nz, double h, sf_vof_bc_kind kind) {
  return vof_make(sf_vof_default_def_3d(nx, ny, nz, h), kind);
}

static sf_real *new_field(const sf_vof *v) {
  return vof_new_field(v);
}

/* Face velocity arrays vel[3], zeroed. */
static void new_velocity(const sf_vof *v, sf_real *vel[3]) {
  for (int d = 0; d < 3; d++) {
    vel[d] = calloc(sf_vof_face_count(v, d), sizeof(sf_real));
    if (vel[d] == NULL) abort();
  }
}

static void free_velocity(sf_real *vel[3]) {
  for (int d = 0; d < 3; d++) free(vel[d]);
}

static void uniform_velocity(const sf_vof *v, sf_real *vel[3], const double u[3]) {
  for (int d = 0; d < 3; d++)
    for (size_t n = 0; n < sf_vof_face_count(v, d); n++) vel[d][n] = u[d];
}

#define F3(v, f, i, j, k) \
  (f)[sf_vof_index_3d(sf_vof_get_def(v)->nx, sf_vof_get_def(v)->ny, (i), (j), (k))]

/* Exact fractions of the ball (c, r) (all periodic images within one box length L). */
static void ball_init(const sf_vof *v, sf_real *f, const double c[3], double r, double L) {
  const sf_vof_def *d = sf_vof_get_def(v);
  const double h = d->h, reach = r + h * sqrt(3.0);
  for (int k = 0; k < d->nz; k++)
    for (int j = 0; j < d->ny; j++)
      for (int i = 0; i < d->nx; i++) {
        double lo[3] = {i * h, j * h, k * h}, hi[3] = {lo[0] + h, lo[1] + h, lo[2] + h};
        double frac = 0.0;
        for (int img = 0; img < 27; img++) {
          double cc[3] = {c[0] + L * (img % 3 - 1), c[1] + L * (img / 3 % 3 - 1),
                          c[2] + L * (img / 9 - 1)};
          double dist = sqrt(pow(lo[0] + 0.5 * h - cc[0], 2) + pow(lo[1] + 0.5 * h - cc[1], 2) +
                             pow(lo[2] + 0.5 * h - cc[2], 2));
          if (dist > reach) continue;
          if (dist + 0.5 * h * sqrt(3.0) <= r)
            frac += 1.0;
          else
            frac += ball_box_volume(cc, r, lo, hi) / (h * h * h);
        }
        F3(v, f, i, j, k) = frac;
      }
  sf_vof_fill_ghosts(v, f);
}

/* sum |f - g| h^3 over the interior. */
static double l1_difference(const sf_vof *v, const sf_real *f, const sf_real *g) {
  const sf_vof_def *d = sf_vof_get_def(v);
  double e = 0.0;
  for (int k = 0; k < d->nz; k++)
    for (int j = 0; j < d->ny; j++)
      for (int i = 0; i < d->nx; i++) e += fabs(F3(v, f, i, j, k) - F3(v, g, i, j, k));
  return e * d->h * d->h * d->h;
}

typedef vof_run_stats run_stats;

static run_stats run3(sf_vof *v, sf_real *f, sf_real *vel[3], vof_field_fn field, void *user,
                      double dt, long nsteps) {
  return vof_run_checked(v, f, vel, field, user, dt, nsteps);
}

static double order(double e_coarse, double e_fine, double ratio) {
  return vof_order(e_coarse, e_fine, ratio);
}

/* Deterministic pseudo-random numbers in [0, 1) for the geometry tests (a 64-bit LCG). */
static double uniform01(unsigned long long *s) {
  *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(*s >> 11) / 9007199254740992.0;
}

/* ------------------------------------------------------------------ geometry */

/* The plane volume against hand values and against inclusion-exclusion over the cube's corners
 * (evaluated here in long double), and alpha(volume) as its inverse over random normals of every
 * sign (some with a zero or tiny component) and volumes: both exact, so the tolerance is
 * round-off (1e-14 for the round trip, 1e-13 against the long-double sum, which loses digits to
 * cancellation when a component is small). */
static void plane_volume_and_alpha_are_inverse(sf_test *t) {
  const sf_real x[3] = {1.0, 0.0, 0.0}, d3[3] = {1.0, 1.0, 1.0}, d2[3] = {1.0, 1.0, 0.0};
  SF_CHECK_CLOSE(t, sf_vof_plane_volume(x, 0.3), 0.3, 1e-15);
  SF_CHECK_CLOSE(t, sf_vof_plane_volume(d3, 0.5), 0.125 / 6.0, 1e-15); /* corner tetrahedron */
  SF_CHECK_CLOSE(t, sf_vof_plane_volume(d3, 1.5), 0.5, 1e-15);
  SF_CHECK_CLOSE(t, sf_vof_plane_volume(d3, 2.5), 1.0 - 0.125 / 6.0, 1e-15);
  SF_CHECK_CLOSE(t, sf_vof_plane_volume(d2, 0.5), 0.125, 1e-15); /* a prism on a triangle */
  const sf_real neg[3] = {-1.0, 0.0, 0.0};                       /* -X <= -0.25: X >= 1/4 */
  SF_CHECK_CLOSE(t, sf_vof_plane_volume(neg, -0.25), 0.75, 1e-15);
  /* 0.2 X + 0.3 Y + 0.5 Z <= 0.45: (a^3 - (a - 0.2)^3 - (a - 0.3)^3) / (6 0.03) = 0.072125/0.18 */
  const sf_real m[3] = {0.2, 0.3, 0.5};
  SF_CHECK_CLOSE(t, sf_vof_plane_volume(m, 0.45), 0.072125 / 0.18, 1e-15);
  unsigned long long seed = 12345;
  double worst_ie = 0.0, worst_trip = 0.0;
  for (int n = 0; n < 2000; n++) {
    sf_real mm[3];
    for (int d = 0; d < 3; d++) mm[d] = 2.0 * uniform01(&seed) - 1.0;
    if (n % 10 == 1) mm[n % 3] = 0.0;                    /* a 2D normal */
    if (n % 10 == 2) mm[(n + 1) % 3] = 1e-9 * mm[n % 3]; /* a tiny component */
    if (n % 10 == 3) mm[0] = mm[1] = 0.0;                /* along an axis */
    if (n % 10 == 4) mm[1] = mm[2];                      /* two equal components */
    double s = fabs(mm[0]) + fabs(mm[1]) + fabs(mm[2]);
    for (int q = 0; q <= 20; q++) {
      double vol = q < 20 ? uniform01(&seed) : (n % 2 ? 1e-10 : 1.0 - 1e-10);
      double alpha = sf_vof_plane_alpha(mm, vol);
      worst_trip = fmax(worst_trip, fabs(sf_vof_plane_volume(mm, alpha) - vol));
      /* Against inclusion-exclusion for well-conditioned normals (every |m| >= 0.1 s). */
      if (fmin(fabs(mm[0]), fmin(fabs(mm[1]), fabs(mm[2]))) >= 0.1 * s) {
        double pos[3], a = 0.0 + alpha;
        for (int d = 0; d < 3; d++) {
          pos[d] = fabs(mm[d]);
          if (mm[d] < 0) a -= mm[d];
        }
        double probe = a * (0.5 + uniform01(&seed));
        worst_ie = fmax(worst_ie, fabs(sf_vof_plane_volume(mm, probe - (a - alpha)) -
                                       cube_plane_volume(pos, probe)));
      }
    }
  }
  printf("  plane volume: round trip %.2e, vs inclusion-exclusion %.2e\n", worst_trip, worst_ie);
  SF_CHECK(t, worst_trip < 1e-14);
  SF_CHECK(t, worst_ie < 1e-13);
}

/* A plane y = y0 + sx x + sz z (slopes 0.15 and -0.1: grains below) in a 24^3 box: the
 * initial fractions are its exact volumes, and every cut cell away from the sides (where the
 * 3x3x3 block is inside the box) must be reconstructed with the plane's own normal and constant
 * to round-off (1e-12): MYC's centred candidate is exact for a plane that crosses the 3-cell
 * columns of the block, and the choice must keep it. Advected by a uniform velocity for 3
 * steps (all three sweep orders), the cells farther than 2 cells per sweep from any side (the
 * reach of the boundary ghosts) must equal the exact volumes of the translated plane, computed
 * here by inclusion-exclusion, to 1e-12. */
static void plane_is_reconstructed_and_advected_exactly(sf_test *t) {
  const int n = 24;
  const double h = 1.0 / n, sx = 0.15, sz = -0.1, y0 = 0.47;
  sf_vof *v = make_vof3(n, n, n, h, SF_VOF_BC_OUTFLOW);
  sf_real *f = new_field(v);
  const sf_real nrm[3] = {-sx, 1.0, -sz}; /* -sx x + y - sz z <= y0 */
  sf_vof_init_plane(v, f, nrm, y0);
  const size_t cells = (size_t)n * n * n;
  sf_real *m[3], *al = calloc(cells, sizeof *al);
  for (int d = 0; d < 3; d++) m[d] = calloc(cells, sizeof(sf_real));
  sf_vof_reconstruct_nd(v, f, m, al);
  const double s1 = sx + 1.0 + fabs(sz);
  double worst_n = 0.0, worst_a = 0.0;
  int cut = 0;
  for (int k = 1; k < n - 1; k++)
    for (int j = 1; j < n - 1; j++)
      for (int i = 1; i < n - 1; i++) {
        double fc = F3(v, f, i, j, k);
        if (fc < 1e-9 || fc > 1 - 1e-9) continue;
        size_t c = ((size_t)k * n + j) * n + i;
        for (int d = 0; d < 3; d++) worst_n = fmax(worst_n, fabs(m[d][c] - nrm[d] / s1));
        /* In cell units: (nrm h) . X <= y0 - nrm . (i, j, k) h, divided by h |nrm|_1. */
        double a = (y0 - h * (nrm[0] * i + nrm[1] * j + nrm[2] * k)) / (h * s1);
        worst_a = fmax(worst_a, fabs(al[c] - a));
        cut++;
      }
  printf("  plane: %d cut cells, normal error %.2e, alpha error %.2e\n", cut, worst_n, worst_a);
  SF_CHECK(t, cut > 500);
  SF_CHECK(t, worst_n < 1e-12);
  SF_CHECK(t, worst_a < 1e-12);

  sf_real *vel[3], *g = new_field(v);
  new_velocity(v, vel);
  const double u[3] = {0.7, -0.4, 0.5}, dt = 0.4 * h / 0.7;
  uniform_velocity(v, vel, u);
  const sf_real *const cv[3] = {vel[0], vel[1], vel[2]};
  double worst = 0.0;
  const int margin = 6; /* a sweep moves the sides' influence by at most 2 cells: 5 after 3 */
  for (int order = 0; order < 3; order++) {
    memcpy(g, f, sf_vof_field_size(v) * sizeof *f);
    SF_CHECK_INT(t, sf_vof_advect_nd(v, g, cv, dt, order, NULL, NULL), SF_OK);
    for (int k = margin; k < n - margin; k++)
      for (int j = margin; j < n - margin; j++)
        for (int i = margin; i < n - margin; i++) {
          /* The translated plane nrm . (x - u dt) <= y0 in cell units, -sx X reflected into
           * sx (1 - X) (sz < 0: -sz > 0 already). */
          double c = y0 + dt * (nrm[0] * u[0] + nrm[1] * u[1] + nrm[2] * u[2]);
          c -= h * (nrm[0] * i + nrm[1] * j + nrm[2] * k);
          double mm[3] = {sx * h, h, -sz * h};
          double exact = fmin(1.0, fmax(0.0, cube_plane_volume(mm, c + sx * h)));
          worst = fmax(worst, fabs(F3(v, g, i, j, k) - exact));
        }
  }
  printf("  plane advected one step (3 sweep orders): max error %.2e\n", worst);
  SF_CHECK(t, worst < 1e-12);
  free(g);
  free_velocity(vel);
  for (int d = 0; d < 3; d++) free(m[d]);
  free(al);
  free(f);
  sf_vof_destroy(&v);
}

/* The height map of a tilted plane y = y0 + sx x + sz z over a 20 x 40 x 16 box (grains below):
 * the initial fractions are exact volumes, so the total volume equals the prism's and the height
 * of every (x, z) column equals the plane at the column's centre, both to round-off (1e-12:
 * sums of ~40 terms per column, ~1e4 in all). A layer resting on light fluid keeps its top. */
static void height_map_of_a_tilted_plane(sf_test *t) {
  const int nx = 20, ny = 40, nz = 16;
  const double h = 0.05; /* box 1 x 2 x 0.8 */
  sf_vof *v = make_vof3(nx, ny, nz, h, SF_VOF_BC_SYMMETRIC);
  sf_real *f = new_field(v), height[20 * 16];
  const double cases[3][3] = {{0.9, 0.0, 0.0}, {0.7, 0.3, -0.2}, {0.5, 1.0, 0.6}};
  for (int c = 0; c < 3; c++) {
    double y0 = cases[c][0], sx = cases[c][1], sz = cases[c][2];
    const sf_real nrm[3] = {-sx, 1.0, -sz};
    sf_vof_init_plane(v, f, nrm, y0);
    /* Mean height over [0, 1] x [0, 0.8] times the area. */
    SF_CHECK_REL(t, sf_vof_volume(v, f), (y0 + 0.5 * sx + 0.4 * sz) * 0.8, 1e-12);
    sf_vof_surface_height(v, f, height);
    double worst = 0.0;
    for (int k = 0; k < nz; k++)
      for (int i = 0; i < nx; i++)
        worst =
            fmax(worst, fabs(height[k * nx + i] - (y0 + sx * (i + 0.5) * h + sz * (k + 0.5) * h)));
    printf("  height map y0 = %.2f, slopes (%.1f, %.1f): max error %.2e\n", y0, sx, sz, worst);
    SF_CHECK(t, worst < 1e-12);
  }
  /* Grains only in y in [0.5, 0.81]: empty below, the top is still 0.81. */
  const sf_real flat[3] = {0.0, 1.0, 0.0};
  sf_vof_init_plane(v, f, flat, 0.81);
  for (int k = 0; k < nz; k++)
    for (int j = 0; j < 10; j++)
      for (int i = 0; i < nx; i++) F3(v, f, i, j, k) = 0.0;
  sf_vof_surface_height(v, f, height);
  SF_CHECK_CLOSE(t, height[7 * nx + 3], 0.81, 1e-12);
  free(f);
  sf_vof_destroy(&v);
}

/* Ghost layers on the six sides: mirror, copy, value, periodic; edges and corners from the
 * later directions' rules applied to the earlier ghosts (z applied last). */
static void ghosts_of_six_sides(sf_test *t) {
  const int nx = 5, ny = 4, nz = 6;
  sf_vof_def def = sf_vof_default_def_3d(nx, ny, nz, 0.1);
  def.bc[SF_VOF_RIGHT] = (sf_vof_bc){SF_VOF_BC_OUTFLOW, 0.0};
  def.bc[SF_VOF_BOTTOM] = (sf_vof_bc){SF_VOF_BC_VALUE, 0.25};
  def.bc[SF_VOF_TOP] = (sf_vof_bc){SF_VOF_BC_VALUE, 0.75};
  def.bc[SF_VOF_FRONT] = def.bc[SF_VOF_BACK] = (sf_vof_bc){SF_VOF_BC_PERIODIC, 0.0};
  sf_vof *v = NULL;
  SF_CHECK_INT(t, sf_vof_create(&def, NULL, &v, NULL), SF_OK);
  SF_CHECK_INT(t, sf_vof_dim(v), 3);
  SF_CHECK(t, sf_vof_field_size(v) == (size_t)9 * 8 * 10);
  sf_real *f = new_field(v);
  for (int k = 0; k < nz; k++)
    for (int j = 0; j < ny; j++)
      for (int i = 0; i < nx; i++) F3(v, f, i, j, k) = (i + 10.0 * j + 100.0 * k) / 1000.0;
  sf_vof_fill_ghosts(v, f);
#define G(i, j, k) F3(v, f, (i), (j), (k))
  for (int k = 0; k < nz; k++)
    for (int j = 0; j < ny; j++) {
      SF_CHECK(t, G(-1, j, k) == G(0, j, k) && G(-2, j, k) == G(1, j, k));
      SF_CHECK(t, G(nx, j, k) == G(nx - 1, j, k) && G(nx + 1, j, k) == G(nx - 1, j, k));
    }
  for (int k = 0; k < nz; k++)
    for (int i = -2; i < nx + 2; i++) {
      SF_CHECK(t, G(i, -1, k) == 0.25 && G(i, -2, k) == 0.25);
      SF_CHECK(t, G(i, ny, k) == 0.75 && G(i, ny + 1, k) == 0.75);
    }
  for (int j = -2; j < ny + 2; j++)
    for (int i = -2; i < nx + 2; i++) {
      SF_CHECK(t, G(i, j, -1) == G(i, j, nz - 1) && G(i, j, -2) == G(i, j, nz - 2));
      SF_CHECK(t, G(i, j, nz) == G(i, j, 0) && G(i, j, nz + 1) == G(i, j, 1));
    }
  /* A corner: x mirror, then y value, then z periodic. */
  SF_CHECK(t, G(-1, -1, -1) == 0.25 && G(-2, 2, nz + 1) == G(1, 2, 1));
#undef G
  free(f);
  sf_vof_destroy(&v);
}

/* True when the interior values of two fields are equal (==). */
static bool same_interior(const sf_vof *v, const sf_real *a, const sf_real *b) {
  const sf_vof_def *d = sf_vof_get_def(v);
  for (int k = 0; k < d->nz; k++)
    for (int j = 0; j < d->ny; j++)
      for (int i = 0; i < d->nx; i++)
        if (F3(v, a, i, j, k) != F3(v, b, i, j, k)) return false;
  return true;
}

/* The sweep order rotates with step_index mod 3: with a uniform velocity the c term vanishes and
 * a sweep with zero velocity is the identity, so one step with (u, v, w) equals, bit for bit,
 * three steps each with one component, in the order x y z (step 0), y z x (step 1), z x y
 * (step 2); the three orders give different fields for an oblique interface. The documented call
 * sequence (begin, fill + sweep per direction, fill, end) is sf_vof_advect_nd bit for bit. */
static void sweep_order_rotates(sf_test *t) {
  const int n = 12;
  const double h = 1.0 / n, dt = 0.5 * h;
  sf_vof *v = make_vof3(n, n, n, h, SF_VOF_BC_PERIODIC);
  sf_real *f0 = new_field(v), *a = new_field(v), *b = new_field(v);
  sf_real *res[3] = {new_field(v), new_field(v), new_field(v)};
  sf_real *vel[3], *one[3][3];
  new_velocity(v, vel);
  const double u[3] = {0.7, 0.4, -0.3};
  uniform_velocity(v, vel, u);
  for (int d = 0; d < 3; d++) {
    new_velocity(v, one[d]);
    double ud[3] = {0, 0, 0};
    ud[d] = u[d];
    uniform_velocity(v, one[d], ud);
  }
  const double c[3] = {0.45, 0.55, 0.5};
  ball_init(v, f0, c, 0.3, 1.0);
  const size_t bytes = sf_vof_field_size(v) * sizeof *f0;
  const sf_real *const cv[3] = {vel[0], vel[1], vel[2]};
  for (int step = 0; step < 3; step++) {
    memcpy(a, f0, bytes);
    memcpy(b, f0, bytes);
    SF_CHECK_INT(t, sf_vof_advect_nd(v, a, cv, dt, step, NULL, NULL), SF_OK);
    for (int s = 0; s < 3; s++) {
      int d = (step + s) % 3;
      SF_CHECK_INT(t, sf_vof_sweep_direction(v, step, s), d);
      const sf_real *const cd[3] = {one[d][0], one[d][1], one[d][2]};
      SF_CHECK_INT(t, sf_vof_advect_nd(v, b, cd, dt, 0, NULL, NULL), SF_OK);
    }
    SF_CHECK(t, same_interior(v, a, b));
    memcpy(res[step], a, bytes);
    /* The call sequence. */
    memcpy(b, f0, bytes);
    SF_CHECK_INT(t, sf_vof_step_begin(v, b, cv, dt, step, NULL), SF_OK);
    for (int s = 0; s < 3; s++) {
      sf_vof_fill_ghosts(v, b);
      sf_vof_sweep(v, b, s);
    }
    sf_vof_fill_ghosts(v, b);
    sf_vof_step_end(v, NULL);
    SF_CHECK(t, memcmp(a, b, bytes) == 0);
  }
  SF_CHECK(t, !same_interior(v, res[0], res[1]) && !same_interior(v, res[1], res[2]));
  for (int d = 0; d < 3; d++) free_velocity(one[d]);
  free_velocity(vel);
  free(f0);
  free(a);
  free(b);
  for (int k = 0; k < 3; k++) free(res[k]);
  sf_vof_destroy(&v);
}

/* ------------------------------------------------------------------ advection */

/* A sphere of radius 0.3 translated by the diagonal velocity (1, 1, 1) for one period of the
 * periodic unit box (T = 1, CFL 0.4 in each direction): the volume is conserved to round-off
 * (1e-12 relative), f stays within [0, 1] to 1e-12, and the L1 shape error against the exact
 * initial fractions converges. PLIC with a second-order normal represents a smooth surface with
 * O(h^2) error per cut cell over O(h^-2) cut cells of volume h^3: an O(h^2) L1 error is the
 * expected order (the 2D translation measured 1.8 and 2.4). Measured: L1/V = 2.88e-2, 6.11e-3,
 * 1.26e-3 at N = 16, 32, 64 (r = 4.8 to 19 cells), orders 2.24 and 2.28; we require > 1.5
 * between N = 16 and 32 (with r = 0.2, 3.2 cells at N = 16, the coarse grid is not yet in the
 * asymptotic range: order 1.4). */
static double translation_error(sf_test *t, int n) {
  const double h = 1.0 / n, c[3] = {0.35, 0.4, 0.45}, r = 0.3;
  sf_vof *v = make_vof3(n, n, n, h, SF_VOF_BC_PERIODIC);
  sf_real *f = new_field(v), *exact = new_field(v), *vel[3];
  new_velocity(v, vel);
  const double u[3] = {1.0, 1.0, 1.0};
  uniform_velocity(v, vel, u);
  ball_init(v, exact, c, r, 1.0);
  memcpy(f, exact, sf_vof_field_size(v) * sizeof *f);
  SF_CHECK_REL(t, sf_vof_volume(v, exact), 4.0 / 3.0 * PI * r * r * r, 1e-12);
  long steps = (long)(2.5 * n);
  run_stats st = run3(v, f, vel, NULL, NULL, 1.0 / steps, steps);
  SF_CHECK_INT(t, st.status, SF_OK);
  SF_CHECK(t, fabs(st.volume1 - st.volume0) <= 1e-12 * st.volume0);
  SF_CHECK(t, st.max_budget_error <= 1e-13 * st.volume0);
  SF_CHECK(t, st.f_min >= -1e-12 && st.f_max <= 1.0 + 1e-12);
  double e = l1_difference(v, f, exact) / st.volume0;
  printf("  sphere translation N=%d: L1/V %.4e, volume drift %.2e, f in [%.2e, 1%+.2e]\n", n, e,
         (st.volume1 - st.volume0) / st.volume0, st.f_min, st.f_max - 1.0);
  free_velocity(vel);
  free(f);
  free(exact);
  sf_vof_destroy(&v);
  return e;
}

static void translation_of_a_sphere_converges(sf_test *t) {
  double e16 = translation_error(t, 16), e32 = translation_error(t, 32);
  double o = order(e16, e32, 2.0);
  printf("  sphere translation observed order: %.2f\n", o);
  SF_CHECK(t, o > 1.5);
}

/* LeVeque's (1996) 3D deformation, u = 2 sin^2(pi x) sin(2 pi y) sin(2 pi z) g(t),
 * v = -sin(2 pi x) sin^2(pi y) sin(2 pi z) g(t), w = -sin(2 pi x) sin(2 pi y) sin^2(pi z) g(t),
 * g = cos(pi t / T): the sum of two 2D stream-function fields, psi1 = sin^2(pi x) sin^2(pi y)
 * sin(2 pi z) / pi in (x, y) and psi2 = sin^2(pi x) sin^2(pi z) sin(2 pi y) / pi in (x, z). Each
 * is set on the faces from node differences of its stream function in its plane (the other
 * coordinate at the cell centre), so the discrete divergence telescopes to round-off. */
typedef struct deform {
  double period;
  sf_real *base[3]; /* the unmodulated face velocities */
} deform;

static double psi_xy(double x, double y, double z) {
  double a = sin(PI * x), b = sin(PI * y);
  return a * a * b * b * sin(2 * PI * z) / PI;
}

static void deform_setup(deform *df, const sf_vof *v) {
  const sf_vof_def *d = sf_vof_get_def(v);
  const int nx = d->nx, ny = d->ny, nz = d->nz;
  const double h = d->h;
  new_velocity(v, df->base);
  sf_real *u = df->base[0], *vv = df->base[1], *w = df->base[2];
  for (int k = 0; k < nz; k++) {
    double zc = (k + 0.5) * h;
    for (int j = 0; j < ny; j++) {
      double yc = (j + 0.5) * h;
      for (int i = 0; i <= nx; i++) {
        double x = i * h;
        /* psi1 in (x, y) at z = zc: u += dpsi1/dy; psi2 in (x, z) at y = yc: u += dpsi2/dz. */
        u[((size_t)k * ny + j) * (nx + 1) + i] =
            (psi_xy(x, (j + 1) * h, zc) - psi_xy(x, j * h, zc)) / h +
            (psi_xy(x, (k + 1) * h, yc) - psi_xy(x, k * h, yc)) / h;
      }
    }
    for (int j = 0; j <= ny; j++)
      for (int i = 0; i < nx; i++)
        vv[((size_t)k * (ny + 1) + j) * nx + i] =
            -(psi_xy((i + 1) * h, j * h, zc) - psi_xy(i * h, j * h, zc)) / h;
  }
  for (int k = 0; k <= nz; k++)
    for (int j = 0; j < ny; j++) {
      double yc = (j + 0.5) * h;
      for (int i = 0; i < nx; i++)
        w[((size_t)k * ny + j) * nx + i] =
            -(psi_xy((i + 1) * h, k * h, yc) - psi_xy(i * h, k * h, yc)) / h;
    }
}

static void deform_field(const sf_vof *v, double t, sf_real *const vel[], void *user) {
  const deform *df = user;
  double g = cos(PI * t / df->period);
  for (int d = 0; d < 3; d++)
    for (size_t n = 0; n < sf_vof_face_count(v, d); n++) vel[d][n] = g * df->base[d][n];
}

/* The discrete divergence of the face velocities, max over cells (for the check that the field
 * is solenoidal to round-off). */
static double max_divergence(const sf_vof *v, sf_real *const vel[3]) {
  const sf_vof_def *d = sf_vof_get_def(v);
  const int nx = d->nx, ny = d->ny, nz = d->nz;
  double worst = 0.0;
  for (int k = 0; k < nz; k++)
    for (int j = 0; j < ny; j++)
      for (int i = 0; i < nx; i++) {
        double div = vel[0][((size_t)k * ny + j) * (nx + 1) + i + 1] -
                     vel[0][((size_t)k * ny + j) * (nx + 1) + i] +
                     vel[1][((size_t)k * (ny + 1) + j + 1) * nx + i] -
                     vel[1][((size_t)k * (ny + 1) + j) * nx + i] +
                     vel[2][((size_t)(k + 1) * ny + j) * nx + i] -
                     vel[2][((size_t)k * ny + j) * nx + i];
        worst = fmax(worst, fabs(div));
      }
  return worst;
}

/* The sphere r = 0.15 at (0.35, 0.35, 0.35) deformed and brought back (T = 1): volume to 1e-12,
 * bounds to 1e-12, and the L1 shape error at t = T against the initial sphere converging between
 * N = 16 and 32. The return error is the accumulated reconstruction error of a stretched surface:
 * second order for a resolved surface (2D vortex: 2.2); at these coarse grids the filament is
 * 2 to 4 cells thick at t = T/2, so we require an observed order > 1. */
static double deformation_error(sf_test *t, int n, int threads, long max_steps, sf_real **keep) {
  const double h = 1.0 / n, c[3] = {0.35, 0.35, 0.35}, r = 0.15;
  sf_vof_def def = sf_vof_default_def_3d(n, n, n, h);
  def.threads = threads;
  sf_vof *v = NULL;
  SF_CHECK_INT(t, sf_vof_create(&def, NULL, &v, NULL), SF_OK);
  sf_real *f = new_field(v), *exact = new_field(v), *vel[3];
  new_velocity(v, vel);
  deform df = {.period = 1.0};
  deform_setup(&df, v);
  SF_CHECK(t, max_divergence(v, df.base) < 1e-12);
  ball_init(v, exact, c, r, 1.0);
  memcpy(f, exact, sf_vof_field_size(v) * sizeof *f);
  /* max |u| <= 2: CFL 0.4 */
  const long steps = (long)ceil(df.period / (0.2 * h)),
             run_steps = max_steps > 0 ? max_steps : steps;
  run_stats st = run3(v, f, vel, deform_field, &df, df.period / steps, run_steps);
  SF_CHECK_INT(t, st.status, SF_OK);
  SF_CHECK(t, fabs(st.volume1 - st.volume0) <= 1e-12 * st.volume0);
  SF_CHECK(t, st.max_budget_error <= 1e-13 * st.volume0);
  SF_CHECK(t, st.f_min >= -1e-12 && st.f_max <= 1.0 + 1e-12);
  double e = l1_difference(v, f, exact) / st.volume0;
  printf(
      "  deformation N=%d (%ld of %ld steps): L1/V %.4e, volume drift %.2e, f in [%.2e, 1%+.2e]\n",
      n, run_steps, steps, e, (st.volume1 - st.volume0) / st.volume0, st.f_min, st.f_max - 1.0);
  free_velocity(vel);
  free_velocity(df.base);
  if (keep)
    *keep = f;
  else
    free(f);
  free(exact);
  sf_vof_destroy(&v);
  return e;
}

static void deformation_returns_and_converges(sf_test *t) {
  double e16 = deformation_error(t, 16, 1, 0, NULL), e32 = deformation_error(t, 32, 1, 0, NULL);
  double o = order(e16, e32, 2.0);
  printf("  deformation observed order: %.2f\n", o);
  SF_CHECK(t, o > 1.0);
}

/* The first 12 steps of the same deformation on 48^3 cells (above the threshold for threads)
 * with 1 and 2 threads: bit-identical fields. */
static void deformation_is_deterministic_across_threads(sf_test *t) {
  sf_real *a = NULL, *b = NULL;
  deformation_error(t, 48, 1, 12, &a);
  deformation_error(t, 48, 2, 12, &b);
  SF_CHECK(t, memcmp(a, b, (size_t)52 * 52 * 52 * sizeof(sf_real)) == 0);
  free(a);
  free(b);
}

#ifdef SF_VOF_SLOW
/* Slow tier: the sphere translation and the deformation one level finer (N = 32 -> 64): the
 * translation must keep its second order (> 1.8), the deformation's order must stay > 1. */
static void slow_translation_fine(sf_test *t) {
  double e32 = translation_error(t, 32), e64 = translation_error(t, 64);
  double o = order(e32, e64, 2.0);
  printf("  sphere translation observed order (32 -> 64): %.2f\n", o);
  SF_CHECK(t, o > 1.8);
}

static void slow_deformation_fine(sf_test *t) {
  double e32 = deformation_error(t, 32, 1, 0, NULL), e64 = deformation_error(t, 64, 1, 0, NULL);
  double o = order(e32, e64, 2.0);
  printf("  deformation observed order (32 -> 64): %.2f\n", o);
  SF_CHECK(t, o > 1.0);
}
#endif

/* A sphere carried by (1, 0.5, 0.7) out of a 2 x 1 x 1 box through the right, top and back
 * sides (all sides open, light fluid entering): every step the volume lost equals the boundary
 * outflow to round-off (1e-14 V0), nothing enters, the sphere leaves completely and the outflow
 * summed over steps and faces equals the initial volume (1e-13). */
static void outflow_budget_closes_in_3d(sf_test *t) {
  const int nx = 32, ny = 16, nz = 16;
  const double h = 2.0 / nx;
  sf_vof_def def = sf_vof_default_def_3d(nx, ny, nz, h);
  for (int s = 0; s < SF_VOF_SIDES; s++) def.bc[s] = (sf_vof_bc){SF_VOF_BC_OUTFLOW, 0.0};
  sf_vof *v = NULL;
  SF_CHECK_INT(t, sf_vof_create(&def, NULL, &v, NULL), SF_OK);
  sf_real *f = new_field(v), *vel[3];
  new_velocity(v, vel);
  const double u[3] = {1.0, 0.5, 0.7}, c[3] = {1.4, 0.6, 0.55};
  uniform_velocity(v, vel, u);
  ball_init(v, f, c, 0.25, 100.0);
  const sf_real *const cv[3] = {vel[0], vel[1], vel[2]};
  const double dt = 0.4 * h;
  const long steps = (long)ceil(1.0 / dt); /* the back edge passes x = 2 at t = 0.85 */
  double v0 = sf_vof_volume(v, f), vol = v0, total = 0.0, worst = 0.0;
  double side_sum[SF_VOF_SIDES] = {0};
  for (long n = 0; n < steps; n++) {
    sf_vof_fluxes fx;
    SF_CHECK_INT(t, sf_vof_advect_nd(v, f, cv, dt, n, &fx, NULL), SF_OK);
    const sf_real *sides[SF_VOF_SIDES] = {fx.left, fx.right, fx.bottom, fx.top, fx.front, fx.back};
    const size_t count[SF_VOF_SIDES] = {ny * nz, ny * nz, nx * nz, nx * nz, nx * ny, nx * ny};
    double sum = 0.0;
    for (int s = 0; s < SF_VOF_SIDES; s++)
      for (size_t q = 0; q < count[s]; q++) {
        side_sum[s] += sides[s][q];
        sum += sides[s][q];
      }
    SF_CHECK_CLOSE(t, fx.outflow, sum, 1e-15);
    SF_CHECK(t, fx.dilation == 0.0);
    double after = sf_vof_volume(v, f);
    worst = fmax(worst, fabs((vol - after) - fx.outflow));
    total += fx.outflow;
    vol = after;
  }
  SF_CHECK(t, side_sum[SF_VOF_LEFT] == 0.0 && side_sum[SF_VOF_BOTTOM] == 0.0 &&
                  side_sum[SF_VOF_FRONT] == 0.0);
  SF_CHECK(t, side_sum[SF_VOF_RIGHT] > 0 && side_sum[SF_VOF_TOP] > 0 && side_sum[SF_VOF_BACK] > 0);
  SF_CHECK(t, worst <= 1e-14 * v0);
  SF_CHECK(t, fabs(vol) <= 1e-14 * v0);
  SF_CHECK_REL(t, total, v0, 1e-13);
  printf("  3D outflow: V0 = %.6f, right %.6f, top %.6f, back %.6f, final V %.2e\n", v0,
         side_sum[SF_VOF_RIGHT], side_sum[SF_VOF_TOP], side_sum[SF_VOF_BACK], vol);
  free_velocity(vel);
  free(f);
  sf_vof_destroy(&v);
}

/* Grains entering through the front side (value 1) at w = 1 into an empty box whose back side is
 * open: the ghost is uniform, so the inflow is exactly w dt h^2 per face and the volume after
 * time t is exactly L_x L_y w t (to round-off), reported as negative outflow on the front. */
static void inflow_through_a_value_side(sf_test *t) {
  const int nx = 6, ny = 5, nz = 24;
  const double h = 1.0 / nz, dt = 0.3 * h;
  sf_vof_def def = sf_vof_default_def_3d(nx, ny, nz, h);
  def.bc[SF_VOF_FRONT] = (sf_vof_bc){SF_VOF_BC_VALUE, 1.0};
  def.bc[SF_VOF_BACK] = (sf_vof_bc){SF_VOF_BC_OUTFLOW, 0.0};
  sf_vof *v = NULL;
  SF_CHECK_INT(t, sf_vof_create(&def, NULL, &v, NULL), SF_OK);
  sf_real *f = new_field(v), *vel[3];
  new_velocity(v, vel);
  const double u[3] = {0.0, 0.0, 1.0};
  uniform_velocity(v, vel, u);
  sf_vof_fill_ghosts(v, f);
  const sf_real *const cv[3] = {vel[0], vel[1], vel[2]};
  double inflow = 0.0;
  const long steps = 40;
  for (long n = 0; n < steps; n++) {
    sf_vof_fluxes fx;
    SF_CHECK_INT(t, sf_vof_advect_nd(v, f, cv, dt, n, &fx, NULL), SF_OK);
    for (int q = 0; q < nx * ny; q++) inflow -= fx.front[q];
  }
  double exact = nx * ny * h * h * steps * dt;
  SF_CHECK_REL(t, sf_vof_volume(v, f), exact, 1e-13);
  SF_CHECK_REL(t, inflow, exact, 1e-13);
  double lo, hi;
  sf_vof_range(v, f, &lo, &hi);
  SF_CHECK(t, lo >= 0.0 && hi <= 1.0 + 1e-15);
  free_velocity(vel);
  free(f);
  sf_vof_destroy(&v);
}

/* A z-independent 3D field (a cylinder along z, periodic in z, w = 0) against the 2D code on
 * the same (x, y) grid: a disk r = 0.2 translated by (1, 1/2) for 40 steps in the periodic unit
 * square. The 3D planes of a z-independent field are the 2D lines (m_z = 0 by symmetry of the
 * block) and the 3D volume of such a plane is the 2D area, so every z-plane must reproduce the
 * 2D field; the two codes evaluate different formulas, so the agreement is to round-off
 * (1e-12), not bit for bit. */
static void z_independent_field_matches_2d(sf_test *t) {
  const int n = 32, nz = 4;
  const double h = 1.0 / n, dt = 0.4 * h;
  sf_vof_def d2 = sf_vof_default_def(n, n, h), d3 = sf_vof_default_def_3d(n, n, nz, h);
  for (int s = 0; s < SF_VOF_SIDES; s++) d2.bc[s].kind = d3.bc[s].kind = SF_VOF_BC_PERIODIC;
  sf_vof *v2 = NULL, *v3 = NULL;
  SF_CHECK_INT(t, sf_vof_create(&d2, NULL, &v2, NULL), SF_OK);
  SF_CHECK_INT(t, sf_vof_create(&d3, NULL, &v3, NULL), SF_OK);
  SF_CHECK_INT(t, sf_vof_dim(v2), 2);
  sf_real *f2 = new_field(v2), *f3 = new_field(v3), *vel[3];
  sf_real *uf = malloc(sf_vof_face_count(v2, 0) * sizeof *uf);
  sf_real *vf = malloc(sf_vof_face_count(v2, 1) * sizeof *vf);
  for (size_t q = 0; q < sf_vof_face_count(v2, 0); q++) uf[q] = 1.0;
  for (size_t q = 0; q < sf_vof_face_count(v2, 1); q++) vf[q] = 0.5;
  new_velocity(v3, vel);
  const double u[3] = {1.0, 0.5, 0.0};
  uniform_velocity(v3, vel, u);
  for (int j = 0; j < n; j++)
    for (int i = 0; i < n; i++) {
      double a = disk_rect_area(0.4, 0.45, 0.2, i * h, (i + 1) * h, j * h, (j + 1) * h) / (h * h);
      f2[sf_vof_index(n, i, j)] = a;
      for (int k = 0; k < nz; k++) F3(v3, f3, i, j, k) = a;
    }
  sf_vof_fill_ghosts(v2, f2);
  sf_vof_fill_ghosts(v3, f3);
  const sf_real *const cv[3] = {vel[0], vel[1], vel[2]};
  for (long s = 0; s < 40; s++) {
    SF_CHECK_INT(t, sf_vof_advect(v2, f2, uf, vf, dt, s, NULL, NULL), SF_OK);
    /* 3D step s + 1 - s mod 3... the 3D order rotates, the 2D one alternates: run the 3D step
     * whose x and y sweeps come in the 2D order (z sweeps are the identity for w = 0). */
    long s3 = s % 2 == 0 ? 0 : 1; /* x y z, or y z x */
    SF_CHECK_INT(t, sf_vof_advect_nd(v3, f3, cv, dt, s3, NULL, NULL), SF_OK);
  }
  double worst = 0.0;
  for (int k = 0; k < nz; k++)
    for (int j = 0; j < n; j++)
      for (int i = 0; i < n; i++)
        worst = fmax(worst, fabs(F3(v3, f3, i, j, k) - f2[sf_vof_index(n, i, j)]));
  printf("  z-independent 3D vs 2D: max difference %.2e\n", worst);
  SF_CHECK(t, worst < 1e-12);
  free(uf);
  free(vf);
  free_velocity(vel);
  free(f2);
  free(f3);
  sf_vof_destroy(&v2);
  sf_vof_destroy(&v3);
}

/* Four boxes of a periodic 16^3 field (2 x 2 in x and z, each 8 x 16 x 8 cells; halo sides in x
 * and z, periodic in y), stepped with the call sequence of vof.h and a halo exchange before
 * every sweep (here: the boxes' interiors gathered into the whole field, its ghosts filled,
 * every box's ghost layers copied back), must reproduce the undivided periodic field bit for
 * bit: the faces between boxes and the periodic faces get the same flux from both sides. */
typedef struct box {
  int ox, oz; /* offset of the box in the whole field, cells */
  sf_vof *v;
  sf_real *f, *vel[3];
} box;

static void gather_boxes(const sf_vof *whole, sf_real *fw, box *b, int nb) {
  const sf_vof_def *d = sf_vof_get_def(b[0].v);
  for (int n = 0; n < nb; n++)
    for (int k = 0; k < d->nz; k++)
      for (int j = 0; j < d->ny; j++)
        for (int i = 0; i < d->nx; i++)
          F3(whole, fw, b[n].ox + i, j, b[n].oz + k) = F3(b[n].v, b[n].f, i, j, k);
}

/* The halo exchange: every box's ghosts (and interior) from the whole field with its ghosts. */
static void exchange(const sf_vof *whole, sf_real *fw, box *b, int nb) {
  gather_boxes(whole, fw, b, nb);
  sf_vof_fill_ghosts(whole, fw);
  const sf_vof_def *d = sf_vof_get_def(b[0].v);
  for (int n = 0; n < nb; n++) {
    for (int k = -2; k < d->nz + 2; k++)
      for (int j = -2; j < d->ny + 2; j++)
        for (int i = -2; i < d->nx + 2; i++)
          F3(b[n].v, b[n].f, i, j, k) = F3(whole, fw, b[n].ox + i, j, b[n].oz + k);
    sf_vof_fill_ghosts(b[n].v, b[n].f); /* the box's own (y) sides */
  }
}

static void halo_boxes_reproduce_the_whole_field(sf_test *t) {
  const int n = 16, bxs = 8;
  const double h = 1.0 / n, dt = 0.2 * h; /* max |u| <= 2: CFL 0.4 */
  sf_vof *whole = make_vof3(n, n, n, h, SF_VOF_BC_PERIODIC);
  sf_real *ref = new_field(whole), *fw = new_field(whole), *vel[3];
  new_velocity(whole, vel);
  /* A non-uniform, solenoidal field: the deformation (periodic in the unit box). */
  deform df = {.period = 1.0};
  deform_setup(&df, whole);
  for (int d = 0; d < 3; d++)
    memcpy(vel[d], df.base[d], sf_vof_face_count(whole, d) * sizeof(sf_real));
  /* The periodic contract: the last faces carry the first faces' velocities (sin(pi) is not 0
   * in floating point, so the field alone leaves ~1e-32 there). */
  for (int a = 0; a < n; a++)
    for (int q = 0; q < n; q++) {
      vel[0][((size_t)a * n + q) * (n + 1) + n] = vel[0][((size_t)a * n + q) * (n + 1)];
      vel[1][((size_t)a * (n + 1) + n) * n + q] = vel[1][((size_t)a * (n + 1)) * n + q];
      vel[2][((size_t)n * n + a) * n + q] = vel[2][(size_t)a * n + q];
    }
  const double c[3] = {0.4, 0.45, 0.5};
  ball_init(whole, ref, c, 0.27, 1.0);
  memcpy(fw, ref, sf_vof_field_size(whole) * sizeof *fw);
  box b[4];
  for (int q = 0; q < 4; q++) {
    sf_vof_def def = sf_vof_default_def_3d(bxs, n, bxs, h);
    def.bc[SF_VOF_LEFT].kind = def.bc[SF_VOF_RIGHT].kind = SF_VOF_BC_HALO;
    def.bc[SF_VOF_FRONT].kind = def.bc[SF_VOF_BACK].kind = SF_VOF_BC_HALO;
    def.bc[SF_VOF_BOTTOM].kind = def.bc[SF_VOF_TOP].kind = SF_VOF_BC_PERIODIC;
    b[q].ox = bxs * (q % 2);
    b[q].oz = bxs * (q / 2);
    b[q].v = NULL;
    SF_CHECK_INT(t, sf_vof_create(&def, NULL, &b[q].v, NULL), SF_OK);
    b[q].f = new_field(b[q].v);
    new_velocity(b[q].v, b[q].vel);
    /* The box's faces are the whole field's faces from its offset. */
    for (int k = 0; k < bxs; k++)
      for (int j = 0; j < n; j++)
        for (int i = 0; i <= bxs; i++) {
          b[q].vel[0][((size_t)k * n + j) * (bxs + 1) + i] =
              vel[0][((size_t)(b[q].oz + k) * n + j) * (n + 1) + b[q].ox + i];
          if (i < bxs)
            b[q].vel[2][((size_t)k * n + j) * bxs + i] =
                vel[2][((size_t)(b[q].oz + k) * n + j) * n + b[q].ox + i];
        }
    for (int k = 0; k < bxs; k++)
      for (int j = 0; j <= n; j++)
        for (int i = 0; i < bxs; i++)
          b[q].vel[1][((size_t)k * (n + 1) + j) * bxs + i] =
              vel[1][((size_t)(b[q].oz + k) * (n + 1) + j) * n + b[q].ox + i];
    for (int i = 0; i < bxs; i++) /* the top z-faces of the box */
      for (int j = 0; j < n; j++)
        b[q].vel[2][((size_t)bxs * n + j) * bxs + i] =
            vel[2][((size_t)(b[q].oz + bxs) * n + j) * n + b[q].ox + i];
    for (int k = 0; k < bxs; k++)
      for (int j = 0; j < n; j++)
        for (int i = 0; i < bxs; i++)
          F3(b[q].v, b[q].f, i, j, k) = F3(whole, ref, b[q].ox + i, j, b[q].oz + k);
  }
  const sf_real *const cv[3] = {vel[0], vel[1], vel[2]};
  for (long step = 0; step < 9; step++) {
    SF_CHECK_INT(t, sf_vof_advect_nd(whole, ref, cv, dt, step, NULL, NULL), SF_OK);
    for (int q = 0; q < 4; q++) {
      const sf_real *const bv[3] = {b[q].vel[0], b[q].vel[1], b[q].vel[2]};
      SF_CHECK_INT(t, sf_vof_step_begin(b[q].v, b[q].f, bv, dt, step, NULL), SF_OK);
    }
    for (int s = 0; s < 3; s++) {
      exchange(whole, fw, b, 4);
      for (int q = 0; q < 4; q++) sf_vof_sweep(b[q].v, b[q].f, s);
    }
    double vol = 0.0;
    for (int q = 0; q < 4; q++) {
      sf_vof_step_end(b[q].v, NULL);
      vol += sf_vof_volume(b[q].v, b[q].f);
    }
    SF_CHECK_REL(t, vol, sf_vof_volume(whole, ref), 1e-14);
  }
  gather_boxes(whole, fw, b, 4);
  SF_CHECK(t, same_interior(whole, fw, ref));
  double lo, hi;
  sf_vof_range(whole, ref, &lo, &hi);
  SF_CHECK(t, lo < 0.5 && hi > 0.5); /* the interface is still there */
  for (int q = 0; q < 4; q++) {
    free_velocity(b[q].vel);
    free(b[q].f);
    sf_vof_destroy(&b[q].v);
  }
  free_velocity(df.base);
  free_velocity(vel);
  free(ref);
  free(fw);
  sf_vof_destroy(&whole);
}

/* Bad 3D definitions are input errors that name what to change. */
static void rejects_bad_3d_definitions(sf_test *t) {
  sf_error err;
  sf_vof *v = NULL;
  sf_vof_def def = sf_vof_default_def_3d(8, 8, 0, 0.1);
  SF_CHECK_INT(t, sf_vof_create(&def, NULL, &v, &err), SF_ERR_INPUT);
  SF_CHECK(t, v == NULL && strstr(err.message, "nz") != NULL);
  def = sf_vof_default_def_3d(8, 8, 8, 0.1);
  def.bc[SF_VOF_BACK].kind = SF_VOF_BC_PERIODIC;
  SF_CHECK_INT(t, sf_vof_create(&def, NULL, &v, &err), SF_ERR_INPUT);
  SF_CHECK(t, strstr(err.message, "front") != NULL && strstr(err.message, "back") != NULL);
  def = sf_vof_default_def_3d(8, 8, 8, 0.1);
  def.bc[SF_VOF_FRONT].value = -0.5;
  SF_CHECK_INT(t, sf_vof_create(&def, NULL, &v, &err), SF_ERR_INPUT);
  /* In 2D the z sides are not used: a half-periodic z pair is accepted. */
  def = sf_vof_default_def(8, 8, 0.1);
  def.bc[SF_VOF_BACK].kind = SF_VOF_BC_PERIODIC;
  SF_CHECK_INT(t, sf_vof_create(&def, NULL, &v, &err), SF_OK);
  sf_vof_destroy(&v);
  /* A z-velocity beyond the CFL limit is refused like any other. */
  def = sf_vof_default_def_3d(8, 8, 8, 0.1);
  SF_CHECK_INT(t, sf_vof_create(&def, NULL, &v, &err), SF_OK);
  sf_real *f = new_field(v), *vel[3];
  new_velocity(v, vel);
  vel[2][100] = 3.0;
  const sf_real *const cv[3] = {vel[0], vel[1], vel[2]};
  SF_CHECK_CLOSE(t, sf_vof_max_dt_nd(v, cv), 0.5 * 0.1 / 3.0, 1e-15);
  SF_CHECK_INT(t, sf_vof_advect_nd(v, f, cv, 0.1, 0, NULL, &err), SF_ERR_NUMERIC);
  SF_CHECK(t, strstr(err.message, "reduce the time step") != NULL);
  free_velocity(vel);
  free(f);
  sf_vof_destroy(&v);
}

int main(int argc, char **argv) {
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(plane_volume_and_alpha_are_inverse),
      SF_TEST_ENTRY(plane_is_reconstructed_and_advected_exactly),
      SF_TEST_ENTRY(height_map_of_a_tilted_plane),
      SF_TEST_ENTRY(ghosts_of_six_sides),
      SF_TEST_ENTRY(sweep_order_rotates),
      SF_TEST_ENTRY(translation_of_a_sphere_converges),
      SF_TEST_ENTRY(deformation_returns_and_converges),
      SF_TEST_ENTRY(deformation_is_deterministic_across_threads),
      SF_TEST_ENTRY(outflow_budget_closes_in_3d),
      SF_TEST_ENTRY(inflow_through_a_value_side),
      SF_TEST_ENTRY(z_independent_field_matches_2d),
      SF_TEST_ENTRY(halo_boxes_reproduce_the_whole_field),
      SF_TEST_ENTRY(rejects_bad_3d_definitions),
#ifdef SF_VOF_SLOW /* the slow tier runs the fast list too */
      SF_TEST_ENTRY(slow_translation_fine),
      SF_TEST_ENTRY(slow_deformation_fine),
#endif
  };
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
