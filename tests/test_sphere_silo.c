/* test_sphere_silo.c — the thin rectangular silo of spheres (sphere_silo.c): the deposit at
 * rest inside the walls, the outlet count and re-insertion (N constant, no overlap), no
 * outflow through a closed window or one lower than a sphere, and a short discharge with a
 * positive flow rate, bit-identical for the same seed and for any thread count. The silo is small
 * (L = 12 mm, W = 3.5 mm, 200 beads of d = 1.129 mm) so that each test runs in seconds. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "sf_test.h"
#include "siloflow/sphere_silo.h"
#include "sphere_overlap.h"

static sf_sphere_silo_params small_silo(uint64_t seed, double D) {
  sf_sphere_silo_params p = sf_sphere_silo_default_params();
  p.geometry.L = 0.012;
  p.geometry.H = 0.040;
  p.geometry.orifice.y0 = 2e-3;
  p.geometry.orifice.D = D;
  p.particles = 200;
  p.seed = seed;
  return p;
}

static sf_sphere_silo *deposited(sf_test *t, const sf_sphere_silo_params *p,
                                 sf_sphere_deposit_info *info) {
  sf_sphere_silo *s = NULL;
  sf_error err;
  if (sf_sphere_silo_create(p, &s, &err) != SF_OK ||
      sf_sphere_silo_deposit(s, info, &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    exit(1);
  }
  SF_CHECK(t, info->settled);
  return s;
}

static void step_or_die(sf_test *t, sf_sphere_silo *s, sf_sphere_silo_step_info *si) {
  sf_error err;
  if (sf_sphere_silo_step(s, si, &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    SF_CHECK(t, false);
    exit(1);
  }
}

/* The largest overlap of a sphere with the inner faces x = 0, x = L, y = 0, z = 0, z = W
 * (the window ignored: checked on the deposit, whose door is shut), m. */
static double max_wall_overlap(sf_spheres *w, const sf_geometry *g) {
  sf_spheres_bodies b = sf_spheres_get_bodies(w);
  double o = -INFINITY;
  for (int k = 0; k < b.n; k++) {
    const double *x = b.x + 3 * k, r = b.r[k];
    o = fmax(o, fmax(r - x[0], x[0] + r - g->L));
    o = fmax(o, r - x[1]);
    o = fmax(o, fmax(r - x[2], x[2] + r - g->W));
  }
  return o;
}

/* (a) The deposit is at rest: KE per sphere below 1e-4 m g d (the settling criterion;
 * a sphere of 1 mm moving at 1e-2 sqrt(g d) = 1 mm/s), and checked independently of the
 * flag, from the world. Overlaps between spheres and with the walls below 1 % of d: the
 * Moreau–Jean scheme with theta = 1/2 lets a resting contact overlap by at most about
 * (V + g dt) dt / 2 per step on the weight of the column (docs/discrete-3d.md), a few
 * micrometres for dt = 0.2 ms; 1 % of d = 11 um. Every centre inside the walls. */
static void deposit_is_at_rest_inside_the_walls(sf_test *t) {
  const sf_sphere_silo_params p = small_silo(5, 4e-3);
  sf_sphere_deposit_info info;
  sf_sphere_silo *s = deposited(t, &p, &info);
  sf_spheres *w = sf_sphere_silo_world(s);
  const double d = p.d, m = p.rho_p * 3.14159265358979323846 / 6.0 * d * d * d;
  const double ke = sf_spheres_kinetic_energy(w) / p.particles / (m * 9.81 * d);
  const double pair = max_pair_overlap(w), wall = max_wall_overlap(w, &p.geometry);
  printf(
      "deposit: %d steps, KE per sphere %.3g m g d, column %.2f d, overlap %.3g d "
      "(spheres), %.3g d (walls)\n",
      info.steps, ke, info.column_height / d, pair / d, wall / d);
  SF_CHECK(t, ke < 1e-4);
  SF_CHECK_CLOSE(t, ke, info.energy, 1e-12);
  SF_CHECK(t, pair < 0.01 * d);
  SF_CHECK(t, wall < 0.01 * d);
  SF_CHECK_INT(t, sf_spheres_get_bodies(w).n, p.particles);
  SF_CHECK(t, info.column_height > 0.3 * p.particles / 16 * d); /* a column, not a heap */
  /* the same seed deposits the same bits */
  sf_sphere_deposit_info info2;
  sf_sphere_silo *s2 = deposited(t, &p, &info2);
  SF_CHECK(t, sf_spheres_state_hash(w) == sf_spheres_state_hash(sf_sphere_silo_world(s2)));
  SF_CHECK_INT(t, info2.steps, info.steps);
  sf_sphere_silo_destroy(&s2);
  sf_sphere_silo_destroy(&s);
}

/* (b) Spheres that pass the outlet plane are counted and put back: after every step no
 * sphere is beyond x_out, the count out equals the count re-inserted, N and the total mass
 * are unchanged, a re-inserted sphere overlaps nothing (at least 0.05 d of clearance below
 * it by construction; checked against every sphere), and the mass counted is that of the
 * spheres counted (each between the smallest and the largest bead's mass). */
static void reinsertion_conserves_the_spheres(sf_test *t) {
  const sf_sphere_silo_params p = small_silo(5, 4e-3);
  sf_sphere_deposit_info info;
  sf_sphere_silo *s = deposited(t, &p, &info);
  sf_spheres *w = sf_sphere_silo_world(s);
  const double total = sf_sphere_silo_total_mass(s), x_out = sf_sphere_silo_x_out(s);
  const double d = p.d, m_d = p.rho_p * 3.14159265358979323846 / 6.0 * d * d * d;
  sf_sphere_silo_open(s);
  sf_sphere_silo_step_info si;
  double worst = -INFINITY, mass = 0.0;
  int64_t out = 0;
  for (int step = 0; step < 1000; step++) {
    step_or_die(t, s, &si);
    out += si.spheres_out;
    mass += si.mass_out;
    if (si.spheres_out > 0) worst = fmax(worst, si.max_overlap);
    sf_spheres_bodies b = sf_spheres_get_bodies(w);
    /* the step's exits: the spheres out with their state before re-insertion (beyond x_out),
     * their masses the step's mass out (the same sum, in the same order) */
    double exit_mass = 0.0;
    for (int e = 0; e < si.spheres_out; e++) {
      const sf_sphere_silo_exit *x = &si.exits[e];
      exit_mass += x->m;
      if (!(x->x[0] > x_out && x->m == b.m[x->index])) SF_CHECK(t, false);
    }
    if (!(exit_mass == si.mass_out)) SF_CHECK(t, false);
    for (int k = 0; k < b.n; k++)
      if (b.x[3 * k] > x_out) SF_CHECK(t, false);
  }
  const sf_sphere_silo_counters *c = sf_sphere_silo_get_counters(s);
  printf("1000 steps: %lld out, %lld re-inserted, worst overlap of a re-inserted sphere %.3g d\n",
         (long long)c->spheres_out, (long long)c->reinserted, worst / d);
  SF_CHECK(t, c->spheres_out > 10);
  SF_CHECK_INT(t, c->spheres_out, c->reinserted);
  SF_CHECK_INT(t, c->spheres_out, out);
  SF_CHECK_CLOSE(t, c->mass_out, mass, 1e-15);
  SF_CHECK(t,
           c->mass_out > out * m_d * 0.9 * 0.9 * 0.9 && c->mass_out < out * m_d * 1.1 * 1.1 * 1.1);
  SF_CHECK(t, worst < 0.0);
  SF_CHECK_INT(t, sf_spheres_get_bodies(w).n, p.particles);
  SF_CHECK_CLOSE(t, sf_sphere_silo_total_mass(s), total, 1e-14);
  sf_sphere_silo_destroy(&s);
}

/* The spheres that leave through (or are held in) the window in `steps` steps, and the
 * largest x of a centre seen. */
static int64_t discharge(sf_test *t, sf_sphere_silo *s, int steps, double *x_max) {
  sf_sphere_silo_step_info si;
  *x_max = -INFINITY;
  for (int step = 0; step < steps; step++) {
    step_or_die(t, s, &si);
    sf_spheres_bodies b = sf_spheres_get_bodies(sf_sphere_silo_world(s));
    for (int k = 0; k < b.n; k++) *x_max = fmax(*x_max, b.x[3 * k]);
  }
  return sf_sphere_silo_get_counters(s)->spheres_out;
}

/* (c) Nothing leaves a silo whose door stays shut, nor one whose window is lower than the
 * smallest sphere (D = 0.8 d_min: the aperture at the plane of the edges' axes is exactly D,
 * docs/discrete-3d.md "Walls", so no sphere can pass its edges). In both no centre passes
 * the plane of the edges' axes x = L + rho (the door: not even x = L + 1 % of d). */
static void closed_or_small_windows_let_nothing_out(sf_test *t) {
  const sf_sphere_silo_params shut = small_silo(5, 4e-3);
  sf_sphere_deposit_info info;
  sf_sphere_silo *s = deposited(t, &shut, &info);
  double x_max;
  SF_CHECK_INT(t, discharge(t, s, 600, &x_max), 0);
  SF_CHECK(t, x_max < shut.geometry.L + 0.01 * shut.d);
  sf_sphere_silo_destroy(&s);
  const double d_min = shut.d * (1.0 - 0.5 * shut.dispersion);
  const sf_sphere_silo_params narrow = small_silo(5, 0.8 * d_min);
  s = deposited(t, &narrow, &info);
  sf_sphere_silo_open(s);
  SF_CHECK_INT(t, discharge(t, s, 600, &x_max), 0);
  printf("closed: x_max - L = %.3g d\n", (x_max - narrow.geometry.L) / narrow.d);
  SF_CHECK(t, x_max < narrow.geometry.L + sf_sphere_silo_rho(s));
  sf_sphere_silo_destroy(&s);
}

/* (d) A short discharge (window D = 4 mm = 3.5 d at y0 = 2 mm): a positive flow rate over
 * the second half of 0.16 s after the opening, the same bits for the same seed, other bits for
 * another seed. */
static void discharge_is_positive_and_deterministic(sf_test *t) {
  uint64_t hash[3];
  double q[3];
  const uint64_t seeds[3] = {5, 5, 6};
  for (int run = 0; run < 3; run++) {
    const sf_sphere_silo_params p = small_silo(seeds[run], 4e-3);
    sf_sphere_deposit_info info;
    sf_sphere_silo *s = deposited(t, &p, &info);
    sf_sphere_silo_open(s);
    const sf_sphere_silo_counters *c = sf_sphere_silo_get_counters(s);
    double x_max, m1 = 0.0, t1 = 0.0;
    for (int half = 0; half < 2; half++) {
      discharge(t, s, 400, &x_max);
      if (half == 0) {
        m1 = c->mass_out;
        t1 = sf_spheres_time(sf_sphere_silo_world(s));
      }
    }
    q[run] =
        sf_sphere_silo_flow_rate(m1, t1, c->mass_out, sf_spheres_time(sf_sphere_silo_world(s)));
    hash[run] = sf_spheres_state_hash(sf_sphere_silo_world(s));
    printf("seed %llu: Q_i = %.4g g/s over [%.3f, %.3f] s after the opening, %lld spheres out\n",
           (unsigned long long)seeds[run], 1e3 * q[run], t1 - c->t_open,
           sf_spheres_time(sf_sphere_silo_world(s)) - c->t_open, (long long)c->spheres_out);
    sf_sphere_silo_destroy(&s);
  }
  SF_CHECK(t, q[0] > 0.0 && q[2] > 0.0);
  SF_CHECK(t, hash[0] == hash[1]);
  SF_CHECK(t, q[0] == q[1]);
  SF_CHECK(t, hash[0] != hash[2]);
}

/* (e) The same deposit and discharge, bit for bit, on 1 and 2 threads (3 threads: the world's
 * test same_result_for_any_thread_count): the sweeps run in parallel even on this small silo
 * (parallel_min_contacts = 0, two phases of bands), the detection on the threads' blocks; the
 * state hash after the deposition and after 300 steps of discharge, and the mass out, are
 * equal. */
static void same_run_for_any_thread_count(sf_test *t) {
  uint64_t deposit[2], end[2];
  double mass[2];
  for (int q = 0; q < 2; q++) {
    sf_sphere_silo_params p = small_silo(7, 4e-3);
    p.threads = q + 1;
    p.parallel_min_contacts = 0;
    sf_sphere_deposit_info info;
    sf_sphere_silo *s = deposited(t, &p, &info);
    deposit[q] = sf_spheres_state_hash(sf_sphere_silo_world(s));
    sf_sphere_silo_open(s);
    sf_sphere_silo_step_info si;
    for (int k = 0; k < 300; k++) step_or_die(t, s, &si);
    SF_CHECK(t, si.world.phases == 2 && si.world.contacts > 0);
    end[q] = sf_spheres_state_hash(sf_sphere_silo_world(s));
    mass[q] = sf_sphere_silo_get_counters(s)->mass_out;
    sf_sphere_silo_destroy(&s);
  }
  SF_CHECK(t, mass[0] > 0.0);
  SF_CHECK(t, deposit[1] == deposit[0]);
  SF_CHECK(t, end[1] == end[0]);
  SF_CHECK(t, mass[1] == mass[0]);
}

/* Bad input is refused with the parameter and its range. */
static void bad_silo_is_refused(sf_test *t) {
  sf_sphere_silo_params p = small_silo(1, 4e-3);
  p.particles = 5000; /* far more than the lattice holds below H */
  sf_sphere_silo *s = NULL;
  sf_error err;
  SF_CHECK(t, sf_sphere_silo_create(&p, &s, &err) == SF_ERR_INPUT && s == NULL);
  p = small_silo(1, 4e-3);
  p.geometry.dimension = SF_DIM_2D;
  SF_CHECK(t, sf_sphere_silo_create(&p, &s, &err) == SF_ERR_INPUT && s == NULL);
  p = small_silo(1, 4e-3);
  p.parallel_min_contacts = -1;
  SF_CHECK(t, sf_sphere_silo_create(&p, &s, &err) == SF_ERR_INPUT && s == NULL);
}

int main(int argc, char **argv) {
  static const sf_test_entry tests[] = {SF_TEST_ENTRY(deposit_is_at_rest_inside_the_walls),
                                        SF_TEST_ENTRY(reinsertion_conserves_the_spheres),
                                        SF_TEST_ENTRY(closed_or_small_windows_let_nothing_out),
                                        SF_TEST_ENTRY(discharge_is_positive_and_deterministic),
                                        SF_TEST_ENTRY(same_run_for_any_thread_count),
                                        SF_TEST_ENTRY(bad_silo_is_refused)};
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
