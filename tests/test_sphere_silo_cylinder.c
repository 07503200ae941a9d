/* test_sphere_silo_cylinder.c — the cylindrical silo of spheres (sphere_silo_cylinder.c and
 * the shape switch of sphere_silo.c): the floor disk ends under the tube's shell, a sphere
 * rests on the curved wall, the window's edges let a sphere through exactly where the
 * geometry says, a frictionless sphere pressed on the wall falls freely, the deposit fills
 * the circle at rest without overlap, and a short discharge counts every sphere with its mass
 * and keeps N. The silo is small (diameter 12 mm, 200 – 350 beads of d = 1.129 mm) so that
 * each test runs in seconds. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "sf_test.h"
#include "siloflow/shapes3d.h"
#include "siloflow/sphere_silo.h"
#include "sphere_overlap.h"

static const double pi = 3.14159265358979323846;

/* Diameter 12 mm, window of arc 6 mm and heights [1.5, 5.5] mm, H = 40 mm, 250 spheres. */
static sf_sphere_silo_params small_cylinder(uint64_t seed) {
  sf_sphere_silo_params p = sf_sphere_silo_cylinder_default_params();
  p.geometry.L = 0.012;
  p.geometry.W = 6e-3;
  p.geometry.orifice.y0 = 1.5e-3;
  p.geometry.orifice.D = 4e-3;
  p.particles = 250;
  p.seed = seed;
  return p;
}

static sf_sphere_silo *created(const sf_sphere_silo_params *p) {
  sf_sphere_silo *s = NULL;
  sf_error err;
  if (sf_sphere_silo_create(p, &s, &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    exit(1);
  }
  return s;
}

static sf_sphere_silo *deposited(sf_test *t, const sf_sphere_silo_params *p,
                                 sf_sphere_deposit_info *info) {
  sf_sphere_silo *s = created(p);
  sf_error err;
  if (sf_sphere_silo_deposit(s, info, &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    exit(1);
  }
  SF_CHECK(t, info->settled);
  return s;
}

static void step_or_die(sf_sphere_silo *s, sf_sphere_silo_step_info *si) {
  sf_error err;
  if (sf_sphere_silo_step(s, si, &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    exit(1);
  }
}

/* Distance of a centre from the silo's axis (L/2, L/2). */
static double radius_of(const sf_sphere_silo_params *p, const double *x) {
  const double c = 0.5 * p->geometry.L;
  return hypot(x[0] - c, x[2] - c);
}

/* (a) The floor disk and the outlet radius (shapes3d.h, sphere_silo.h). A disk of face
 * y = 1 mm, radius 5 mm, rho = 0.5 mm: above its face the distance is the height over it,
 * beyond its radius the distance to the rim's axis minus rho (exact, round-off only). The
 * cylindrical silo's walls: every point farther than R + 2 rho from the axis, at any height
 * (under the window, at the floor's level, below it) and any angle, is outside the tube and
 * the floor (distance > 0): a sphere counted out touches no wall of the silo, so the floor
 * catches nothing that left. Under the window, the floor's flat face ends at R + rho: a sphere
 * of r = 0.5 mm at the height r (resting on a face y = 0) farther out, up to the outlet radius,
 * touches no floor (distance > r: beyond R + rho only the rounded rim, on which nothing rests;
 * a square plate floor [0, L]^2 would be a shelf out to R / cos(phi) there). A sphere in the
 * inner corner (centre at radius R - r, height r) touches both the tube and the floor
 * (distance r). */
static void floor_ends_under_the_wall(sf_test *t) {
  const double tol = 1e-15;
  sf_shape3 disk;
  double nrm[3];
  SF_CHECK(t, sf_shape3_disk(0.0, 0.0, 1e-3, 5e-3, 0.5e-3, &disk, NULL) == SF_OK);
  SF_CHECK(t, sf_shape3_disk(0.0, 0.0, 1e-3, 0.0, 0.5e-3, &disk, NULL) == SF_ERR_INPUT);
  SF_CHECK(t, sf_shape3_disk(0.0, 0.0, 1e-3, 5e-3, -1e-3, &disk, NULL) == SF_ERR_INPUT);
  SF_CHECK(t, sf_shape3_disk(0.0, 0.0, 1e-3, 5e-3, 0.5e-3, &disk, NULL) == SF_OK);
  const double above[3] = {3e-3, 3e-3, -2e-3}, beyond[3] = {0.0, 1e-3 - 0.5e-3 + 3e-3, 9e-3};
  SF_CHECK_CLOSE(t, sf_shape3_distance(&disk, above, nrm), 2e-3, tol);
  SF_CHECK_CLOSE(t, nrm[1], 1.0, tol);
  SF_CHECK_CLOSE(t, sf_shape3_distance(&disk, beyond, nrm), 5e-3 - 0.5e-3, tol);
  SF_CHECK_CLOSE(t, nrm[1], 0.6, tol);
  SF_CHECK_CLOSE(t, nrm[2], 0.8, tol);
  double lo[3], hi[3];
  sf_shape3_bounds(&disk, lo, hi);
  SF_CHECK_CLOSE(t, lo[1], 0.0, tol);
  SF_CHECK_CLOSE(t, hi[0], 5.5e-3, tol);

  const sf_sphere_silo_params p = small_cylinder(1);
  const double rho = 0.5 * p.d * (1.0 + 0.5 * p.dispersion), R = 0.5 * p.geometry.L;
  sf_shape3 walls[2];
  SF_CHECK(t, sf_shape3_cylinder_silo(&p.geometry, rho, walls, 2, NULL) == SF_OK);
  double closest = INFINITY;
  for (int a = 0; a < 72; a++)
    for (int h = 0; h < 40; h++) {
      const double phi = 2.0 * pi * a / 72.0, y = -3.0 * rho + h * 0.25e-3;
      const double q[3] = {R + (R + 2.0 * rho + 1e-9) * cos(phi), y,
                           R + (R + 2.0 * rho + 1e-9) * sin(phi)};
      for (int k = 0; k < 2; k++) closest = fmin(closest, sf_shape3_distance(&walls[k], q, nrm));
    }
  printf("outside the outlet radius: the nearest wall is %.3g m away\n", closest);
  SF_CHECK(t, closest > 0.0);
  const double r = 0.5e-3, corner[3] = {R - (R - r), r, R}, half = 0.5 * p.geometry.W / R;
  double shelf = INFINITY;
  for (int a = 0; a <= 20; a++)
    for (int q = 1; q <= 20; q++) {
      const double phi = half * (a / 10.0 - 1.0), rad = R + rho + q * rho / 20.0;
      const double x[3] = {R + rad * cos(phi), r, R + rad * sin(phi)};
      shelf = fmin(shelf, sf_shape3_distance(&walls[1], x, nrm) - r);
    }
  printf("under the window beyond R + rho, at the height r: the floor is %.3g m below\n", shelf);
  SF_CHECK(t, shelf > 0.0);
  SF_CHECK_CLOSE(t, sf_shape3_distance(&walls[0], corner, nrm), r, 1e-15);
  SF_CHECK_CLOSE(t, sf_shape3_distance(&walls[1], corner, nrm), r, 1e-15);
}

/* One sphere of radius r at x0 with velocity v0, `steps` steps; its end position and
 * velocity. With `g` NULL it is thrown in the silo of p (no spheres of its own, window
 * open, gravity -g y of p) and the spheres counted out are returned; otherwise in a world of
 * the silo's walls (tube and floor, sf_shape3_cylinder_silo with rho = d_M / 2 and the
 * coefficient mu_w of p) with the gravity g, and 0 is returned. */
static int64_t one_sphere(const sf_sphere_silo_params *p, const double *g, const double x0[3],
                          const double v0[3], double r, int steps, double x_end[3],
                          double v_end[3]) {
  sf_sphere_silo *s = NULL;
  sf_spheres *w = NULL;
  if (!g) {
    s = created(p);
    sf_sphere_silo_open(s);
    w = sf_sphere_silo_world(s);
  } else {
    const double rho = 0.5 * p->d * (1.0 + 0.5 * p->dispersion), L = p->geometry.L;
    sf_spheres_params wp = sf_spheres_default_params();
    wp.dt = p->dt;
    wp.theta = p->theta;
    wp.friction = p->friction_particle;
    wp.max_radius = rho;
    wp.capacity = 1;
    for (int a = 0; a < 3; a++) {
      wp.g[a] = g[a];
      wp.lo[a] = -4.0 * rho;
      wp.hi[a] = (a == 1 ? p->geometry.H : L) + 4.0 * rho;
    }
    sf_shape3 walls[2];
    if (sf_spheres_create(&wp, &w, NULL) != SF_OK ||
        sf_shape3_cylinder_silo(&p->geometry, rho, walls, 2, NULL) != SF_OK)
      exit(1);
    for (int k = 0; k < 2; k++) sf_spheres_add_wall(w, &walls[k], p->friction_wall);
  }
  if (sf_spheres_add(w, x0, r, NULL, NULL) != SF_OK) exit(1);
  sf_spheres_bodies b = sf_spheres_get_bodies(w);
  for (int a = 0; a < 3; a++) b.v[a] = v0[a];
  for (int k = 0; k < steps; k++) {
    sf_sphere_silo_step_info si;
    sf_error err;
    if (s)
      step_or_die(s, &si);
    else if (sf_spheres_step(w, &si.world, &err) != SF_OK) {
      fprintf(stderr, "%s\n", err.message);
      exit(1);
    }
  }
  b = sf_spheres_get_bodies(w);
  for (int a = 0; a < 3; a++) {
    x_end[a] = b.x[a];
    v_end[a] = b.v[a];
  }
  int64_t out = 0;
  if (s) {
    out = sf_sphere_silo_get_counters(s)->spheres_out;
    sf_sphere_silo_destroy(&s);
  } else {
    sf_spheres_destroy(&w);
  }
  return out;
}

/* (b) A sphere pushed against the curved wall rests on it: gravity (9.81 m/s^2) horizontal
 * towards the angle phi, the sphere released on the axis; with theta = 1 and e = 0 it stops
 * at the wall with zero gap, its centre at radius R - r at the angle phi exactly (one
 * contact, the exact gap condition: round-off only, 1e-12 m) and at rest (1e-12 m/s). Three
 * places: opposite the window; below the window (its top 1 mm below the lower edge's
 * torus); beside the window, at the window's height, 2 (r + rho) / R beyond its side edge
 * (its distance to the edge's axis is then more than r + rho: it touches the plain face). */
static void sphere_rests_on_the_wall(sf_test *t) {
  sf_sphere_silo_params p = small_cylinder(1);
  p.particles = 1;
  p.geometry.orifice.y0 = 3e-3; /* room below the window */
  const double R = 0.5 * p.geometry.L, r = 0.5e-3;
  const double rho = 0.5 * p.d * (1.0 + 0.5 * p.dispersion), half = 0.5 * p.geometry.W / R;
  const double y0 = p.geometry.orifice.y0, D = p.geometry.orifice.D;
  const double phis[3] = {pi + 0.3, 0.0, half + 2.0 * (r + rho) / R};
  const double ys[3] = {20e-3, y0 - rho - r - 1e-3, y0 + 0.5 * D};
  for (int q = 0; q < 3; q++) {
    const double g[3] = {9.81 * cos(phis[q]), 0.0, 9.81 * sin(phis[q])};
    const double x0[3] = {R, ys[q], R}, v0[3] = {0.0, 0.0, 0.0};
    double x[3], v[3];
    SF_CHECK_INT(t, one_sphere(&p, g, x0, v0, r, 300, x, v), 0);
    const double dx = x[0] - R, dz = x[2] - R;
    printf("rest %d: radius R - r %+.3g m, angle %+.3g rad, speed %.3g m/s\n", q,
           hypot(dx, dz) - (R - r), remainder(atan2(dz, dx) - phis[q], 2.0 * pi),
           sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
    SF_CHECK_CLOSE(t, hypot(dx, dz), R - r, 1e-12);
    SF_CHECK_CLOSE(t, remainder(atan2(dz, dx) - phis[q], 2.0 * pi), 0.0, 1e-9);
    SF_CHECK_CLOSE(t, x[1], ys[q], 1e-12);
    SF_CHECK_CLOSE(t, sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]), 0.0, 1e-12);
  }
}

/* (c) The window's edges (no gravity, a sphere of r = 0.5 mm thrown from the axis at
 * 0.5 m/s, horizontally at the angle phi and height y). Its path, a ray from the axis,
 * misses the side edge's axis (radius R + rho, angle half) by (R + rho) sin(half - phi), so it
 * passes when that is more than r + rho: phi < phi* = half - asin((r + rho) / (R + rho)); the
 * lower edge's axis is at height y0 - rho, so along phi = 0 it passes when y > y0 + r. Thrown
 * 0.02 rad inside phi* or 0.1 mm above y0 + r it is untouched (its velocity the thrown one to
 * round-off) one step before it would pass the outlet radius R + 2 rho, and counted out once
 * 10 steps later; 0.02 rad outside phi* or 0.1 mm below y0 + r it has touched the edge by then
 * and lost the normal part of its speed (e = 0; it may slide over the edge and leave later);
 * thrown beside the window it stops on the face at radius R - r and stays in. */
static void window_edges_let_through_exactly(sf_test *t) {
  sf_sphere_silo_params p = small_cylinder(1);
  p.particles = 1;
  p.geometry.g = 0.0;
  const double R = 0.5 * p.geometry.L, r = 0.5e-3, V = 0.5;
  const double rho = 0.5 * p.d * (1.0 + 0.5 * p.dispersion), half = 0.5 * p.geometry.W / R;
  const double y0 = p.geometry.orifice.y0, ym = y0 + 0.5 * p.geometry.orifice.D;
  const double phi_star = half - asin((r + rho) / (R + rho));
  /* the last step before the untouched sphere passes the outlet radius */
  const int before = (int)floor((R + 2.0 * rho - r) / (V * p.dt)) - 1;
  const double phis[5] = {phi_star - 0.02, phi_star + 0.02, 0.0, 0.0, half + 2.0 * (r + rho) / R};
  const double ys[5] = {ym, ym, y0 + r + 1e-4, y0 + r - 1e-4, ym};
  for (int q = 0; q < 5; q++) {
    const double x0[3] = {R, ys[q], R}, v0[3] = {V * cos(phis[q]), 0.0, V * sin(phis[q])};
    double x[3], v[3], xe[3], ve[3];
    SF_CHECK_INT(t, one_sphere(&p, NULL, x0, v0, r, before, x, v), 0);
    const int64_t out = one_sphere(&p, NULL, x0, v0, r, before + 11, xe, ve);
    const double speed = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    printf(
        "throw %d (phi %.4f rad, y %.4g m): speed %.6g m/s at radius %.4g m, %lld out "
        "10 steps later\n",
        q, phis[q], ys[q], speed, hypot(x[0] - R, x[2] - R), (long long)out);
    if (q == 0 || q == 2) {
      SF_CHECK_CLOSE(t, v[0], v0[0], 1e-12);
      SF_CHECK_CLOSE(t, v[2], v0[2], 1e-12);
      SF_CHECK_INT(t, out, 1);
    } else if (q == 1 || q == 3) {
      SF_CHECK(t, speed < V - 1e-3);
    } else {
      SF_CHECK_CLOSE(t, hypot(xe[0] - R, xe[2] - R), R - r, 1e-12);
      SF_CHECK_INT(t, out, 0);
    }
  }
}

/* (d) A frictionless sphere pressed on the wall (gravity 1 m/s^2 horizontally towards
 * phi = pi, 9.81 m/s^2 down, mu_w = 0) falls freely: the wall's normal is horizontal, so its
 * height is y0 - g t^2 / 2 (theta = 1/2: the trapezoidal positions are exact for a constant
 * acceleration; 1e-9 relative to the distance fallen), and it stays on the wall at radius
 * R - r within the overlap theta = 1/2 lets a resting contact take, a_h dt^2 (4e-8 m). */
static void frictionless_sphere_falls_freely_on_the_wall(sf_test *t) {
  sf_sphere_silo_params p = small_cylinder(1);
  p.particles = 1;
  p.friction_wall = 0.0;
  p.theta = 0.5;
  const double R = 0.5 * p.geometry.L, r = 0.5e-3, y0 = 0.030, a_h = 1.0;
  const double g[3] = {-a_h, -9.81, 0.0};
  const double x0[3] = {R - (R - r), y0, R}, v0[3] = {0.0, 0.0, 0.0};
  const int steps = 250; /* 50 ms: 12 mm */
  double x[3], v[3];
  SF_CHECK_INT(t, one_sphere(&p, g, x0, v0, r, steps, x, v), 0);
  const double time = steps * p.dt, fall = 0.5 * 9.81 * time * time;
  printf("fell %.6g m (free fall %.6g m), radius R - r %+.3g m, vy %.6g m/s\n", y0 - x[1], fall,
         hypot(x[0] - R, x[2] - R) - (R - r), v[1]);
  SF_CHECK_REL(t, y0 - x[1], fall, 1e-9);
  SF_CHECK_REL(t, v[1], -9.81 * time, 1e-9);
  SF_CHECK_CLOSE(t, hypot(x[0] - R, x[2] - R), R - r, a_h * p.dt * p.dt);
  SF_CHECK_CLOSE(t, x[2], R, 1e-12);
}

/* (e) The deposit fills the cylinder at rest: KE per sphere below 1e-4 m g d (the settling
 * criterion, checked from the world); overlaps between spheres, with the tube's inner face
 * r = R (the door shut: the face is a plain cylinder) and with the floor y = 0 below 1 % of
 * d (theta = 1 keeps a resting gap exactly; the residual tolerance 1e-3 leaves
 * micrometres, as in the thin silo); a column over the whole circle (some centres in each
 * quadrant of the circle); the same bits for the same seed. */
static void deposit_fills_the_cylinder(sf_test *t) {
  sf_sphere_silo_params p = small_cylinder(3);
  p.particles = 200;
  sf_sphere_deposit_info info;
  sf_sphere_silo *s = deposited(t, &p, &info);
  sf_spheres *w = sf_sphere_silo_world(s);
  const double d = p.d, m = p.rho_p * pi / 6.0 * d * d * d, R = 0.5 * p.geometry.L;
  const double ke = sf_spheres_kinetic_energy(w) / p.particles / (m * 9.81 * d);
  sf_spheres_bodies b = sf_spheres_get_bodies(w);
  double wall = -INFINITY;
  int quadrant[4] = {0, 0, 0, 0};
  for (int k = 0; k < b.n; k++) {
    const double *x = b.x + 3 * k;
    wall = fmax(wall, fmax(radius_of(&p, x) + b.r[k] - R, b.r[k] - x[1]));
    quadrant[(x[0] > R ? 1 : 0) + (x[2] > R ? 2 : 0)]++;
  }
  const double pair = max_pair_overlap(w);
  printf(
      "deposit: %d steps, KE per sphere %.3g m g d, column %.2f d, overlap %.3g d "
      "(spheres), %.3g d (walls), quadrants %d %d %d %d\n",
      info.steps, ke, info.column_height / d, pair / d, wall / d, quadrant[0], quadrant[1],
      quadrant[2], quadrant[3]);
  SF_CHECK(t, ke < 1e-4);
  SF_CHECK(t, pair < 0.01 * d);
  SF_CHECK(t, wall < 0.01 * d);
  SF_CHECK_INT(t, b.n, p.particles);
  for (int q = 0; q < 4; q++) SF_CHECK(t, quadrant[q] > p.particles / 8);
  sf_sphere_deposit_info info2;
  sf_sphere_silo *s2 = deposited(t, &p, &info2);
  SF_CHECK(t, sf_spheres_state_hash(w) == sf_spheres_state_hash(sf_sphere_silo_world(s2)));
  sf_sphere_silo_destroy(&s2);
  sf_sphere_silo_destroy(&s);
}

/* (f) A short discharge (300 steps, 0.06 s after the opening) of 350 beads of one size
 * (dispersion 0) through a wider, lower window (arc 9 mm, heights [1, 5] mm; the column is
 * about 6 mm high): the mass out is the count
 * out times the bead's mass (1e-12 relative: a sum of equal terms), spheres leave (some), N and the
 * total mass are unchanged, after every step no centre is beyond the outlet radius R + 2 rho, and a
 * re-inserted sphere overlaps nothing. */
static void discharge_counts_every_sphere(sf_test *t) {
  sf_sphere_silo_params p = small_cylinder(4);
  p.dispersion = 0.0;
  p.particles = 350;
  p.geometry.W = 9e-3;
  p.geometry.orifice.y0 = 1e-3;
  sf_sphere_deposit_info info;
  sf_sphere_silo *s = deposited(t, &p, &info);
  sf_spheres *w = sf_sphere_silo_world(s);
  const double d = p.d, m = p.rho_p * pi / 6.0 * d * d * d, total = sf_sphere_silo_total_mass(s);
  const double r_out = 0.5 * p.geometry.L + d; /* R + 2 rho, rho = d / 2 */
  sf_sphere_silo_open(s);
  sf_sphere_silo_step_info si;
  double worst = -INFINITY, r_max = 0.0;
  for (int step = 0; step < 300; step++) {
    step_or_die(s, &si);
    if (si.spheres_out > 0) worst = fmax(worst, si.max_overlap);
    sf_spheres_bodies b = sf_spheres_get_bodies(w);
    for (int k = 0; k < b.n; k++) r_max = fmax(r_max, radius_of(&p, b.x + 3 * k));
  }
  const sf_sphere_silo_counters *c = sf_sphere_silo_get_counters(s);
  printf(
      "300 steps: %lld out (%.4g g/s), worst overlap of a re-inserted sphere %.3g d, "
      "largest radius R + %.3g d\n",
      (long long)c->spheres_out, 1e3 * c->mass_out / (300 * p.dt), worst / d,
      (r_max - 0.5 * p.geometry.L) / d);
  SF_CHECK(t, c->spheres_out > 5);
  SF_CHECK_REL(t, c->mass_out, (double)c->spheres_out * m, 1e-12);
  SF_CHECK_INT(t, c->reinserted, c->spheres_out);
  SF_CHECK(t, worst < 0.0);
  SF_CHECK(t, r_max <= r_out);
  SF_CHECK_INT(t, sf_spheres_get_bodies(w).n, p.particles);
  SF_CHECK_REL(t, sf_sphere_silo_total_mass(s), total, 1e-14);
  sf_sphere_silo_destroy(&s);
}

/* Bad input is refused with the parameter and its range. */
static void bad_cylinder_is_refused(sf_test *t) {
  sf_sphere_silo *s = NULL;
  sf_error err;
  sf_sphere_silo_params p = small_cylinder(1);
  p.geometry.W = pi * p.geometry.L; /* the whole circumference */
  SF_CHECK(t, sf_sphere_silo_create(&p, &s, &err) == SF_ERR_INPUT && s == NULL);
  p = small_cylinder(1);
  p.geometry.orifice.y0 = p.geometry.H - 1e-3; /* above the tube's top */
  SF_CHECK(t, sf_sphere_silo_create(&p, &s, &err) == SF_ERR_INPUT && s == NULL);
  p = small_cylinder(1);
  p.particles = 5000; /* far more than the lattice holds below H */
  SF_CHECK(t, sf_sphere_silo_create(&p, &s, &err) == SF_ERR_INPUT && s == NULL);
  printf("%s\n", err.message);
  p = small_cylinder(1);
  p.geometry.L = 1.2 * p.d; /* no lattice site inside */
  p.geometry.W = 1e-3;
  SF_CHECK(t, sf_sphere_silo_create(&p, &s, &err) == SF_ERR_INPUT && s == NULL);
  printf("%s\n", err.message);
}

int main(int argc, char **argv) {
  static const sf_test_entry tests[] = {SF_TEST_ENTRY(floor_ends_under_the_wall),
                                        SF_TEST_ENTRY(sphere_rests_on_the_wall),
                                        SF_TEST_ENTRY(window_edges_let_through_exactly),
                                        SF_TEST_ENTRY(frictionless_sphere_falls_freely_on_the_wall),
                                        SF_TEST_ENTRY(deposit_fills_the_cylinder),
                                        SF_TEST_ENTRY(discharge_counts_every_sphere),
                                        SF_TEST_ENTRY(bad_cylinder_is_refused)};
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
