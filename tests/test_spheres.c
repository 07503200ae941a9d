/* test_spheres.c — validation of the 3D contact dynamics of spheres (spheres.c,
 * sphere_contact.c, cell_list3d.c, gauss_seidel.c) and of the 3D walls (shapes3d.c) against
 * exact answers: a sphere dropped on the floor, a sphere on an incline (sliding and rolling),
 * the exact local solve on the friction cone, the mechanics of one contact (momenta), the
 * wall distances, cell list against brute force, determinism for any thread count, the cap
 * as a counted safety net, and a one-sphere-thick layer against the 2D disks. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sf_test.h"
#include "siloflow/discrete.h"
#include "siloflow/rng.h"
#include "siloflow/shapes3d.h"
#include "siloflow/spheres.h"

static const double pi = 3.14159265358979323846;

static sf_spheres_params box_params(int capacity) {
  sf_spheres_params p = sf_spheres_default_params();
  p.capacity = capacity;
  p.max_radius = 1.1e-3;
  for (int a = 0; a < 3; a++) {
    p.lo[a] = -0.1;
    p.hi[a] = 0.1;
  }
  p.tolerance = 1e-12;
  return p;
}

static sf_spheres *make_world(const sf_spheres_params *p) {
  sf_spheres *w = NULL;
  sf_error err;
  if (sf_spheres_create(p, &w, &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    exit(1);
  }
  return w;
}

static void step_or_die(sf_test *t, sf_spheres *w, sf_spheres_step_stats *st) {
  sf_error err;
  sf_status s = sf_spheres_step(w, st, &err);
  if (s != SF_OK) {
    fprintf(stderr, "step failed: %s\n", err.message);
    SF_CHECK(t, s == SF_OK);
    exit(1);
  }
}

/* The floor y = 0 as a plate 2 rho thick under its face, infinite in x and z. */
static sf_shape3 floor_plate(double rho) {
  const double o[3] = {0, 0, 0}, n[3] = {0, 1, 0}, e1[3] = {0, 0, 1};
  sf_shape3 s;
  if (sf_shape3_plate(o, n, e1, -INFINITY, INFINITY, -INFINITY, INFINITY, rho, &s, NULL) != SF_OK)
    exit(1);
  return s;
}

static double norm3(const double *a) {
  return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
}

/* A sphere dropped from rest onto the floor stops at the first contact step (e = 0): no
 * rebound; theta = 1: the end-of-step gap is exactly 0 (the velocity-level Signorini condition
 * with the gap term closes it, round-off 1e-12 m over 1000 steps); theta = 1/2: the impact
 * step moves the sphere by dt (v^n + v^{n+1})/2 with v^{n+1} = 0, so the overlap is bounded by
 * (v_impact + g dt) dt / 2, and reached; afterwards no creep. */
static void sphere_dropped_on_floor_stops(sf_test *t) {
  const double thetas[2] = {1.0, 0.5};
  for (int q = 0; q < 2; q++) {
    sf_spheres_params p = box_params(4);
    p.theta = thetas[q];
    sf_spheres *w = make_world(&p);
    sf_shape3 fl = floor_plate(1e-3);
    SF_CHECK(t, sf_spheres_add_wall(w, &fl, 0.5) == 0);
    const double r = 1e-3, h0 = 0.01, x0[3] = {0.001, r + h0, -0.002};
    SF_CHECK(t, sf_spheres_add(w, x0, r, NULL, NULL) == SF_OK);
    sf_spheres_bodies b = sf_spheres_get_bodies(w);
    const double v_impact = sqrt(2.0 * 9.81 * h0), dt = p.dt;
    double min_gap = 1.0, y_prev = b.x[1];
    int rising = 0, landed = -1;
    sf_spheres_step_stats st;
    for (int s = 0; s < 1000; s++) {
      step_or_die(t, w, &st);
      const double gap = b.x[1] - r;
      if (gap < min_gap) min_gap = gap;
      if (b.x[1] > y_prev + 1e-15) rising++;
      y_prev = b.x[1];
      if (landed < 0 && st.active > 0) landed = s;
    }
    SF_CHECK_INT(t, rising, 0);
    SF_CHECK(t, landed > 0);
    SF_CHECK_CLOSE(t, norm3(b.v), 0.0, 1e-12);
    SF_CHECK_CLOSE(t, norm3(b.w), 0.0, 1e-12);
    SF_CHECK_CLOSE(t, b.x[0], x0[0], 1e-15);
    SF_CHECK_CLOSE(t, b.x[2], x0[2], 1e-15);
    if (thetas[q] == 1.0) {
      SF_CHECK(t, min_gap > -1e-12);
    } else {
      SF_CHECK(t, min_gap > -(v_impact + 9.81 * dt) * dt / 2.0 - 1e-12);
      SF_CHECK(t, min_gap < 0.0);
    }
    SF_CHECK_CLOSE(t, b.x[1] - r, min_gap, 1e-12);
    SF_CHECK(t, st.solve.converged);
    SF_CHECK_INT(t, sf_spheres_capped_steps(w), 0);
    sf_spheres_destroy(&w);
  }
}

/* Incline by rotating gravity: g = 9.81 (sin a s - cos a y) over the floor, s = (cos psi, 0,
 * sin psi) a horizontal direction off the axes (psi = 35 degrees), so that the tangential
 * impulse is a true 2-vector of the local frame. A solid sphere (I = 2/5 m r^2) rolls when
 * |f| = (2/7) m g sin a <= mu m g cos a, i.e. tan a <= (7/2) mu, with acceleration
 * (5/7) g sin a and v = omega x (r y) (no slip); above it slides with g (sin a - mu cos a).
 * The accelerations are constant and the scheme applies the exact impulses of the one
 * contact every step (the local solve is exact), so v = a t holds to round-off and, with
 * theta = 1/2 (the trapezoidal rule), so does the distance a t^2 / 2: the time step adds
 * no error here; tolerance 1e-9 relative (round-off over 400 steps). */
static void sphere_on_incline_slides_or_rolls(sf_test *t) {
  const double mu = 0.3, g = 9.81, r = 1e-3, psi = 35.0 * pi / 180.0;
  const double s[3] = {cos(psi), 0.0, sin(psi)};
  const double angles[2] = {60.0, 14.0}; /* tan 60 = 1.73 > 1.05; tan 14 = 0.25 < 1.05 */
  for (int q = 0; q < 2; q++) {
    const double a = angles[q] * pi / 180.0;
    sf_spheres_params p = box_params(4);
    p.g[0] = g * sin(a) * s[0];
    p.g[1] = -g * cos(a);
    p.g[2] = g * sin(a) * s[2];
    sf_spheres *w = make_world(&p);
    sf_shape3 fl = floor_plate(0.0);
    sf_spheres_add_wall(w, &fl, mu);
    const double x0[3] = {-0.05, r, -0.05};
    sf_spheres_add(w, x0, r, NULL, NULL);
    sf_spheres_bodies b = sf_spheres_get_bodies(w);
    sf_spheres_step_stats st;
    const int steps = 400;
    for (int k = 0; k < steps; k++) step_or_die(t, w, &st);
    const double T = steps * p.dt;
    const double along = b.v[0] * s[0] + b.v[2] * s[2];
    const double across = -b.v[0] * s[2] + b.v[2] * s[0];
    const double dist = (b.x[0] - x0[0]) * s[0] + (b.x[2] - x0[2]) * s[2];
    /* contact point velocity v + omega x (-r y) = v + r (w_z, 0, -w_x) */
    const double slip[3] = {b.v[0] + r * b.w[2], b.v[1], b.v[2] - r * b.w[0]};
    const double expected = tan(a) > 3.5 * mu ? g * (sin(a) - mu * cos(a)) : 5.0 / 7.0 * g * sin(a);
    SF_CHECK_REL(t, along / T, expected, 1e-9);
    SF_CHECK_REL(t, dist, 0.5 * expected * T * T, 1e-9);
    SF_CHECK_CLOSE(t, across, 0.0, 1e-12);
    SF_CHECK_CLOSE(t, b.v[1], 0.0, 1e-12);
    SF_CHECK_CLOSE(t, b.x[1], r, 1e-12);
    if (tan(a) > 3.5 * mu)
      SF_CHECK(t, norm3(slip) > 0.1 * along); /* slipping */
    else
      SF_CHECK_CLOSE(t, norm3(slip), 0.0, 1e-9 * along); /* rolling */
    SF_CHECK(t, st.solve.converged);
    sf_spheres_destroy(&w);
  }
}

/* The local solve against the Signorini–Coulomb laws, exactly: random local velocities and
 * warm starts; with u' = u + W (r - r0) the end velocity: r_n >= 0, u'_n + b >= 0, r_n
 * (u'_n + b) = 0; |r_t| <= mu r_n; inside the cone u'_t = 0 (sticking), on its edge u'_t is
 * a positive multiple of -r_t (sliding against the impulse). Plus the cases by hand. */
static void local_solve_is_exact_on_the_cone(sf_test *t) {
  sf_real r[3];
  /* separating */
  const sf_real u1[3] = {0.1, 0.2, -0.3}, z[3] = {0, 0, 0};
  sf_contact3_local(u1, z, 0.0, 0.5, 2.0, 1.0, r);
  SF_CHECK(t, r[0] == 0.0 && r[1] == 0.0 && r[2] == 0.0);
  /* approaching at 1 m/s (W_nn = 1/2: r_n = 2), tangential trial (0.3, -0.4)/1, |.| = 0.5 < 1:
   * stick */
  const sf_real u2[3] = {-1.0, -0.3, 0.4};
  sf_contact3_local(u2, z, 0.0, 0.5, 2.0, 1.0, r);
  SF_CHECK_CLOSE(t, r[0], 2.0, 1e-15);
  SF_CHECK_CLOSE(t, r[1], 0.3, 1e-15);
  SF_CHECK_CLOSE(t, r[2], -0.4, 1e-15);
  /* tangential trial (3, -4), |.| = 5 > mu r_n = 1: slide at -(3, -4)/5 */
  const sf_real u3[3] = {-1.0, 3.0, -4.0};
  sf_contact3_local(u3, z, 0.0, 0.5, 2.0, 1.0, r);
  SF_CHECK_CLOSE(t, r[1], -0.6, 1e-15);
  SF_CHECK_CLOSE(t, r[2], 0.8, 1e-15);
  /* open gap: bias 2 m/s lets u_n = -1 through */
  sf_contact3_local(u3, z, 2.0, 0.5, 2.0, 1.0, r);
  SF_CHECK(t, r[0] == 0.0 && r[1] == 0.0 && r[2] == 0.0);

  sf_rng *rng = sf_rng_create(4);
  int sticking = 0, sliding = 0, open = 0;
  for (int k = 0; k < 10000; k++) {
    sf_real u[3], r0[3];
    for (int a = 0; a < 3; a++) u[a] = sf_rng_uniform_range(rng, -1.0, 1.0);
    r0[0] = sf_rng_uniform_range(rng, 0.0, 1.0);
    r0[1] = sf_rng_uniform_range(rng, -0.3, 0.3);
    r0[2] = sf_rng_uniform_range(rng, -0.3, 0.3);
    const sf_real b = sf_rng_uniform_range(rng, -0.2, 0.2), mu = sf_rng_uniform_range(rng, 0, 1);
    const sf_real wnn = sf_rng_uniform_range(rng, 0.5, 2.0);
    const sf_real wtt = wnn * sf_rng_uniform_range(rng, 1.0, 4.0);
    sf_contact3_local(u, r0, b, mu, 1.0 / wnn, 1.0 / wtt, r);
    const sf_real un = u[0] + wnn * (r[0] - r0[0]);
    const sf_real ut[2] = {u[1] + wtt * (r[1] - r0[1]), u[2] + wtt * (r[2] - r0[2])};
    const double tol = 1e-14;
    SF_CHECK(t, r[0] >= 0.0 && un + b >= -tol && fabs(r[0] * (un + b)) <= tol);
    const double rt = hypot(r[1], r[2]), vt = hypot(ut[0], ut[1]);
    SF_CHECK(t, rt <= mu * r[0] * (1.0 + 1e-15) + 1e-300);
    if (r[0] == 0.0) {
      open++;
    } else if (rt < mu * r[0] * (1.0 - 1e-12)) {
      sticking++;
      SF_CHECK(t, vt <= tol);
    } else {
      sliding++;
      /* u'_t = -lambda r_t with lambda >= 0 */
      const double cross = ut[0] * r[2] - ut[1] * r[1], dot = ut[0] * r[1] + ut[1] * r[2];
      SF_CHECK(t, fabs(cross) <= tol && dot <= tol);
    }
  }
  SF_CHECK(t, sticking > 500 && sliding > 500 && open > 500);
  /* the frame: orthonormal and right-handed (n x t1 = t2), also at n = -z */
  for (int k = 0; k < 1000; k++) {
    sf_real n[3], t1[3], t2[3];
    for (int a = 0; a < 3; a++) n[a] = sf_rng_gaussian(rng, 1.0);
    if (k == 0) n[0] = n[1] = 0.0, n[2] = -1.0;
    const double len = norm3(n);
    for (int a = 0; a < 3; a++) n[a] /= len;
    sf_contact3_tangents(n, t1, t2);
    const double c[3] = {n[1] * t1[2] - n[2] * t1[1], n[2] * t1[0] - n[0] * t1[2],
                         n[0] * t1[1] - n[1] * t1[0]};
    SF_CHECK_CLOSE(t, norm3(t1), 1.0, 1e-14);
    SF_CHECK_CLOSE(t, n[0] * t1[0] + n[1] * t1[1] + n[2] * t1[2], 0.0, 1e-14);
    for (int a = 0; a < 3; a++) SF_CHECK_CLOSE(t, c[a], t2[a], 1e-14);
  }
  sf_rng_destroy(&rng);
}

/* Linear momentum P and angular momentum L about the origin of two spheres. */
static void momenta(const double *x[2], const double m[2], const double I[2], const sf_real *v,
                    const sf_real *w, double P[3], double L[3]) {
  for (int a = 0; a < 3; a++) {
    const int b1 = (a + 1) % 3, b2 = (a + 2) % 3;
    P[a] = m[0] * v[a] + m[1] * v[3 + a];
    L[a] = 0.0;
    for (int q = 0; q < 2; q++)
      L[a] += m[q] * (x[q][b1] * v[3 * q + b2] - x[q][b2] * v[3 * q + b1]) + I[q] * w[3 * q + a];
  }
}

/* One contact between two touching spheres of different sizes, spinning and sliding, solved
 * by sf_contact3_solve: linear momentum and angular momentum about the origin are conserved
 * (the impulses are equal and opposite and act at the one contact point), and the end
 * relative velocity computed here from the bodies' velocities, u = (v_i - v_j) - (r_i w_i +
 * r_j w_j) x n, satisfies the laws (which checks the Delassus block diag(W_nn, W_tt, W_tt)
 * the solver assumes). Round-off tolerances. */
static void one_contact_conserves_momenta(sf_test *t) {
  const double rho = 2500.0, ri = 1e-3, rj = 0.7e-3;
  const double n[3] = {2.0 / 7.0, 3.0 / 7.0, 6.0 / 7.0}; /* a unit vector off the axes */
  const double xj[3] = {0.01, 0.02, -0.01};
  double xi[3];
  for (int a = 0; a < 3; a++) xi[a] = xj[a] + (ri + rj) * n[a];
  const double mi = rho * 4.0 / 3.0 * pi * ri * ri * ri, mj = rho * 4.0 / 3.0 * pi * rj * rj * rj;
  const double Ii = 0.4 * mi * ri * ri, Ij = 0.4 * mj * rj * rj;
  for (int c = 0; c < 2; c++) {
    const double mu = c == 0 ? 0.05 : 5.0; /* sliding, then sticking */
    sf_real v[6] = {-0.3, 0.1, -0.2, 0.2, -0.1, 0.4}, w[6] = {30, -20, 10, -5, 40, 25};
    const sf_real inv_m[2] = {1 / mi, 1 / mj}, inv_I[2] = {1 / Ii, 1 / Ij}, r[2] = {ri, rj};
    double P0[3], L0[3];
    const double *x[2] = {xi, xj};
    const double m[2] = {mi, mj}, I[2] = {Ii, Ij};
    momenta(x, m, I, v, w, P0, L0);
    sf_real frame[9] = {n[0], n[1], n[2]};
    sf_contact3_tangents(frame, frame + 3, frame + 6);
    const int phase_start[2] = {0, 1}, group_start[2] = {0, 1}, bi = 0, bj = 1;
    const sf_real bias = 0.0, mus = mu;
    sf_real imp[3] = {0, 0, 0}, work[SF_CONTACT3_CONTACT_WORK],
            body_work[2 * SF_CONTACT3_BODY_WORK];
    double partial[1];
    sf_contact3_problem cp = {.nbodies = 2,
                              .v = v,
                              .w = w,
                              .inv_m = inv_m,
                              .inv_I = inv_I,
                              .r = r,
                              .ncontacts = 1,
                              .nphases = 1,
                              .ngroups = 1,
                              .phase_start = phase_start,
                              .group_start = group_start,
                              .body_i = &bi,
                              .body_j = &bj,
                              .frame = frame,
                              .bias = &bias,
                              .mu = &mus,
                              .imp = imp,
                              .work = work,
                              .body_work = body_work,
                              .partial = partial,
                              .velocity_scale = 0.0};
    sf_contact3_options opt = sf_contact3_default_options();
    opt.tolerance = 1e-14;
    sf_contact3_stats st;
    sf_contact3_solve(&cp, &opt, &st);
    SF_CHECK(t, st.converged && st.iterations <= 2);
    SF_CHECK(t, imp[0] > 0.0);
    double P1[3], L1[3];
    momenta(x, m, I, v, w, P1, L1);
    for (int a = 0; a < 3; a++) {
      SF_CHECK_CLOSE(t, P1[a], P0[a], 1e-15 * mi);
      SF_CHECK_CLOSE(t, L1[a], L0[a], 1e-15 * mi * 0.03);
    }
    double s[3], dv[3], u[3];
    for (int a = 0; a < 3; a++) {
      s[a] = ri * w[a] + rj * w[3 + a];
      dv[a] = v[a] - v[3 + a];
    }
    u[0] = dv[0] - (s[1] * n[2] - s[2] * n[1]);
    u[1] = dv[1] - (s[2] * n[0] - s[0] * n[2]);
    u[2] = dv[2] - (s[0] * n[1] - s[1] * n[0]);
    const double un = u[0] * n[0] + u[1] * n[1] + u[2] * n[2];
    double ut[3];
    for (int a = 0; a < 3; a++) ut[a] = u[a] - un * n[a];
    const double rt = hypot(imp[1], imp[2]);
    SF_CHECK_CLOSE(t, un, 0.0, 1e-14); /* closed: r_n > 0 */
    if (c == 0) {
      SF_CHECK_REL(t, rt, mu * imp[0], 1e-14);
      SF_CHECK(t, norm3(ut) > 1e-3);
      /* u_t against the impulse: u_t . (r_t1 t1 + r_t2 t2) = -|u_t| |r_t| */
      double d = 0.0;
      for (int a = 0; a < 3; a++) d += ut[a] * (imp[1] * frame[3 + a] + imp[2] * frame[6 + a]);
      SF_CHECK_REL(t, d, -norm3(ut) * rt, 1e-12);
    } else {
      SF_CHECK(t, rt < mu * imp[0]);
      SF_CHECK_CLOSE(t, norm3(ut), 0.0, 1e-14);
    }
  }
}

/* Wall distances at points whose answers are known in closed form. */
static void wall_distances_are_exact(sf_test *t) {
  const double tol = 1e-15;
  double nrm[3];
  /* thin silo: L = 20 mm, W = 3.5 mm, H = 50 mm, orifice y0 = 3 mm, D = 8 mm, rho = 0.6 mm */
  sf_geometry g = {.shape = SF_SILO_RECT,
                   .dimension = SF_DIM_3D,
                   .L = 0.02,
                   .W = 3.5e-3,
                   .H = 0.05,
                   .g = 9.81,
                   .orifice = {SF_WALL_RIGHT, 3e-3, 8e-3}};
  const double rho = 0.6e-3, L = g.L, W = g.W, y0 = 3e-3, D = 8e-3;
  sf_shape3 walls[5];
  SF_CHECK(t, sf_shape3_thin_silo(&g, rho, walls, 5, NULL) == SF_OK);
  /* floor, left, front, back: distance of an inside point is its distance to the face */
  const double p[3] = {7e-3, 2e-3, 1e-3};
  SF_CHECK_CLOSE(t, sf_shape3_distance(&walls[0], p, nrm), 2e-3, tol);
  SF_CHECK_CLOSE(t, nrm[1], 1.0, tol);
  SF_CHECK_CLOSE(t, sf_shape3_distance(&walls[1], p, nrm), 7e-3, tol);
  SF_CHECK_CLOSE(t, nrm[0], 1.0, tol);
  SF_CHECK_CLOSE(t, sf_shape3_distance(&walls[3], p, nrm), 1e-3, tol);
  SF_CHECK_CLOSE(t, nrm[2], 1.0, tol);
  SF_CHECK_CLOSE(t, sf_shape3_distance(&walls[4], p, nrm), W - 1e-3, tol);
  SF_CHECK_CLOSE(t, nrm[2], -1.0, tol);
  /* the right wall below and above the window: a plane at x = L */
  const double below[3] = {L - 1e-3, 1e-3, 2e-3}, above[3] = {L - 0.5e-3, 20e-3, 2e-3};
  SF_CHECK_CLOSE(t, sf_shape3_distance(&walls[2], below, nrm), 1e-3, tol);
  SF_CHECK_CLOSE(t, nrm[0], -1.0, tol);
  SF_CHECK_CLOSE(t, sf_shape3_distance(&walls[2], above, nrm), 0.5e-3, tol);
  /* in the window's middle at the face x = L: the nearest edges are those along y (axes at
   * x = L + rho, z = -rho and W + rho, inside the front and back walls), at
   * sqrt(rho^2 + (W/2 + rho)^2) - rho, nearer than those along z (y = y0 - rho, y0 + D + rho) */
  const double mid[3] = {L, y0 + 0.5 * D, 0.5 * W};
  SF_CHECK_CLOSE(t, sf_shape3_distance(&walls[2], mid, nrm),
                 sqrt(rho * rho + (0.5 * W + rho) * (0.5 * W + rho)) - rho, tol);
  SF_CHECK_CLOSE(t, nrm[1], 0.0, tol);
  const double mid_low[3] = {L, y0 + 0.1e-3, 0.5 * W}; /* near the lower edge: that one */
  SF_CHECK_CLOSE(t, sf_shape3_distance(&walls[2], mid_low, nrm),
                 sqrt(rho * rho + (0.1e-3 + rho) * (0.1e-3 + rho)) - rho, tol);
  /* the aperture is exactly D at x = L + rho: a sphere of radius r there at y0 + r touches the
   * lower edge (normal +y), at y0 + D - r the upper one (normal -y) */
  const double r = 0.5e-3, low[3] = {L + rho, y0 + r, 1e-3}, high[3] = {L + rho, y0 + D - r, 1e-3};
  SF_CHECK_CLOSE(t, sf_shape3_distance(&walls[2], low, nrm), r, tol);
  SF_CHECK_CLOSE(t, nrm[1], 1.0, tol);
  SF_CHECK_CLOSE(t, sf_shape3_distance(&walls[2], high, nrm), r, tol);
  SF_CHECK_CLOSE(t, nrm[1], -1.0, tol);
  /* a window cut in a plate's middle: near its corner, inside it, the nearest edge axis is
   * the nearer side (axes at u = 0.3, v = 0.4, z = -0.1) */
  const double o[3] = {0, 0, 0}, n[3] = {0, 0, 1}, e1[3] = {1, 0, 0};
  sf_shape3 plate;
  SF_CHECK(t, sf_shape3_plate(o, n, e1, -1, 1, -1, 1, 0.1, &plate, NULL) == SF_OK);
  SF_CHECK(t, sf_shape3_cut_window(&plate, -0.2, 0.2, -0.3, 0.3, NULL) == SF_OK);
  SF_CHECK(t, sf_shape3_cut_window(&plate, -0.95, 0.2, -0.3, 0.3, NULL) == SF_ERR_INPUT);
  const double corner[3] = {0.27, 0.36, 0.05};
  SF_CHECK_CLOSE(t, sf_shape3_distance(&plate, corner, nrm), hypot(0.03, 0.15) - 0.1, 1e-14);
  SF_CHECK_CLOSE(t, nrm[0], -0.03 / hypot(0.03, 0.15), 1e-14);
  /* beyond the plate's edge u = 1: rounded, centred on the axis at (1, *, -0.1) */
  const double beyond[3] = {1.3, 0.0, 0.3};
  SF_CHECK_CLOSE(t, sf_shape3_distance(&plate, beyond, nrm), 0.5 - 0.1, tol);
  SF_CHECK_CLOSE(t, nrm[0], 0.6, tol);
  SF_CHECK_CLOSE(t, nrm[2], 0.8, tol);

  /* cylinder of inner radius R = 20 mm, window of arc W = 10.1 mm at phi_c = 0, heights
   * [5, 15] mm, rho = 0.7 mm */
  const double R = 0.02, arc = 10.1e-3, rc = 0.7e-3, beta = arc / (2.0 * R), Rs = R + rc;
  sf_shape3 cyl;
  SF_CHECK(
      t, sf_shape3_cylinder(0.0, 0.0, R, 0.0, 0.1, rc, 0.0, arc, 5e-3, 15e-3, &cyl, NULL) == SF_OK);
  const double axis[3] = {0.0, 0.05, 0.0}, back[3] = {-0.015, 0.01, 0.0};
  SF_CHECK_CLOSE(t, sf_shape3_distance(&cyl, axis, nrm), R, tol);
  SF_CHECK_CLOSE(t, sf_shape3_distance(&cyl, back, nrm), R - 0.015, tol);
  SF_CHECK_CLOSE(t, nrm[0], 1.0, tol); /* pushes towards the axis */
  /* in the window's middle on the inner face: the vertical edges at angles +-beta, radius Rs,
   * or the horizontal ones (tori) at heights 5 - rho and 15 + rho; the nearest of them */
  const double face[3] = {R, 10e-3, 0.0};
  const double dv = hypot(R - Rs * cos(beta), Rs * sin(beta)) - rc;
  const double dh = hypot(rc, 5e-3 + rc) - rc;
  SF_CHECK_CLOSE(t, sf_shape3_distance(&cyl, face, nrm), fmin(dv, dh), tol);
  /* a sphere of radius r touching the inner face at the window's side edge: at radius R - r,
   * angle beta, mid-height: distance r (the edge's innermost point is on the inner face) */
  const double side[3] = {(R - r) * cos(beta), 10e-3, (R - r) * sin(beta)};
  SF_CHECK_CLOSE(t, sf_shape3_distance(&cyl, side, nrm), r, 1e-14);
  /* the cylindrical silo of a geometry: tube about (L/2, L/2), window towards +x, floor */
  sf_geometry gc = {.shape = SF_SILO_CYL,
                    .dimension = SF_DIM_3D,
                    .L = 0.04,
                    .W = 10.1e-3,
                    .H = 0.1,
                    .g = 9.81,
                    .orifice = {SF_WALL_RIGHT, 5e-3, 10e-3}};
  sf_shape3 cw[2];
  SF_CHECK(t, sf_shape3_cylinder_silo(&gc, rc, cw, 2, NULL) == SF_OK);
  const double inside[3] = {0.02, 3e-3, 0.025}, in_window[3] = {0.04 + rc, 5e-3 + r, 0.02};
  SF_CHECK_CLOSE(t, sf_shape3_distance(&cw[0], inside, nrm), 0.015, tol);
  SF_CHECK_CLOSE(t, sf_shape3_distance(&cw[1], inside, nrm), 3e-3, tol);
  SF_CHECK_CLOSE(t, sf_shape3_distance(&cw[0], in_window, nrm), r, tol); /* the lower edge */
  SF_CHECK_CLOSE(t, nrm[1], 1.0, tol);
  /* outside the window's heights at phi_c: the plain cylinder */
  const double under[3] = {R - 1e-3, 2e-3, 0.0};
  SF_CHECK_CLOSE(t, sf_shape3_distance(&cyl, under, nrm), 1e-3, tol);
}

/* The windows are open, the walls around them are not (no gravity, one sphere at a time,
 * thrown at 0.5 m/s at a wall, theta = 1 so that it stops with zero gap): thin silo (right
 * wall with the orifice y0 = 3 mm, D = 8 mm, rho = 0.6 mm): thrown at mid-window height it
 * passes beyond the wall's outer face x = L + 2 rho; thrown below the window (its top at
 * y0 - 0.5 mm) it stops touching the face, x = L - r; thrown at y0 + r + 0.1 mm it passes the
 * rounded lower edge (the aperture is D at x = L + rho); thrown at y0 + r - 0.1 mm it touches
 * the edge, loses the normal part of its speed (e = 0) and slides over it, upwards. Cylinder (R =
 * 20 mm, window of arc 10.1 mm and heights [5, 15] mm at phi_c = 0): thrown outwards along phi_c it
 * leaves; along phi_c + pi it stops at radius R - r. */
static sf_spheres *thrower(void) {
  sf_spheres_params p = box_params(2);
  p.g[1] = 0.0;
  p.theta = 1.0;
  return make_world(&p);
}

static void throw_sphere(sf_test *t, sf_spheres *w, const double x0[3], const double v0[3],
                         int steps) {
  const double r = 0.5e-3;
  SF_CHECK(t, sf_spheres_add(w, x0, r, NULL, NULL) == SF_OK);
  sf_spheres_bodies b = sf_spheres_get_bodies(w);
  for (int a = 0; a < 3; a++) b.v[a] = v0[a];
  sf_spheres_step_stats st;
  for (int s = 0; s < steps; s++) step_or_die(t, w, &st);
}

static void windows_let_spheres_through(sf_test *t) {
  sf_geometry g = {.shape = SF_SILO_RECT,
                   .dimension = SF_DIM_3D,
                   .L = 0.02,
                   .W = 3.5e-3,
                   .H = 0.05,
                   .g = 9.81,
                   .orifice = {SF_WALL_RIGHT, 3e-3, 8e-3}};
  const double rho = 0.6e-3, r = 0.5e-3, L = g.L, y0 = 3e-3, D = 8e-3, zc = 1.75e-3;
  sf_shape3 walls[5];
  SF_CHECK(t, sf_shape3_thin_silo(&g, rho, walls, 5, NULL) == SF_OK);
  const double heights[4] = {y0 + 0.5 * D, y0 - 0.5e-3 - r, y0 + r + 0.1e-3, y0 + r - 0.1e-3};
  const double out[3] = {0.5, 0.0, 0.0};
  for (int q = 0; q < 4; q++) {
    sf_spheres *w = thrower();
    for (int k = 0; k < 5; k++) sf_spheres_add_wall(w, &walls[k], 0.0);
    const double x0[3] = {L - 5e-3, heights[q], zc};
    throw_sphere(t, w, x0, out, 40); /* 20 ms: 10 mm */
    sf_spheres_bodies b = sf_spheres_get_bodies(w);
    if (q == 0 || q == 2) {
      SF_CHECK(t, b.x[0] > L + 2.0 * rho + r);
      SF_CHECK_CLOSE(t, b.v[0], 0.5, 1e-12);
      SF_CHECK_CLOSE(t, b.x[1], heights[q], 1e-12);
    } else if (q == 1) {
      SF_CHECK_CLOSE(t, b.x[0], L - r, 1e-12);
      SF_CHECK_CLOSE(t, b.v[0], 0.0, 1e-12);
    } else {
      SF_CHECK(t, b.x[1] > heights[q] + 1e-5); /* turned up by the rounded edge, */
      SF_CHECK(t, b.v[0] < 0.5 - 1e-3);        /* losing the normal part of its speed */
    }
    sf_spheres_destroy(&w);
  }
  const double R = 0.02;
  sf_shape3 cyl;
  SF_CHECK(t, sf_shape3_cylinder(0.0, 0.0, R, 0.0, 0.1, 0.7e-3, 0.0, 10.1e-3, 5e-3, 15e-3, &cyl,
                                 NULL) == SF_OK);
  for (int q = 0; q < 2; q++) {
    sf_spheres *w = thrower();
    sf_spheres_add_wall(w, &cyl, 0.0);
    const double sgn = q == 0 ? 1.0 : -1.0;
    const double x0[3] = {sgn * (R - 5e-3), 10e-3, 0.0}, v0[3] = {0.5 * sgn, 0.0, 0.0};
    throw_sphere(t, w, x0, v0, 40);
    sf_spheres_bodies b = sf_spheres_get_bodies(w);
    if (q == 0)
      SF_CHECK(t, b.x[0] > R + 1.4e-3 + r);
    else
      SF_CHECK_CLOSE(t, b.x[0], -(R - r), 1e-12);
    sf_spheres_destroy(&w);
  }
}

/* Random configurations (overlaps allowed): the 3D cell list finds exactly the pairs of the
 * O(N^2) loop, for several alert distances, with spheres on the domain's corners, at 1 and
 * 3 threads. */
static void cell_list_equals_brute_force(sf_test *t) {
  sf_rng *rng = sf_rng_create(2024);
  const int n = 2000, maxp = 40 * n;
  int *a = malloc(2 * (size_t)maxp * sizeof(int)), *b = malloc(2 * (size_t)maxp * sizeof(int));
  for (int trial = 0; trial < 4; trial++) {
    sf_spheres_params p = box_params(n);
    p.threads = 1 + 2 * (trial & 1);
    p.alert = 1e-4;
    for (int q = 0; q < 3; q++) {
      p.lo[q] = 0.0;
      p.hi[q] = 0.04 + 0.005 * ((trial + q) % 3);
    }
    sf_spheres *w = make_world(&p);
    for (int k = 0; k < n; k++) {
      double x[3];
      for (int q = 0; q < 3; q++) x[q] = sf_rng_uniform_range(rng, p.lo[q], p.hi[q]);
      if (k < 8)
        for (int q = 0; q < 3; q++) x[q] = (k >> q) & 1 ? p.hi[q] : p.lo[q];
      sf_spheres_add(w, x, sf_rng_uniform_range(rng, 0.9e-3, 1.1e-3), NULL, NULL);
    }
    const double alerts[3] = {1e-4, 5e-4, 2e-3};
    for (int q = 0; q < 3; q++) {
      const int na = sf_spheres_detect_pairs(w, SF_DETECT_CELLS, alerts[q], a, maxp);
      const int nb = sf_spheres_detect_pairs(w, SF_DETECT_BRUTE, alerts[q], b, maxp);
      SF_CHECK(t, na > 500);
      SF_CHECK_INT(t, na, nb);
      if (na == nb) SF_CHECK(t, memcmp(a, b, 2 * (size_t)na * sizeof(int)) == 0);
    }
    sf_spheres_destroy(&w);
  }
  free(a);
  free(b);
  sf_rng_destroy(&rng);
}

/* A box of n spheres rained from a loose lattice into a thin box (x [0, L], z [0, W]). */
static sf_spheres *make_box(int n, int threads, uint64_t seed, int max_iterations) {
  const double d = 2e-3, L = 20 * d, W = 4 * d;
  sf_spheres_params p = sf_spheres_default_params();
  p.capacity = n;
  p.max_radius = 0.55 * d;
  p.lo[0] = p.lo[1] = p.lo[2] = -0.01;
  p.hi[0] = L + 0.01;
  p.hi[1] = 0.3;
  p.hi[2] = W + 0.01;
  p.threads = threads;
  p.parallel_min_contacts = 0; /* the parallel sweeps even on a small scene */
  p.max_iterations = max_iterations;
  sf_spheres *w = make_world(&p);
  sf_geometry g = {.shape = SF_SILO_RECT,
                   .dimension = SF_DIM_3D,
                   .L = L,
                   .W = W,
                   .H = 0.25,
                   .g = 9.81,
                   .orifice = {SF_WALL_RIGHT, 0.0, 0.0}};
  sf_shape3 walls[5];
  if (sf_shape3_thin_silo(&g, 0.5 * d, walls, 5, NULL) != SF_OK) exit(1);
  for (int k = 0; k < 5; k++) sf_spheres_add_wall(w, &walls[k], 0.3);
  sf_rng *rng = sf_rng_create(seed);
  const int nx = (int)(L / (1.2 * d)), nz = (int)(W / (1.2 * d));
  for (int k = 0; k < n; k++) {
    const int layer = k / (nx * nz), c = k % (nx * nz);
    const double x[3] = {(c % nx + 0.5) * L / nx + sf_rng_uniform_range(rng, -0.05, 0.05) * d,
                         (layer + 0.6) * 1.2 * d,
                         (c / nx + 0.5) * W / nz + sf_rng_uniform_range(rng, -0.05, 0.05) * d};
    sf_spheres_add(w, x, sf_spheres_draw_radius(rng, d, 0.2), NULL, NULL);
  }
  sf_rng_destroy(&rng);
  return w;
}

/* Same seed, same bits for 1, 2 and 3 threads (detection buffers joined in thread order,
 * phases of groups that share no sphere, residual as a maximum); another seed differs. */
static void same_result_for_any_thread_count(sf_test *t) {
  uint64_t h[4];
  const int threads[4] = {1, 2, 3, 1};
  const uint64_t seeds[4] = {7, 7, 7, 8};
  int contacts = 0;
  for (int q = 0; q < 4; q++) {
    sf_spheres *w = make_box(600, threads[q], seeds[q], 200);
    sf_spheres_step_stats st;
    for (int s = 0; s < 120; s++) step_or_die(t, w, &st);
    contacts = st.contacts;
    SF_CHECK(t, st.phases == 2 && st.groups >= 4);
    h[q] = sf_spheres_state_hash(w);
    sf_spheres_destroy(&w);
  }
  SF_CHECK(t, contacts > 600);
  SF_CHECK(t, h[0] == h[1]);
  SF_CHECK(t, h[0] == h[2]);
  SF_CHECK(t, h[0] != h[3]);
}

/* Restarting from the state arrays (what a checkpoint stores) continues bit for bit. */
static void restart_from_state_is_bit_identical(sf_test *t) {
  sf_spheres *a = make_box(300, 1, 3, 200), *b = make_box(300, 1, 3, 200);
  sf_spheres_step_stats st;
  for (int s = 0; s < 160; s++) step_or_die(t, a, &st);
  for (int s = 0; s < 100; s++) step_or_die(t, b, &st);
  sf_spheres *c = make_box(300, 1, 99, 200); /* another initial state, overwritten */
  sf_spheres_state_view vb = sf_spheres_state(b), vc = sf_spheres_state(c);
  SF_CHECK(t, vb.ncontacts > 300);
  const size_t vec = 3 * (size_t)vb.n * sizeof(sf_real), nc = (size_t)vb.ncontacts;
  memcpy(vc.x, vb.x, vec);
  memcpy(vc.v, vb.v, vec);
  memcpy(vc.w, vb.w, vec);
  memcpy(vc.r, vb.r, (size_t)vb.n * sizeof(sf_real));
  memcpy(vc.body_i, vb.body_i, nc * sizeof(int));
  memcpy(vc.body_j, vb.body_j, nc * sizeof(int));
  memcpy(vc.rn, vb.rn, nc * sizeof(sf_real));
  memcpy(vc.rt, vb.rt, 3 * nc * sizeof(sf_real));
  SF_CHECK(t, sf_spheres_restore(c, vb.n, vb.ncontacts, vb.t, vb.step, vb.capped, NULL) == SF_OK);
  for (int s = 0; s < 60; s++) step_or_die(t, c, &st);
  SF_CHECK(t, sf_spheres_state_hash(a) == sf_spheres_state_hash(c));
  SF_CHECK_INT(t, sf_spheres_step_count(c), 160);
  SF_CHECK_INT(t, sf_spheres_capped_steps(c), sf_spheres_capped_steps(a));
  /* a contact naming a wall that does not exist is refused */
  vc.body_j[0] = -99;
  sf_error err;
  SF_CHECK(t, sf_spheres_restore(c, vb.n, 1, vb.t, vb.step, 0, &err) == SF_ERR_INPUT);
  sf_spheres_destroy(&a);
  sf_spheres_destroy(&b);
  sf_spheres_destroy(&c);
}

/* The cap is a safety net that is counted: with 2 sweeps per step a collapsing box stops
 * its solves at the cap, each such step is counted and reports its residual above the
 * tolerance; with a generous cap none is. */
static void capped_solves_are_counted(sf_test *t) {
  sf_spheres *w = make_box(300, 1, 3, 2);
  sf_spheres_step_stats st;
  int capped = 0;
  for (int s = 0; s < 150; s++) {
    step_or_die(t, w, &st);
    if (!st.solve.converged) {
      capped++;
      SF_CHECK_INT(t, st.solve.iterations, 2);
      SF_CHECK(t, st.solve.residual > sf_spheres_get_params(w)->tolerance);
    }
  }
  SF_CHECK(t, capped > 10);
  SF_CHECK_INT(t, sf_spheres_capped_steps(w), capped);
  sf_spheres_destroy(&w);
}

/* A static column's wall load (Janssen): spheres (d = 2 mm, dispersion 0.2) deposited into a
 * thin box L = 6 d by W = 3 d (floor friction 0.5) to a column about 20 d high. The vertical
 * impulses the walls and the floor give over the last 100 steps, per step, against the weight
 * N m g dt of the column. Frictionless side walls carry no weight: the floor carries it all
 * (within the residual change of the column's momentum: 1 %). With mu_w = 0.5 the walls carry
 * a large part, as in Janssen's model: floor load / weight = (Lambda/h)(1 - exp(-h/Lambda)),
 * Lambda = A / (K mu_w P), A/P = L W / (2 (L + W)) = d. Measured: 0.456 of the weight on the
 * floor at h = 25.8 d, i.e. h/Lambda = 1.75 and K mu_w = 0.068 (K = 0.14 if the wall friction
 * were fully mobilised; the usual K = 0.3 - 1 would give 0.32 - 0.10: after the deposition the
 * wall friction is only partly mobilised). Checked: floor + walls = weight within 1 % in both
 * cases, the floor's share below 0.6 with wall friction (the walls carry more than 40 %). */
static void static_column_wall_load(sf_test *t) {
  const double d = 2e-3, L = 6 * d, W = 3 * d;
  const int n = 420;
  double ratio[2] = {0, 0};
  for (int q = 0; q < 2; q++) {
    const double mu_w = q == 0 ? 0.0 : 0.5;
    sf_spheres_params p = sf_spheres_default_params();
    p.capacity = n;
    p.max_radius = 0.55 * d;
    p.lo[0] = p.lo[1] = p.lo[2] = -0.01;
    p.hi[0] = L + 0.01;
    p.hi[1] = 0.15;
    p.hi[2] = W + 0.01;
    p.max_iterations = 300;
    sf_spheres *w = make_world(&p);
    sf_geometry g = {.shape = SF_SILO_RECT,
                     .dimension = SF_DIM_3D,
                     .L = L,
                     .W = W,
                     .H = 0.14,
                     .g = 9.81,
                     .orifice = {SF_WALL_RIGHT, 0.0, 0.0}};
    sf_shape3 walls[5];
    SF_CHECK(t, sf_shape3_thin_silo(&g, 0.5 * d, walls, 5, NULL) == SF_OK);
    for (int k = 0; k < 5; k++) sf_spheres_add_wall(w, &walls[k], k == 0 ? 0.5 : mu_w);
    sf_rng *rng = sf_rng_create(21);
    const int nx = 5, nz = 2;
    for (int k = 0; k < n; k++) {
      const int layer = k / (nx * nz), c = k % (nx * nz);
      const double x[3] = {(c % nx + 0.5) * L / nx + sf_rng_uniform_range(rng, -0.05, 0.05) * d,
                           (layer + 0.6) * 1.2 * d,
                           (c / nx + 0.5) * W / nz + sf_rng_uniform_range(rng, -0.05, 0.05) * d};
      sf_spheres_add(w, x, sf_spheres_draw_radius(rng, d, 0.2), NULL, NULL);
    }
    sf_rng_destroy(&rng);
    sf_spheres_bodies b = sf_spheres_get_bodies(w);
    double weight = 0.0;
    for (int k = 0; k < n; k++) weight += b.m[k] * 9.81 * p.dt;
    sf_spheres_step_stats st;
    double floor_load = 0.0, wall_load = 0.0, top = 0.0;
    const int settle = 1400, measure = 100;
    for (int s = 0; s < settle + measure; s++) {
      step_or_die(t, w, &st);
      if (s < settle) continue;
      sf_spheres_contacts c = sf_spheres_get_contacts(w);
      for (int k = 0; k < c.n; k++) {
        if (c.body_j[k] >= 0) continue;
        const sf_real *F = c.frame + 9 * k, *r = c.imp + 3 * k;
        const double py = r[0] * F[1] + r[1] * F[4] + r[2] * F[7];
        if (c.body_j[k] == -1)
          floor_load += py;
        else
          wall_load += py;
      }
    }
    for (int k = 0; k < n; k++) top = fmax(top, b.x[3 * k + 1]);
    floor_load /= measure * weight;
    wall_load /= measure * weight;
    ratio[q] = floor_load;
    printf(
        "mu_w = %.1f: column %.1f d, floor %.4f and walls %.4f of the weight, KE %.3g J, %d "
        "sweeps, residual %.2g\n",
        mu_w, top / d, floor_load, wall_load, sf_spheres_kinetic_energy(w), st.solve.iterations,
        st.solve.residual);
    SF_CHECK_CLOSE(t, floor_load + wall_load, 1.0, 0.01);
    sf_spheres_destroy(&w);
  }
  SF_CHECK_CLOSE(t, ratio[0], 1.0, 0.01);
  SF_CHECK(t, ratio[1] > 0.05 && ratio[1] < 0.6);
}

/* The repose angle of a pile between walls, in degrees: n spheres (d = 2 mm) stand as a
 * column behind a gate in a box of thickness W (front and back walls of friction mu_w, floor
 * 0.5, rough: a row of rods), the gate opens and the column collapses into a pile against the
 * left wall; the angle is
 * the slope of a line fitted to the top of the pile (tops of the spheres per bin of 2 d) between
 * 15 % and 85 % of its height. */
static double pile_angle(sf_test *t, double W, double mu_w) {
  const double d = 2e-3;
  const int n = 400, nx = 8, nz = (int)(W / (1.15 * d)) > 0 ? (int)(W / (1.15 * d)) : 1;
  sf_spheres_params p = sf_spheres_default_params();
  p.capacity = n;
  p.max_radius = 0.55 * d;
  p.lo[0] = p.lo[1] = p.lo[2] = -0.01;
  p.hi[0] = 0.25;
  p.hi[1] = 0.25;
  p.hi[2] = W + 0.01;
  p.tolerance = 1e-3;
  p.max_iterations = 200;
  p.wall_capacity = 140;
  sf_spheres *w = make_world(&p);
  const double O[3] = {0, 0, 0}, X[3] = {1, 0, 0}, Y[3] = {0, 1, 0}, Z[3] = {0, 0, 1},
               mZ[3] = {0, 0, -1}, OW[3] = {0, 0, W}, gx = nx * 1.15 * d, OG[3] = {gx, 0, 0};
  sf_shape3 s[5];
  const double rho = 0.5 * d;
  SF_CHECK(t, sf_shape3_plate(O, Y, Z, -1, 1, -1, 1, rho, &s[0], NULL) == SF_OK);   /* floor */
  SF_CHECK(t, sf_shape3_plate(O, X, Y, -1, 1, -1, 1, rho, &s[1], NULL) == SF_OK);   /* left */
  SF_CHECK(t, sf_shape3_plate(O, Z, X, -1, 1, -1, 1, rho, &s[2], NULL) == SF_OK);   /* front */
  SF_CHECK(t, sf_shape3_plate(OW, mZ, Y, -1, 1, -1, 1, rho, &s[3], NULL) == SF_OK); /* back */
  SF_CHECK(t, sf_shape3_plate(OG, X, Y, -1, 1, -1, 1, 0.0, &s[4], NULL) == SF_OK);  /* gate */
  for (int k = 0; k < 5; k++) sf_spheres_add_wall(w, &s[k], k == 0 || k == 1 ? 0.5 : mu_w);
  /* a rough floor: rods of radius d/2 along z, axes on y = 0, one per d (as the 2D pile's arcs:
   * spheres without rolling resistance roll away on a flat floor) */
  for (int k = 0; k < 120; k++) {
    const double o[3] = {(k + 0.5) * d, 0.5 * d, 0.0};
    sf_shape3 rod;
    SF_CHECK(t, sf_shape3_plate(o, Y, Z, -1, 1, 0.0, 1e-12, 0.5 * d, &rod, NULL) == SF_OK);
    sf_spheres_add_wall(w, &rod, 0.5);
  }
  sf_rng *rng = sf_rng_create(21);
  for (int k = 0; k < n; k++) {
    const int layer = k / (nx * nz), c = k % (nx * nz);
    const double x[3] = {(c % nx + 0.5) * gx / nx + sf_rng_uniform_range(rng, -0.02, 0.02) * d,
                         d + (layer + 0.6) * 1.15 * d, (c / nx + 0.5) * W / nz};
    sf_spheres_add(w, x, sf_spheres_draw_radius(rng, d, 0.2), NULL, NULL);
  }
  sf_rng_destroy(&rng);
  sf_spheres_step_stats st;
  for (int k = 0; k < 600; k++) step_or_die(t, w, &st);
  sf_spheres_wall_set_active(w, 4, false);
  for (int k = 0; k < 3000; k++) step_or_die(t, w, &st);
  sf_spheres_bodies b = sf_spheres_get_bodies(w);
  enum { NB = 60 };
  double h[NB] = {0};
  for (int k = 0; k < n; k++) {
    const int i = (int)(b.x[3 * k] / (2.0 * d));
    if (i >= 0 && i < NB) h[i] = fmax(h[i], b.x[3 * k + 1] + b.r[k]);
  }
  double hmax = 0.0;
  for (int i = 0; i < NB; i++) hmax = fmax(hmax, h[i]);
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int m = 0;
  for (int i = 0; i < NB; i++) {
    if (h[i] < 0.15 * hmax || h[i] > 0.85 * hmax) continue;
    const double x = (i + 0.5) * 2.0 * d;
    sx += x;
    sy += h[i];
    sxx += x * x;
    sxy += x * h[i];
    m++;
  }
  const double slope = m >= 3 ? (m * sxy - sx * sy) / (m * sxx - sx * sx) : 0.0;
  const double angle = atan(-slope) * 180.0 / pi;
  printf(
      "  pile between walls W = %.2g d, mu_w = %.1f: %.1f degrees, %d bins, height %.1f d, KE "
      "%.2g J\n",
      W / d, mu_w, angle, m, hmax / d, sf_spheres_kinetic_energy(w));
  SF_CHECK(t, m >= 3);
  sf_spheres_destroy(&w);
  return angle;
}

/* In a cell 1.2 d thick: with frictionless walls the pile is the disks' (measured 9.6 degrees,
 * the 2D pile of test_discrete 9.9: spheres without rolling resistance make low piles); wall
 * friction 0.5 steepens it (measured 21.7 degrees: the walls hold the grains, the heap between
 * close walls is steeper). Checked: 5 - 15 degrees without, at least 5 degrees more with wall
 * friction. */
static void pile_between_walls_has_a_repose_angle(sf_test *t) {
  const double d = 2e-3;
  const double smooth = pile_angle(t, 1.2 * d, 0.0), rough = pile_angle(t, 1.2 * d, 0.5);
  SF_CHECK(t, smooth > 5.0 && smooth < 15.0);
  SF_CHECK(t, rough > smooth + 5.0);
}

/* A one-sphere-thick layer between frictionless front and back walls (z = 0 and z = 2r: the
 * spheres touch both) against the 2D disks on the same configuration: equal radii (so that
 * the mass ratios agree: rho pi r^2 per metre against rho 4/3 pi r^3) and I = m r^2 / 2 for
 * both (inertia_factor 1/2), the same walls, alert distance and band layout (the cell grid is
 * one cell thick in z, so the pairs come in the 2D order). Then the two contact problems are
 * the same problem and, solved tightly (3D residual 1e-13, 2D change 1e-13), the trajectories
 * of a collapsing lattice, frictionless and frictional, agree to round-off amplified by the
 * collapse: measured 1e-15 – 1e-13 d after 100 steps, 1e-10 – 3e-7 d after 150 (the impacts of the
 * collapse amplify differences of 1e-13 by about 10 per 10 steps, the dynamics being chaotic;
 * over longer runs the two piles become different piles); checked: 1e-7 d and 1e-6 of the
 * largest speed after 120 steps (measured 1.7e-9 d and 5.6e-8 frictionless, 2.6e-12 d and 1.7e-10
 * frictional),
 * with the grains in contact (more active contacts than grains). The spheres stay in the
 * mid-plane and spin about z only (1e-15). */
static void layer_case(sf_test *t, double mu, double mu_w) {
  const double r = 1e-3, L = 0.03, H = 0.06;
  const int n = 60;
  sf_dem_params p2 = sf_dem_default_params();
  p2.capacity = n;
  p2.max_radius = r;
  p2.xmin = -0.005;
  p2.xmax = L + 0.005;
  p2.ymin = -0.005;
  p2.ymax = H;
  p2.friction = mu;
  p2.nlgs_tolerance = 1e-13;
  p2.nlgs_max_iterations = 5000;
  sf_dem *w2 = NULL;
  SF_CHECK(t, sf_dem_create(&p2, &w2, NULL) == SF_OK);
  sf_spheres_params p3 = sf_spheres_default_params();
  p3.capacity = n;
  p3.max_radius = r;
  p3.inertia_factor = 0.5;
  p3.lo[0] = p2.xmin;
  p3.hi[0] = p2.xmax;
  p3.lo[1] = p2.ymin;
  p3.hi[1] = p2.ymax;
  p3.lo[2] = 0.0;
  p3.hi[2] = 2.0 * r;
  p3.friction = mu;
  p3.tolerance = 1e-13;
  p3.max_iterations = 5000;
  sf_spheres *w3 = make_world(&p3);
  /* floor, left, right: 2D segments, 3D thin plates over the same spans */
  sf_dem_add_segment(w2, 0.0, 0.0, L, 0.0, mu_w);
  sf_dem_add_segment(w2, 0.0, 0.0, 0.0, H - 0.01, mu_w);
  sf_dem_add_segment(w2, L, 0.0, L, H - 0.01, mu_w);
  const double O[3] = {0, 0, 0}, OL[3] = {L, 0, 0}, X[3] = {1, 0, 0}, Y[3] = {0, 1, 0},
               Z[3] = {0, 0, 1}, mZ[3] = {0, 0, -1}, OW[3] = {0, 0, 2.0 * r};
  sf_shape3 s[5];
  SF_CHECK(t, sf_shape3_plate(O, Y, Z, -1, 1, 0.0, L, 0.0, &s[0], NULL) == SF_OK);
  SF_CHECK(t, sf_shape3_plate(O, X, Y, 0.0, H - 0.01, -1, 1, 0.0, &s[1], NULL) == SF_OK);
  SF_CHECK(t, sf_shape3_plate(OL, X, Y, 0.0, H - 0.01, -1, 1, 0.0, &s[2], NULL) == SF_OK);
  SF_CHECK(t, sf_shape3_plate(O, Z, X, -1, 1, -1, 1, 0.0, &s[3], NULL) == SF_OK);
  SF_CHECK(t, sf_shape3_plate(OW, mZ, Y, -1, 1, -1, 1, 0.0, &s[4], NULL) == SF_OK);
  for (int k = 0; k < 5; k++) sf_spheres_add_wall(w3, &s[k], k < 3 ? mu_w : 0.0);
  sf_rng *rng = sf_rng_create(11);
  for (int k = 0; k < n; k++) {
    const double x = (k % 12 + 0.5) * L / 12 + sf_rng_uniform_range(rng, -0.1, 0.1) * r;
    const double y = (k / 12 + 0.7) * 2.4 * r;
    sf_dem_add_disk(w2, x, y, r, NULL, NULL);
    const double x3[3] = {x, y, r};
    sf_spheres_add(w3, x3, r, NULL, NULL);
  }
  sf_rng_destroy(&rng);
  sf_dem_bodies b2 = sf_dem_get_bodies(w2);
  sf_spheres_bodies b3 = sf_spheres_get_bodies(w3);
  sf_dem_step_stats st2;
  sf_spheres_step_stats st3;
  int same_contacts = 0, active = 0;
  const int steps = 120;
  for (int step = 0; step < steps; step++) {
    sf_error err;
    SF_CHECK(t, sf_dem_step(w2, &st2, &err) == SF_OK);
    step_or_die(t, w3, &st3);
    /* the 3D problem has the 2D contacts plus the front and back walls of each sphere */
    same_contacts += st3.contacts == st2.contacts + 2 * n;
    active = st2.active;
  }
  SF_CHECK_INT(t, same_contacts, steps);
  SF_CHECK(t, active > n); /* grains in contact: more active contacts than grains */
  double dx = 0.0, dv = 0.0, off_plane = 0.0, vmax = 0.0;
  for (int k = 0; k < n; k++) {
    dx = fmax(dx, hypot(b3.x[3 * k] - b2.x[k], b3.x[3 * k + 1] - b2.y[k]));
    dv = fmax(dv, hypot(b3.v[3 * k] - b2.vx[k], b3.v[3 * k + 1] - b2.vy[k]));
    dv = fmax(dv, r * fabs(b3.w[3 * k + 2] - b2.w[k]));
    off_plane = fmax(off_plane, fabs(b3.x[3 * k + 2] - r) + fabs(b3.v[3 * k + 2]) +
                                    r * (fabs(b3.w[3 * k]) + fabs(b3.w[3 * k + 1])));
    vmax = fmax(vmax, hypot(b2.vx[k], b2.vy[k]));
  }
  printf(
      "mu = %.2g, mu_w = %.2g: layer vs disks: max position difference %.3g d, velocity %.3g m/s "
      "(largest speed %.3g "
      "m/s), off-plane %.3g\n",
      mu, mu_w, dx / (2 * r), dv, vmax, off_plane);
  SF_CHECK(t, dx < 1e-7 * 2 * r);
  SF_CHECK(t, dv < 1e-6 * vmax);
  SF_CHECK(t, off_plane < 1e-15);
  sf_dem_destroy(&w2);
  sf_spheres_destroy(&w3);
}

static void layer_reproduces_disks(sf_test *t) {
  layer_case(t, 0.0, 0.0);
  layer_case(t, 0.4, 0.3);
}

/* A sphere thrown out of the domain and a non-finite velocity stop the step with
 * SF_ERR_NUMERIC (exit status 3) and a message naming the sphere; invalid parameters are
 * SF_ERR_INPUT with the accepted ranges. */
static void leaving_the_domain_is_a_numerical_failure(sf_test *t) {
  for (int q = 0; q < 2; q++) {
    sf_spheres_params p = box_params(4);
    sf_spheres *w = make_world(&p);
    const double x0[3] = {0.0995, 0.05, 0.0}, x1[3] = {0.0, 0.05, 0.0};
    sf_spheres_add(w, x0, 1e-3, NULL, NULL);
    sf_spheres_add(w, x1, 1e-3, NULL, NULL);
    sf_spheres_bodies b = sf_spheres_get_bodies(w);
    if (q == 0)
      b.v[0] = 1.5;
    else
      b.v[4] = NAN;
    sf_spheres_step_stats st;
    sf_error err;
    sf_status s = SF_OK;
    for (int k = 0; k < 10 && s == SF_OK; k++) s = sf_spheres_step(w, &st, &err);
    SF_CHECK(t, s == SF_ERR_NUMERIC);
    SF_CHECK(t, strstr(err.message, q == 0 ? "sphere 0" : "sphere 1") != NULL);
    sf_spheres_destroy(&w);
  }
  sf_spheres_params p = box_params(4);
  p.theta = 0.3;
  sf_spheres *w = NULL;
  sf_error err;
  SF_CHECK(t, sf_spheres_create(&p, &w, &err) == SF_ERR_INPUT);
  SF_CHECK(t, w == NULL && strstr(err.message, "theta in [0.5, 1]") != NULL);
}

int main(int argc, char **argv) {
  static const sf_test_entry tests[] = {SF_TEST_ENTRY(sphere_dropped_on_floor_stops),
                                        SF_TEST_ENTRY(sphere_on_incline_slides_or_rolls),
                                        SF_TEST_ENTRY(local_solve_is_exact_on_the_cone),
                                        SF_TEST_ENTRY(one_contact_conserves_momenta),
                                        SF_TEST_ENTRY(wall_distances_are_exact),
                                        SF_TEST_ENTRY(windows_let_spheres_through),
                                        SF_TEST_ENTRY(cell_list_equals_brute_force),
                                        SF_TEST_ENTRY(same_result_for_any_thread_count),
                                        SF_TEST_ENTRY(restart_from_state_is_bit_identical),
                                        SF_TEST_ENTRY(capped_solves_are_counted),
                                        SF_TEST_ENTRY(static_column_wall_load),
                                        SF_TEST_ENTRY(pile_between_walls_has_a_repose_angle),
                                        SF_TEST_ENTRY(leaving_the_domain_is_a_numerical_failure),
                                        SF_TEST_ENTRY(layer_reproduces_disks)};
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
