/* test_discrete.c — validation of the contact-dynamics core (dem.c, nlgs.c, contact_io.c)
 * against exact answers: a disk dropped on the floor, a disk on an incline (sliding and
 * rolling), a head-on impact, the exact local solver, cell list against brute force,
 * determinism at 1 and 2 threads, restart from the state arrays, replay of a problem file,
 * a settled column at rest and the repose angle of a pile; the stopping rules of the global
 * Gauss–Seidel loop shared with the 3D spheres (gauss_seidel.c) on a problem of known
 * iterates. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "discrete/gauss_seidel.h"
#include "sf_test.h"
#include "siloflow/discrete.h"
#include "siloflow/rng.h"

static const double pi = 3.14159265358979323846;

static sf_dem *make_world(double theta, double gx, double gy, int capacity) {
  sf_dem_params p = sf_dem_default_params();
  p.theta = theta;
  p.gx = gx;
  p.gy = gy;
  p.capacity = capacity;
  p.max_radius = 1.1e-3;
  p.xmin = -0.1;
  p.xmax = 0.1;
  p.ymin = -0.05;
  p.ymax = 0.15;
  p.nlgs_tolerance = 1e-10;
  sf_dem *w = NULL;
  sf_error err;
  if (sf_dem_create(&p, &w, &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    exit(1);
  }
  return w;
}

static void step_or_die(sf_test *t, sf_dem *w, sf_dem_step_stats *st) {
  sf_error err;
  sf_status s = sf_dem_step(w, st, &err);
  if (s != SF_OK) {
    fprintf(stderr, "step failed: %s\n", err.message);
    SF_CHECK(t, s == SF_OK);
    exit(1);
  }
}

/* A disk dropped from rest onto the floor stops at the first contact step: no rebound, and
 * with theta = 1 the end-of-step gap is exactly 0 (the velocity-level Signorini condition
 * with the gap term is exact for a single contact: u_n = -g/dt closes the gap), so the
 * overlap is round-off (1e-12 m allows for the position sums over ~1000 steps). With
 * theta = 1/2 the impact step moves the disk by dt/2 (v^n + v^{n+1}) with v^{n+1} = 0
 * after a closing step, so the overlap is bounded by v_impact dt / 2. */
static void disk_dropped_on_floor_stops(sf_test *t) {
  const double thetas[2] = {1.0, 0.5};
  for (int q = 0; q < 2; q++) {
    sf_dem *w = make_world(thetas[q], 0.0, -9.81, 4);
    sf_dem_add_segment(w, -0.05, 0.0, 0.05, 0.0, 0.5);
    const double r = 1e-3, h0 = 0.01;
    sf_dem_add_disk(w, 0.0, r + h0, r, NULL, NULL);
    sf_dem_bodies b = sf_dem_get_bodies(w);
    const double v_impact = sqrt(2.0 * 9.81 * h0);
    const double dt = sf_dem_get_params(w)->dt;
    double min_gap = 1.0, y_prev = b.y[0];
    int rising = 0, landed_step = -1;
    sf_dem_step_stats st;
    for (int s = 0; s < 1000; s++) {
      step_or_die(t, w, &st);
      double gap = b.y[0] - r;
      if (gap < min_gap) min_gap = gap;
      if (b.y[0] > y_prev + 1e-15) rising++;
      y_prev = b.y[0];
      if (landed_step < 0 && st.active > 0) landed_step = s;
    }
    SF_CHECK_INT(t, rising, 0);
    SF_CHECK(t, landed_step > 0);
    SF_CHECK_CLOSE(t, b.vy[0], 0.0, 1e-12);
    SF_CHECK_CLOSE(t, b.vx[0], 0.0, 1e-12);
    if (thetas[q] == 1.0) {
      SF_CHECK(t, min_gap > -1e-12);
    } else {
      SF_CHECK(t, min_gap > -(v_impact + 9.81 * dt) * dt / 2.0 - 1e-12);
      SF_CHECK(t, min_gap < 0.0); /* the bound is reached, not vacuous */
    }
    SF_CHECK_CLOSE(t, b.y[0] - r, min_gap, 1e-12); /* stays where it stopped: no creep */
    sf_dem_destroy(&w);
  }
}

/* Incline by rotating gravity: g = 9.81 (sin a, -cos a) over a horizontal floor. For a disk
 * (I = m r^2 / 2) rolling needs |f| = m g sin(a)/3 <= mu m g cos(a): tan a <= 3 mu. Above,
 * it slides with a = g (sin a - mu cos a); below it rolls with a = (2/3) g sin a and
 * v = -omega r. The scheme applies the exact impulses each step (one contact: the local
 * solver is exact and the second sweep confirms it), so the velocities follow the exact
 * accelerations to round-off: tolerance 1e-9 relative. */
static void disk_on_incline_slides_or_rolls(sf_test *t) {
  const double mu = 0.4, g = 9.81, r = 1e-3;
  const double angles_deg[2] = {60.0, 20.0}; /* tan 60 = 1.73 > 1.2; tan 20 = 0.36 < 1.2 */
  for (int q = 0; q < 2; q++) {
    double a = angles_deg[q] * pi / 180.0;
    sf_dem *w = make_world(0.5, g * sin(a), -g * cos(a), 4);
    sf_dem_add_segment(w, -0.09, 0.0, 0.09, 0.0, mu);
    sf_dem_add_disk(w, -0.08, r, r, NULL, NULL);
    sf_dem_bodies b = sf_dem_get_bodies(w);
    sf_dem_step_stats st;
    const int steps = 200;
    for (int s = 0; s < steps; s++) step_or_die(t, w, &st);
    double T = steps * sf_dem_get_params(w)->dt;
    double acc = b.vx[0] / T;
    if (tan(a) > 3.0 * mu) {
      SF_CHECK_REL(t, acc, g * (sin(a) - mu * cos(a)), 1e-9);
      SF_CHECK(t, fabs(b.vx[0] + b.w[0] * r) > 0.1 * fabs(b.vx[0])); /* slipping */
    } else {
      SF_CHECK_REL(t, acc, 2.0 / 3.0 * g * sin(a), 1e-9);
      SF_CHECK_CLOSE(t, b.vx[0] + b.w[0] * r, 0.0, 1e-9 * fabs(b.vx[0])); /* rolling */
    }
    SF_CHECK_CLOSE(t, b.vy[0], 0.0, 1e-12);
    SF_CHECK(t, st.nlgs.converged);
    sf_dem_destroy(&w);
  }
}

/* Two disks of different sizes collide head on without gravity (theta = 1, e = 0): momentum
 * is conserved to round-off and the normal relative velocity after the impact is zero
 * (perfectly inelastic), both moving at (m1 v1 + m2 v2)/(m1 + m2). */
static void head_on_impact_is_perfectly_inelastic(sf_test *t) {
  sf_dem *w = make_world(1.0, 0.0, 0.0, 4);
  const double r1 = 1e-3, r2 = 0.8e-3;
  sf_dem_add_disk(w, -0.005, 0.02, r1, NULL, NULL);
  sf_dem_add_disk(w, 0.005, 0.02, r2, NULL, NULL);
  sf_dem_bodies b = sf_dem_get_bodies(w);
  b.vx[0] = 0.3;
  b.vx[1] = -0.5;
  double p0 = b.m[0] * b.vx[0] + b.m[1] * b.vx[1];
  double v_common = p0 / (b.m[0] + b.m[1]);
  sf_dem_step_stats st;
  for (int s = 0; s < 100; s++) step_or_die(t, w, &st);
  double p1 = b.m[0] * b.vx[0] + b.m[1] * b.vx[1];
  SF_CHECK_CLOSE(t, p1, p0, 1e-14 * fabs(b.m[0] * 0.3));
  SF_CHECK_CLOSE(t, b.vx[0] - b.vx[1], 0.0, 1e-12);
  SF_CHECK_REL(t, b.vx[0], v_common, 1e-10);
  SF_CHECK_CLOSE(t, b.vy[0], 0.0, 1e-15);
  double gap = (b.x[1] - b.x[0]) - r1 - r2;
  SF_CHECK(t, gap > -1e-12 && gap < 1e-9);
  sf_dem_destroy(&w);
}

/* The closed-form local solver: separation, sticking and sliding cases by hand. */
static void local_solver_is_exact(sf_test *t) {
  sf_contact_local_fn f = sf_contact_local_solver(SF_LOCAL_COULOMB);
  sf_real rn, rt;
  /* separating: u_n + b > 0 with no impulse */
  f(0.1, 0.2, 0.0, 0.0, 0.0, 0.5, 2.0, 1.0, &rn, &rt);
  SF_CHECK_CLOSE(t, rn, 0.0, 0.0);
  SF_CHECK_CLOSE(t, rt, 0.0, 0.0);
  /* approaching at -1 m/s, W_nn = 1/2: r_n = 2; tangential trial 0.2*1 = 0.2 < mu r_n = 1: stick */
  f(-1.0, -0.2, 0.0, 0.0, 0.0, 0.5, 2.0, 1.0, &rn, &rt);
  SF_CHECK_CLOSE(t, rn, 2.0, 1e-15);
  SF_CHECK_CLOSE(t, rt, 0.2, 1e-15);
  /* same with tangential trial 3 > 1: slide at r_t = -mu r_n sign(u_t) = -1 */
  f(-1.0, 3.0, 0.0, 0.0, 0.0, 0.5, 2.0, 1.0, &rn, &rt);
  SF_CHECK_CLOSE(t, rt, -1.0, 1e-15);
  /* open gap: bias 2 m/s lets u_n = -1 through with no impulse */
  f(-1.0, 0.0, 0.0, 0.0, 2.0, 0.5, 2.0, 1.0, &rn, &rt);
  SF_CHECK_CLOSE(t, rn, 0.0, 0.0);
  /* with its own impulse already applied (u includes W r0), the answer is the same */
  f(-1.0 + 2.0 / 2.0, -0.2 + 0.2, 2.0, 0.2, 0.0, 0.5, 2.0, 1.0, &rn, &rt);
  SF_CHECK_CLOSE(t, rn, 2.0, 1e-15);
  SF_CHECK_CLOSE(t, rt, 0.2, 1e-15);
  sf_contact_local_fn g = sf_contact_local_solver(SF_LOCAL_FRICTIONLESS);
  g(-1.0, 3.0, 0.0, 0.0, 0.0, 0.5, 2.0, 1.0, &rn, &rt);
  SF_CHECK_CLOSE(t, rn, 2.0, 1e-15);
  SF_CHECK_CLOSE(t, rt, 0.0, 0.0);
}

/* Random configurations (overlaps allowed): the cell list finds exactly the pairs of the
 * O(N^2) loop, for several alert distances, including disks on the domain's edges. */
static void cell_list_equals_brute_force(sf_test *t) {
  sf_rng *rng = sf_rng_create(12345);
  const int n = 1500, maxp = 40 * n;
  int *a = malloc(2 * (size_t)maxp * sizeof(int)), *b = malloc(2 * (size_t)maxp * sizeof(int));
  for (int trial = 0; trial < 4; trial++) {
    sf_dem_params p = sf_dem_default_params();
    p.capacity = n;
    p.max_radius = 1.1e-3;
    p.xmin = 0.0;
    p.xmax = 0.12 + 0.04 * trial;
    p.ymin = 0.0;
    p.ymax = 0.1;
    p.alert = 1e-4;
    sf_dem *w = NULL;
    SF_CHECK(t, sf_dem_create(&p, &w, NULL) == SF_OK);
    for (int k = 0; k < n; k++) {
      double x = sf_rng_uniform_range(rng, p.xmin, p.xmax);
      double y = sf_rng_uniform_range(rng, p.ymin, p.ymax);
      if (k < 8) {
        x = (k & 1) ? p.xmax : p.xmin;
        y = (k & 2) ? p.ymax : p.ymin;
      }
      sf_dem_add_disk(w, x, y, sf_rng_uniform_range(rng, 0.9e-3, 1.1e-3), NULL, NULL);
    }
    double alerts[3] = {1e-4, 5e-4, 2e-3};
    for (int q = 0; q < 3; q++) {
      int na = sf_dem_detect_pairs(w, SF_DETECT_CELLS, alerts[q], a, maxp);
      int nb = sf_dem_detect_pairs(w, SF_DETECT_BRUTE, alerts[q], b, maxp);
      SF_CHECK(t, na > 100);
      SF_CHECK_INT(t, na, nb);
      if (na == nb) SF_CHECK(t, memcmp(a, b, 2 * (size_t)na * sizeof(int)) == 0);
    }
    sf_dem_destroy(&w);
  }
  free(a);
  free(b);
  sf_rng_destroy(&rng);
}

/* A box of disks rained from a loose lattice (the test scene of several tests below). */
static sf_dem *make_box(int n, double width_d, int threads, uint64_t seed, double tolerance) {
  const double d = 2e-3, L = width_d * d;
  sf_dem_params p = sf_dem_default_params();
  p.capacity = n;
  p.max_radius = 0.55 * d;
  p.xmin = -0.01;
  p.xmax = L + 0.01;
  p.ymin = -0.01;
  p.ymax = 0.6;
  p.threads = threads;
  p.parallel_min_contacts = 0; /* exercise the parallel sweeps even on small scenes */
  p.nlgs_tolerance = tolerance;
  p.nlgs_max_iterations = 2000;
  sf_dem *w = NULL;
  if (sf_dem_create(&p, &w, NULL) != SF_OK) exit(1);
  sf_dem_add_segment(w, 0.0, 0.0, L, 0.0, 0.5);
  sf_dem_add_segment(w, 0.0, 0.0, 0.0, 0.5, 0.5);
  sf_dem_add_segment(w, L, 0.0, L, 0.5, 0.5);
  sf_rng *rng = sf_rng_create(seed);
  int per_row = (int)(L / (1.2 * d));
  for (int k = 0; k < n; k++) {
    int row = k / per_row, col = k % per_row;
    double x = (col + 0.5) * L / per_row + sf_rng_uniform_range(rng, -0.05, 0.05) * d;
    double y = (row + 0.6) * 1.2 * d;
    sf_dem_add_disk(w, x, y, 0.5 * d * sf_rng_uniform_range(rng, 0.9, 1.1), NULL, NULL);
  }
  sf_rng_destroy(&rng);
  return w;
}

/* Same seed, same bits: two runs at 1 thread and two at 2 threads give one hash (the colour
 * sweep does not depend on the thread count, see nlgs.c); another seed gives another. */
static void same_seed_same_hash(sf_test *t) {
  uint64_t h[5];
  const int threads[5] = {1, 1, 2, 2, 1};
  const uint64_t seeds[5] = {7, 7, 7, 7, 8};
  for (int q = 0; q < 5; q++) {
    sf_dem *w = make_box(250, 20, threads[q], seeds[q], 1e-4);
    sf_dem_step_stats st;
    for (int s = 0; s < 80; s++) step_or_die(t, w, &st);
    SF_CHECK(t, st.contacts > 250);
    h[q] = sf_dem_state_hash(w);
    sf_dem_destroy(&w);
  }
  SF_CHECK(t, h[0] == h[1]);
  SF_CHECK(t, h[2] == h[3]);
  SF_CHECK(t, h[0] == h[2]);
  SF_CHECK(t, h[0] != h[4]);
}

/* Restarting from the state arrays (what a checkpoint stores) continues bit for bit. */
static void restart_from_state_is_bit_identical(sf_test *t) {
  sf_dem *a = make_box(200, 15, 1, 3, 1e-4), *b = make_box(200, 15, 1, 3, 1e-4);
  sf_dem_step_stats st;
  for (int s = 0; s < 200; s++) step_or_die(t, a, &st);
  for (int s = 0; s < 120; s++) step_or_die(t, b, &st);
  sf_dem *c = make_box(200, 15, 1, 99, 1e-4); /* different initial state, overwritten */
  sf_dem_state_view vb = sf_dem_state(b), vc = sf_dem_state(c);
  size_t bytes = (size_t)vb.n * sizeof(sf_real);
  memcpy(vc.x, vb.x, bytes);
  memcpy(vc.y, vb.y, bytes);
  memcpy(vc.vx, vb.vx, bytes);
  memcpy(vc.vy, vb.vy, bytes);
  memcpy(vc.w, vb.w, bytes);
  memcpy(vc.r, vb.r, bytes);
  memcpy(vc.body_i, vb.body_i, (size_t)vb.ncontacts * sizeof(int));
  memcpy(vc.body_j, vb.body_j, (size_t)vb.ncontacts * sizeof(int));
  memcpy(vc.rn, vb.rn, (size_t)vb.ncontacts * sizeof(sf_real));
  memcpy(vc.rt, vb.rt, (size_t)vb.ncontacts * sizeof(sf_real));
  SF_CHECK(t, sf_dem_restore(c, vb.n, vb.ncontacts, vb.t, vb.step, NULL) == SF_OK);
  for (int s = 0; s < 80; s++) step_or_die(t, c, &st);
  SF_CHECK(t, sf_dem_state_hash(a) == sf_dem_state_hash(c));
  SF_CHECK_INT(t, sf_dem_step_count(c), 200);
  sf_dem_destroy(&a);
  sf_dem_destroy(&b);
  sf_dem_destroy(&c);
}

/* A step's contact problem written to a file and solved again (1 and 2 threads) gives the
 * same impulses, bit for bit: the file keeps 17 digits and the solver is deterministic. */
static void contact_problem_replays(sf_test *t) {
  sf_dem *w = make_box(300, 20, 1, 5, 1e-4);
  sf_dem_step_stats st;
  for (int s = 0; s < 200; s++) step_or_die(t, w, &st);
  const char *path = "test_discrete_problem.txt";
  sf_contact_problem_recorder recorder = {.path = path};
  sf_dem_set_problem_observer(w, sf_contact_problem_record_once, &recorder);
  step_or_die(t, w, &st);
  SF_CHECK(t, recorder.written);
  sf_dem_set_problem_observer(w, NULL, NULL);
  sf_dem_contacts c = sf_dem_get_contacts(w);
  SF_CHECK(t, c.n > 350);
  for (int threads = 1; threads <= 2; threads++) {
    sf_contact_problem_file *f = NULL;
    sf_error err;
    SF_CHECK(t, sf_contact_problem_read(path, &f, &err) == SF_OK);
    if (!f) return;
    sf_contact_problem *p = sf_contact_problem_file_problem(f);
    SF_CHECK_INT(t, p->ncontacts, c.n);
    sf_nlgs_options opt = sf_nlgs_default_options();
    opt.tolerance = sf_dem_get_params(w)->nlgs_tolerance;
    opt.max_iterations = sf_dem_get_params(w)->nlgs_max_iterations;
    opt.threads = threads;
    opt.parallel_min_contacts = 0;
    sf_nlgs_stats ns;
    sf_contact_solve(p, &opt, &ns);
    SF_CHECK_INT(t, ns.iterations, st.nlgs.iterations);
    int differ = 0;
    for (int k = 0; k < c.n && k < p->ncontacts; k++)
      differ += p->rn[k] != c.rn[k] || p->rt[k] != c.rt[k];
    SF_CHECK_INT(t, differ, 0);
    sf_contact_problem_file_destroy(&f);
  }
  remove(path);
  sf_dem_destroy(&w);
}

/* Largest violation of the exact local solution at the end of a solve: for each contact the
 * local velocity from the final velocities, the exact (omega = 1) local solution from it, and
 * its distance to the final impulse (0 for a solution of Signorini–Coulomb). */
static double fixed_point_defect(const sf_contact_problem *p, sf_contact_law law) {
  sf_contact_local_fn f = sf_contact_local_solver(law);
  double worst = 0.0;
  for (int k = 0; k < p->ncontacts; k++) {
    int i = p->body_i[k], j = p->body_j[k];
    double dvx = p->vx[i], dvy = p->vy[i], spin = p->r[i] * p->w[i];
    if (j >= 0) {
      dvx -= p->vx[j];
      dvy -= p->vy[j];
      spin += p->r[j] * p->w[j];
    }
    double un = dvx * p->nx[k] + dvy * p->ny[k], ut = -dvx * p->ny[k] + dvy * p->nx[k] - spin;
    sf_real rn, rt;
    f(un, ut, p->rn[k], p->rt[k], p->bias[k], p->mu[k], p->inv_wnn[k], p->inv_wtt[k], &rn, &rt);
    double e = fabs(rn - p->rn[k]) + fabs(rt - p->rt[k]);
    if (e > worst) worst = e;
  }
  return worst;
}

/* One disk (inv_m = 1, inv_I = 2, r = 1: W_nn = 1, W_tt = 3) on a wall below it (n = (0, 1),
 * mu = 0.5, no bias) with velocities (vx, vy, 0) and impulses (rn, rt): a hand-made problem. */
typedef struct one_disk {
  sf_real vx[1], vy[1], w[1], inv_m[1], inv_I[1], r[1], nx[1], ny[1], bias[1], mu[1];
  sf_real rn[1], rt[1], iwn[1], iwt[1], part[2];
  int ps[2], gs[2], bi[1], bj[1];
  sf_contact_problem p;
} one_disk;

static void one_disk_on_wall(one_disk *d, double vx, double vy, double rn, double rt) {
  *d = (one_disk){.vx = {vx},
                  .vy = {vy},
                  .w = {0.0},
                  .inv_m = {1.0},
                  .inv_I = {2.0},
                  .r = {1.0},
                  .nx = {0.0},
                  .ny = {1.0},
                  .bias = {0.0},
                  .mu = {0.5},
                  .rn = {rn},
                  .rt = {rt},
                  .ps = {0, 1},
                  .gs = {0, 1},
                  .bi = {0},
                  .bj = {-1}};
  d->p = (sf_contact_problem){.nbodies = 1,
                              .vx = d->vx,
                              .vy = d->vy,
                              .w = d->w,
                              .inv_m = d->inv_m,
                              .inv_I = d->inv_I,
                              .r = d->r,
                              .ncontacts = 1,
                              .nphases = 1,
                              .ngroups = 1,
                              .phase_start = d->ps,
                              .group_start = d->gs,
                              .body_i = d->bi,
                              .body_j = d->bj,
                              .nx = d->nx,
                              .ny = d->ny,
                              .bias = d->bias,
                              .mu = d->mu,
                              .rn = d->rn,
                              .rt = d->rt,
                              .inv_wnn = d->iwn,
                              .inv_wtt = d->iwt,
                              .partial = d->part};
}

/* Solves a hand-made problem (one group) with relaxation omega to a change of 1e-15. */
static void solve_small(sf_contact_problem *p, double omega) {
  sf_nlgs_options opt = sf_nlgs_default_options();
  opt.tolerance = 1e-15;
  opt.max_iterations = 10000;
  opt.relaxation = omega;
  sf_nlgs_stats ns;
  sf_contact_solve(p, &opt, &ns);
}

/* Over-relaxation (projected SOR, omega = 1.5) changes the path, not the answer.
 * (a) Hand-made problems with exact answers, Coulomb friction: a disk on a wall (inv_m = 1,
 * inv_I = 2, r = 1: W_nn = 1, W_tt = 3, mu = 0.5) approaching at 1 m/s gets r_n = 1; with a
 * tangential free velocity 3 m/s it slides, r_t = -mu r_n sign(u_t) = 0.5 along t = (-1, 0);
 * with 0.3 m/s it sticks, r_t = 0.1 and u_t = 0; a stack of two disks on the floor, both
 * with free velocity -1 m/s, gets r = 1 (top) and 2 (floor). SOR converges geometrically
 * (factor |1 - omega| on one active contact), so at a change of 1e-15 per sweep the answer
 * is exact to round-off: 1e-12.
 * (b) A recorded step of a settled box (300 disks, ~360 contacts), frictionless, where the
 * end-of-step velocity is unique (the minimiser of a strictly convex quadratic over the
 * Signorini constraints), solved to a change of 1e-13 per sweep with omega = 1 and 1.5: the
 * exact local solver applied to the final velocities returns the final impulses, and both
 * give the same velocities. GS/SOR converge linearly, so with a contraction factor up to
 * 1 - 1e-3 the remaining error is below 1e3 x 1e-13 = 1e-10 of the impulses: the bounds
 * 1e-8 (of the largest impulse, of the largest velocity change) keep two orders of margin,
 * while a wrong fixed point would miss them by orders of magnitude. (The frictional version
 * of (b) does not converge to 1e-13 in 2e5 sweeps at either omega: docs/discrete.md.) */
static void relaxation_keeps_the_solution(sf_test *t) {
  /* (a) */
  for (int c = 0; c < 2; c++) {
    one_disk d;
    one_disk_on_wall(&d, c == 0 ? 3.0 : 0.3, -1.0, 0.0, 0.0);
    sf_real *rn = d.rn, *rt = d.rt, *vx = d.vx, *vy = d.vy, *w = d.w;
    const sf_real *r = d.r;
    solve_small(&d.p, 1.5);
    SF_CHECK_CLOSE(t, rn[0], 1.0, 1e-12);
    SF_CHECK_CLOSE(t, rt[0], c == 0 ? 0.5 : 0.1, 1e-12);
    SF_CHECK_CLOSE(t, vy[0], 0.0, 1e-12);
    if (c == 1) SF_CHECK_CLOSE(t, -vx[0] - r[0] * w[0], 0.0, 1e-12); /* sticking: u_t = 0 */
  }
  {
    sf_real vx[2] = {0.0, 0.0}, vy[2] = {-1.0, -1.0}, w[2] = {0.0, 0.0};
    const sf_real inv_m[2] = {1.0, 1.0}, inv_I[2] = {2.0, 2.0}, r[2] = {1.0, 1.0};
    const int ps[2] = {0, 1}, gs[2] = {0, 2}, bi[2] = {1, 0}, bj[2] = {0, -1};
    const sf_real nx[2] = {0.0, 0.0}, ny[2] = {1.0, 1.0}, bias[2] = {0.0, 0.0}, mu[2] = {0.4, 0.4};
    sf_real rn[2] = {0.0, 0.0}, rt[2] = {0.0, 0.0}, iwn[2], iwt[2], part[2];
    sf_contact_problem p = {.nbodies = 2,
                            .vx = vx,
                            .vy = vy,
                            .w = w,
                            .inv_m = inv_m,
                            .inv_I = inv_I,
                            .r = r,
                            .ncontacts = 2,
                            .nphases = 1,
                            .ngroups = 1,
                            .phase_start = ps,
                            .group_start = gs,
                            .body_i = bi,
                            .body_j = bj,
                            .nx = nx,
                            .ny = ny,
                            .bias = bias,
                            .mu = mu,
                            .rn = rn,
                            .rt = rt,
                            .inv_wnn = iwn,
                            .inv_wtt = iwt,
                            .partial = part};
    solve_small(&p, 1.5);
    SF_CHECK_CLOSE(t, rn[0], 1.0, 1e-12);
    SF_CHECK_CLOSE(t, rn[1], 2.0, 1e-12);
    SF_CHECK_CLOSE(t, vy[0], 0.0, 1e-12);
    SF_CHECK_CLOSE(t, vy[1], 0.0, 1e-12);
  }
  /* (b) */
  sf_dem *wd = make_box(300, 20, 1, 5, 1e-4);
  sf_dem_step_stats st;
  for (int s = 0; s < 200; s++) step_or_die(t, wd, &st);
  const char *path = "test_discrete_relaxation.txt";
  sf_contact_problem_recorder recorder = {.path = path};
  sf_dem_set_problem_observer(wd, sf_contact_problem_record_once, &recorder);
  step_or_die(t, wd, &st);
  SF_CHECK(t, recorder.written);
  sf_dem_set_problem_observer(wd, NULL, NULL);
  sf_dem_destroy(&wd);
  sf_contact_problem_file *f[3] = {NULL, NULL, NULL};
  sf_contact_problem *p[3];
  for (int q = 0; q < 3; q++) {
    sf_error err;
    SF_CHECK(t, sf_contact_problem_read(path, &f[q], &err) == SF_OK);
    if (!f[q]) return;
    p[q] = sf_contact_problem_file_problem(f[q]);
  }
  int sweeps[2];
  for (int q = 0; q < 2; q++) {
    sf_nlgs_options opt = sf_nlgs_default_options();
    opt.tolerance = 1e-13;
    opt.max_iterations = 200000;
    opt.law = SF_LOCAL_FRICTIONLESS;
    opt.relaxation = q == 0 ? 1.0 : 1.5;
    sf_nlgs_stats ns;
    sf_contact_solve(p[q], &opt, &ns);
    SF_CHECK(t, ns.converged);
    sweeps[q] = ns.iterations;
    double rmax = 0.0;
    for (int k = 0; k < p[q]->ncontacts; k++) rmax = fmax(rmax, fabs(p[q]->rn[k]));
    SF_CHECK(t, rmax > 0.0);
    SF_CHECK(t, fixed_point_defect(p[q], SF_LOCAL_FRICTIONLESS) <= 1e-8 * rmax);
  }
  /* p[2] keeps the free velocities: the scale of the velocity change */
  double dmax = 0.0, diff = 0.0;
  for (int b = 0; b < p[0]->nbodies; b++) {
    dmax = fmax(dmax, fabs(p[0]->vy[b] - p[2]->vy[b]));
    diff = fmax(diff, fmax(fabs(p[0]->vx[b] - p[1]->vx[b]), fabs(p[0]->vy[b] - p[1]->vy[b])));
  }
  SF_CHECK(t, dmax > 0.0);
  SF_CHECK(t, diff <= 1e-8 * dmax);
  SF_CHECK(t, sweeps[1] < sweeps[0]); /* the relaxation is applied (measured 2061 and 693) */
  fprintf(stderr,
          "frictionless box: %d sweeps at omega = 1, %d at 1.5; velocities differ by "
          "%.2e of the largest change\n",
          sweeps[0], sweeps[1], diff / dmax);
  for (int q = 0; q < 3; q++) sf_contact_problem_file_destroy(&f[q]);
  remove(path);
}

/* The true residual (contact.h) against hand-computed values, and as a stopping rule.
 * (a) One disk on a wall (inv_m = 1, inv_I = 2, r = 1: W_nn = 1, W_tt = 3, mu = 0.5) approaching
 * at 1 m/s with a tangential free velocity 0.3 m/s (it sticks): the solution is r_n = 1, r_t =
 * 0.1. At the solution quad = max = 0 (to round-off). At the iterate r = (0.5, 0) the disk
 * moves at vy = -0.5, vx = 0.3 (tangent t = (-1, 0) for n = (0, 1): u_n = -0.5, u_t = -0.3);
 * the local solution is r' = (1, 0.1), so dv = (W_nn 0.5, W_tt 0.1) = (0.5, 0.3) and s =
 * max(|(0.5, 0)|, |(1, 0.3)|) = sqrt(1.09): quad = max = sqrt(0.34 / 1.09) (1e-15: a few
 * roundings). With zero impulses and a separating disk, quad = 0 (nothing to do, no scale).
 * (b) A recorded step of a settled box (300 disks): solved with the residual rule at 1e-5
 * (checked every 5 sweeps) it stops converged with quad <= 1e-5 (5725 sweeps; 1e-6 is not reached
 * in 1e5: friction), on a multiple of 5 sweeps, and sf_contact_problem_residual of the final
 * iterate gives the same value bit for bit at 1 and 2 threads; with a cap of 3 sweeps it stops at
 * the cap, not converged, with the residual of that iterate reported; solved with the
 * impulse-change rule, the reported residual is that of the final iterate too, and the impulses are
 * those of the solve without the residual evaluation (it changes nothing: same sweeps, same bits as
 * in contact_problem_replays); with skip_zero (contacts whose impulse stays 0 visited every 8th
 * sweep) it stops converged too, the true residual over every contact <= 1e-5, on another path. */
static void true_residual_is_the_distance_to_a_solution(sf_test *t) {
  /* (a) */
  for (int c = 0; c < 3; c++) {
    one_disk d;
    const double rn = c == 0 ? 1.0 : c == 1 ? 0.5 : 0.0, rt = c == 0 ? 0.1 : 0.0;
    /* the velocities of the iterate: free velocity plus inv_m r along n and t = (-1, 0) */
    one_disk_on_wall(&d, (c == 2 ? 0.0 : 0.3) - rt, (c == 2 ? 1.0 : -1.0) + rn, rn, rt);
    d.w[0] = -d.r[0] * d.inv_I[0] * rt;
    sf_contact_residual res;
    sf_contact_problem_residual(&d.p, SF_LOCAL_COULOMB, 1, &res);
    const double want = c == 1 ? sqrt(0.34 / 1.09) : 0.0;
    SF_CHECK_CLOSE(t, res.quad, want, 1e-15);
    SF_CHECK_CLOSE(t, res.max, want, 1e-15);
  }
  /* (b) */
  sf_dem *wd = make_box(300, 20, 1, 5, 1e-4);
  sf_dem_step_stats st;
  for (int s = 0; s < 200; s++) step_or_die(t, wd, &st);
  const char *path = "test_discrete_true_residual.txt";
  sf_contact_problem_recorder recorder = {.path = path};
  sf_dem_set_problem_observer(wd, sf_contact_problem_record_once, &recorder);
  step_or_die(t, wd, &st);
  SF_CHECK(t, recorder.written);
  sf_dem_contacts dc = sf_dem_get_contacts(wd);
  const sf_nlgs_stats by_change = st.nlgs;
  double quad[2] = {0.0, 0.0};
  int sweeps0 = 0;
  for (int q = 0; q < 6; q++) {
    sf_contact_problem_file *f = NULL;
    sf_error err;
    SF_CHECK(t, sf_contact_problem_read(path, &f, &err) == SF_OK);
    if (!f) break;
    sf_contact_problem *p = sf_contact_problem_file_problem(f);
    sf_nlgs_options opt = sf_nlgs_default_options();
    opt.threads = q < 2 ? q + 1 : 1;
    opt.parallel_min_contacts = 0;
    opt.residual_tolerance = q < 3 || q == 5 ? 1e-5 : 0.0;
    opt.skip_zero = q == 5;
    opt.residual_interval = 5;
    opt.max_iterations = q == 2 ? 3 : 100000;
    if (q == 3 || q == 4) {
      opt.tolerance = sf_dem_get_params(wd)->nlgs_tolerance;
      opt.max_iterations = sf_dem_get_params(wd)->nlgs_max_iterations;
    }
    sf_nlgs_stats ns;
    sf_contact_solve(p, &opt, &ns);
    sf_contact_residual again;
    sf_contact_problem_residual(p, SF_LOCAL_COULOMB, opt.threads, &again);
    SF_CHECK(t, again.quad == ns.true_residual.quad && again.max == ns.true_residual.max);
    if (q < 2) {
      SF_CHECK(t, ns.converged && ns.true_residual.quad <= 1e-5 && ns.true_residual.quad > 0.0);
      SF_CHECK_INT(t, ns.iterations % 5, 0);
      SF_CHECK_INT(t, ns.residual_checks, ns.iterations / 5);
      quad[q] = ns.true_residual.quad;
      sweeps0 = ns.iterations;
    } else if (q == 5) { /* skipping: the same test on every contact, another path */
      SF_CHECK(t, ns.converged && ns.true_residual.quad <= 1e-5);
      SF_CHECK(t, ns.iterations != sweeps0 || ns.true_residual.quad != quad[0]);
      fprintf(stderr, "box step to 1e-5: %d sweeps, %d skipping zero impulses\n", sweeps0,
              ns.iterations);
    } else if (q == 2) {
      SF_CHECK(t, !ns.converged && ns.iterations == 3 && ns.true_residual.quad > 1e-5);
    } else {
      SF_CHECK_INT(t, ns.iterations, by_change.iterations);
      SF_CHECK_INT(t, ns.residual_checks, 1);
      SF_CHECK(t, ns.true_residual.quad == by_change.true_residual.quad);
      int differ = 0;
      for (int k = 0; k < dc.n && k < p->ncontacts; k++)
        differ += p->rn[k] != dc.rn[k] || p->rt[k] != dc.rt[k];
      SF_CHECK_INT(t, differ, 0);
    }
    sf_contact_problem_file_destroy(&f);
  }
  SF_CHECK(t, quad[0] == quad[1]);
  fprintf(stderr, "box step: impulse change %.2e after %d sweeps, true residual %.2e\n",
          by_change.residual, by_change.iterations, by_change.true_residual.quad);
  sf_dem_set_problem_observer(wd, NULL, NULL);
  sf_dem_destroy(&wd);
  remove(path);
}

/* Settle a box, then keep stepping: a static packing must not creep beyond what the
 * solver's tolerance allows. An NLGS stopped at a relative impulse change e can leave
 * velocity errors that let frictional contacts slip slowly; at rest the warm start keeps
 * them far below that. Bound: 1e-3 d over 0.75 s (1500 steps) at the default tolerance 1e-4
 * and at 1e-8 (a rearrangement would move disks by a sizeable fraction of d; measured:
 * ~5e-9 d and ~3e-5 d in this box). */
static double max_creep(sf_test *t, double tolerance) {
  const int n = 200;
  sf_dem *w = make_box(n, 10, 1, 11, tolerance);
  sf_dem_step_stats st;
  for (int s = 0; s < 3000; s++) step_or_die(t, w, &st);
  sf_dem_bodies b = sf_dem_get_bodies(w);
  double *x0 = malloc(2 * n * sizeof(double));
  for (int k = 0; k < n; k++) {
    x0[k] = b.x[k];
    x0[n + k] = b.y[k];
  }
  for (int s = 0; s < 1500; s++) step_or_die(t, w, &st);
  double dmax = 0.0;
  for (int k = 0; k < n; k++) {
    double dx = b.x[k] - x0[k], dy = b.y[k] - x0[n + k];
    dmax = fmax(dmax, sqrt(dx * dx + dy * dy));
  }
  printf(
      "  settled box, tolerance %g: max displacement over 0.75 s = %.3g d, KE per disk %.3g J/m\n",
      tolerance, dmax / 2e-3, sf_dem_kinetic_energy(w) / n);
  free(x0);
  sf_dem_destroy(&w);
  return dmax / 2e-3;
}

static void settled_column_stays_at_rest(sf_test *t) {
  double loose = max_creep(t, 1e-4), tight = max_creep(t, 1e-8);
  SF_CHECK(t, loose < 1e-3);
  SF_CHECK(t, tight < 1e-3);
}

/* A column of disks released against a left wall on a rough floor (a row of fixed
 * half-disk bumps of diameter d) spreads into a heap; the angle of its free surface (a
 * least-squares line through the surface heights between 15 % and 85 % of the highest) is
 * the repose angle. Rigid disks without rolling resistance roll down a slope easily, so
 * their 2D piles are low: contact-dynamics studies of disks (e.g. Estrada, Azema, Radjai &
 * Taboada, Phys. Rev. E 84, 011306, 2011, where the angle grows with rolling resistance
 * from a low value near 10 degrees without it) and a collapsing column ends a little lower
 * than a slowly built pile. The check accepts 5 to 30 degrees (a frictionless pile would
 * flatten to ~0, a stuck column would stay at 90) and prints the value. The NLGS tolerance is 1e-3
 * here: the final heap is static and its angle moves by far less than the range when the tolerance
 * is changed (a speed trade for a fast test). */
static void pile_has_a_repose_angle(sf_test *t) {
  const double d = 2e-3;
  const int n = 300, per_row = 8;
  sf_dem_params p = sf_dem_default_params();
  p.capacity = n;
  p.max_radius = 0.55 * d;
  p.xmin = -0.01;
  p.xmax = 0.25;
  p.ymin = -0.01;
  p.ymax = 0.15;
  p.nlgs_tolerance = 1e-3;
  p.nlgs_max_iterations = 300;
  p.wall_capacity = 200;
  sf_dem *w = NULL;
  SF_CHECK(t, sf_dem_create(&p, &w, NULL) == SF_OK);
  if (!w) return;
  sf_dem_add_segment(w, 0.0, 0.0, 0.0, 0.14, 0.5);
  for (int k = 0; k < 120; k++) sf_dem_add_arc(w, (k + 0.5) * d, 0.0, 0.5 * d, 0.0, pi, 0.5);
  const double gate_x = per_row * 1.15 * d;
  int gate = sf_dem_add_segment(w, gate_x, 0.0, gate_x, 0.14, 0.5);
  sf_rng *rng = sf_rng_create(21);
  for (int k = 0; k < n; k++) {
    int row = k / per_row, col = k % per_row;
    double x = (col + 0.5) * gate_x / per_row + sf_rng_uniform_range(rng, -0.02, 0.02) * d;
    double y = d + (row + 0.5) * 1.15 * d;
    sf_dem_add_disk(w, x, y, 0.5 * d * sf_rng_uniform_range(rng, 0.9, 1.1), NULL, NULL);
  }
  sf_rng_destroy(&rng);
  sf_dem_step_stats st;
  for (int s = 0; s < 600; s++) step_or_die(t, w, &st);
  sf_dem_wall_set_active(w, gate, false);
  for (int s = 0; s < 3000; s++) step_or_die(t, w, &st);
  sf_dem_bodies b = sf_dem_get_bodies(w);
  enum { NB = 60 };
  double h[NB];
  for (int i = 0; i < NB; i++) h[i] = 0.0;
  for (int k = 0; k < n; k++) {
    int i = (int)(b.x[k] / (2.0 * d));
    if (i >= 0 && i < NB) h[i] = fmax(h[i], b.y[k] + b.r[k]);
  }
  double hmax = 0.0;
  for (int i = 0; i < NB; i++) hmax = fmax(hmax, h[i]);
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int m = 0;
  for (int i = 1; i < NB; i++) {
    if (h[i] < 0.15 * hmax || h[i] > 0.85 * hmax) continue;
    double x = (i + 0.5) * 2.0 * d;
    sx += x;
    sy += h[i];
    sxx += x * x;
    sxy += x * h[i];
    m++;
  }
  double slope = m >= 3 ? (m * sxy - sx * sy) / (m * sxx - sx * sx) : 0.0;
  double angle = atan(-slope) * 180.0 / pi;
  printf(
      "  pile: repose angle %.1f degrees (mu = 0.4 disks, mu = 0.5 floor), %d surface bins, "
      "height %.1f d, KE per disk %.2g J/m\n",
      angle, m, hmax / d, sf_dem_kinetic_energy(w) / n);
  SF_CHECK(t, m >= 3);
  SF_CHECK(t, angle > 5.0 && angle < 30.0);
  sf_dem_destroy(&w);
}

/* A disk thrown out of the domain, and a non-finite velocity, stop the step with
 * SF_ERR_NUMERIC (exit status 3) and a message naming the disk. */
static void leaving_the_domain_is_a_numerical_failure(sf_test *t) {
  sf_dem *w = make_world(0.5, 0.0, -9.81, 4);
  sf_dem_add_disk(w, 0.0995, 0.05, 1e-3, NULL, NULL);
  sf_dem_add_disk(w, 0.0, 0.05, 1e-3, NULL, NULL);
  sf_dem_bodies b = sf_dem_get_bodies(w);
  b.vx[0] = 1.5;
  sf_dem_step_stats st;
  sf_error err;
  sf_status s = SF_OK;
  for (int k = 0; k < 10 && s == SF_OK; k++) s = sf_dem_step(w, &st, &err);
  SF_CHECK(t, s == SF_ERR_NUMERIC);
  SF_CHECK_INT(t, sf_status_exit_code(s), 3);
  SF_CHECK(t, strstr(err.message, "disk 0") != NULL);
  sf_dem_place_disk(w, 0, 0.05, 0.05, NAN, 0.0, 0.0);
  s = sf_dem_step(w, &st, &err);
  SF_CHECK(t, s == SF_ERR_NUMERIC);
  sf_dem_destroy(&w);
}

/* The global loop (gauss_seidel.h) on a problem whose iterates are known exactly: contact c
 * holds x_c = 1 + a_c 2^-k after sweep k (each sweep halves x_c - 1, from x_c = 1 + a_c), its
 * local velocity change is dv_c = x_c - 1 and its scale s_c = 1. So, with A = sum_c a_c and n
 * contacts, e_k = A 2^-k / (n + A 2^-k), quad = 2^-k sqrt(sum_c a_c^2 / n), max = 2^-k max_c
 * a_c, and the MAX norm with V = 2 is 2^-(k+1): every value but e_k is a power of two, exact,
 * so the sweep where each rule stops is known: with a_c = 1 and tolerance 1e-3, e_k = 1 /
 * (2^k + 1) <= 1e-3 first at k = 10 (1/1025; 1/513 at 9); quad = 2^-k first at k = 10 too, so
 * checks every 4 sweeps stop at 12; MAX first at k = 9. With a_0 = 1, the other 1023 zero, and
 * tolerance 2^-12: quad = 2^-k / 32 meets it at k = 7, max = 2^-k <= 16 tol (QM16) at k = 8.
 * The kernel also checks that it is told the number of sweeps done before. The same at 1 and 2
 * threads (the phases in parallel). */
typedef struct gs_toy {
  int n;
  double x[1024], a[1024];
  int sweeps[1024], wrong_index;
} gs_toy;

static double gs_toy_sweep(void *problem, int sweep, int k0, int k1, double *size) {
  gs_toy *toy = problem;
  double change = 0.0;
  *size = 0.0;
  for (int c = k0; c < k1; c++) {
    if (toy->sweeps[c]++ != sweep) toy->wrong_index++;
    const double x = 1.0 + 0.5 * (toy->x[c] - 1.0);
    change += fabs(x - toy->x[c]);
    *size += fabs(x);
    toy->x[c] = x;
  }
  return change;
}

static sf_gs_residual_sums gs_toy_residual(const void *problem, int k0, int k1) {
  const gs_toy *toy = problem;
  sf_gs_residual_sums s = {0.0, 0.0, 0.0};
  for (int c = k0; c < k1; c++) {
    const double dv = toy->x[c] - 1.0;
    s.change2 += dv * dv;
    s.scale2 += 1.0;
    s.max2 = dv * dv > s.max2 ? dv * dv : s.max2;
  }
  return s;
}

/* Runs the loop on n toy contacts (a_0 = 1, the others `a`) in 4 groups of 2 phases. */
static sf_gs_result gs_toy_run(sf_test *t, int n, double a, sf_gs_control c) {
  static gs_toy toy;
  toy.n = n;
  toy.wrong_index = 0;
  for (int k = 0; k < n; k++) {
    toy.a[k] = k == 0 ? 1.0 : a;
    toy.x[k] = 1.0 + toy.a[k];
    toy.sweeps[k] = 0;
  }
  const int group_start[5] = {0, n / 4, n / 2, 3 * n / 4, n}, phase_start[3] = {0, 2, 4};
  const sf_gs_layout layout = {2, 4, phase_start, group_start};
  const sf_gs_kernel kernel = {&toy, gs_toy_sweep, gs_toy_residual};
  double partial[8];
  sf_gs_result r;
  sf_gs_run(&layout, &kernel, &c, partial, &r);
  SF_CHECK_INT(t, toy.wrong_index, 0);
  for (int k = 0; k < n; k++) SF_CHECK_INT(t, toy.sweeps[k], r.iterations);
  return r;
}

/* The loop's result on the toy: sweeps, residual passes, the test met, e = 2^-log2e. */
static void gs_toy_expect(sf_test *t, sf_gs_result r, int iterations, int checks, bool converged,
                          int log2e) {
  SF_CHECK_INT(t, r.iterations, iterations);
  SF_CHECK_INT(t, r.checks, checks);
  SF_CHECK(t, r.converged == converged && r.residual == ldexp(1.0, -log2e));
}

static void gauss_seidel_loop_stops_by_its_rules(sf_test *t) {
  for (int threads = 1; threads <= 2; threads++) {
    const sf_gs_control base = {.norm = SF_GS_NORM_QUAD,
                                .tolerance = 1e-3,
                                .max_iterations = 100,
                                .threads = threads,
                                .parallel = true,
                                .velocity_scale = 1.0,
                                .check_interval = 4};
    /* the impulse change: stops at 10, one residual pass after it; at a cap of 5 */
    sf_gs_control c = base;
    c.rule = SF_GS_STOP_CHANGE;
    sf_gs_result r = gs_toy_run(t, 16, 1.0, c);
    gs_toy_expect(t, r, 10, 1, true, 10);
    SF_CHECK_CLOSE(t, r.change, 1.0 / 1025.0, 1e-18);
    SF_CHECK(t, r.max == ldexp(1.0, -10));
    c.max_iterations = 5;
    gs_toy_expect(t, gs_toy_run(t, 16, 1.0, c), 5, 1, false, 5);
    /* the true residual (QUAD) every 4 sweeps: 4, 8, 12, with e_k reported; after sweep 1 as
     * well: 1, 4, 8, 12; the cap checked: 4, 8, 9, not met */
    c = base;
    c.measure_change = true;
    r = gs_toy_run(t, 16, 1.0, c);
    gs_toy_expect(t, r, 12, 3, true, 12);
    SF_CHECK_CLOSE(t, r.change, 1.0 / 4097.0, 1e-18);
    c.check_first = true;
    gs_toy_expect(t, gs_toy_run(t, 16, 1.0, c), 12, 4, true, 12);
    c.check_first = false;
    c.max_iterations = 9;
    gs_toy_expect(t, gs_toy_run(t, 16, 1.0, c), 9, 3, false, 9);
    /* MAX with V = 2 after every sweep: 2^-(k+1) <= 1e-3 at 9; e_k not measured */
    c = base;
    c.norm = SF_GS_NORM_MAX;
    c.velocity_scale = 2.0;
    c.check_interval = 1;
    c.check_first = true;
    r = gs_toy_run(t, 16, 1.0, c);
    gs_toy_expect(t, r, 9, 9, true, 10);
    SF_CHECK(t, r.change == 0.0);
    /* QUAD against QM16 with one contact of 1024 moving */
    c = base;
    c.tolerance = ldexp(1.0, -12);
    c.check_interval = 1;
    r = gs_toy_run(t, 1024, 0.0, c);
    gs_toy_expect(t, r, 7, 7, true, 12);
    SF_CHECK(t, r.max == ldexp(1.0, -7));
    c.norm = SF_GS_NORM_QM16;
    r = gs_toy_run(t, 1024, 0.0, c);
    gs_toy_expect(t, r, 8, 8, true, 13);
    SF_CHECK(t, r.max == ldexp(1.0, -8));
  }
  /* no contact: no sweep */
  const int none[2] = {0, 0}, one_phase[2] = {0, 1};
  const sf_gs_layout empty = {1, 1, one_phase, none};
  const sf_gs_kernel kernel = {NULL, gs_toy_sweep, gs_toy_residual};
  const sf_gs_control c = {.tolerance = 1e-3, .max_iterations = 10, .velocity_scale = 1.0};
  sf_gs_result r;
  sf_gs_run(&empty, &kernel, &c, NULL, &r);
  SF_CHECK(t, r.iterations == 0 && r.checks == 0 && r.converged && r.residual == 0.0);
}

int main(int argc, char **argv) {
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(disk_dropped_on_floor_stops),
      SF_TEST_ENTRY(disk_on_incline_slides_or_rolls),
      SF_TEST_ENTRY(head_on_impact_is_perfectly_inelastic),
      SF_TEST_ENTRY(local_solver_is_exact),
      SF_TEST_ENTRY(cell_list_equals_brute_force),
      SF_TEST_ENTRY(same_seed_same_hash),
      SF_TEST_ENTRY(restart_from_state_is_bit_identical),
      SF_TEST_ENTRY(contact_problem_replays),
      SF_TEST_ENTRY(relaxation_keeps_the_solution),
      SF_TEST_ENTRY(true_residual_is_the_distance_to_a_solution),
      SF_TEST_ENTRY(settled_column_stays_at_rest),
      SF_TEST_ENTRY(pile_has_a_repose_angle),
      SF_TEST_ENTRY(leaving_the_domain_is_a_numerical_failure),
      SF_TEST_ENTRY(gauss_seidel_loop_stops_by_its_rules),
  };
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
