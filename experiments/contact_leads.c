/* contact_leads.c — recorded contact problems of a discrete case, and the solver leads measured on
 * them before any of them enters the solver (docs/studies/2026-12-22-contact-true-residual.md).
 *
 *     contact_leads record CASE K1,K2,... PREFIX   the problems of steps K1+1, K2+1, ... after the
 *                                                 opening (packing from the cache, the case's own
 *                                                 stopping rule, one thread) to PREFIX-K.txt
 *     contact_leads curve FILE [SWEEPS]            plain NLGS from the warm start: true residual
 *                                                 (quad, max) and impulse change e_k against the
 *                                                 sweeps, and the cost of a residual evaluation
 *     contact_leads discharge CASE RES [KEY=VALUE...]  the discharge of the case from its cached
 *                                                 packing with the true-residual rule RES (0:
 *                                                 the case's rule; discharge_cap=N its cap):
 *                                                 Q, phi_mean, u_mean, sweeps
 *     contact_leads leads FILE TARGET [SWEEPS]     contact updates and time to the true residual
 *                                                 TARGET: plain sweeps; sweeps that skip contacts
 *                                                 whose impulse stayed zero; residual-driven
 *                                                 sweeping (every third sweep visits only the
 *                                                 contacts whose local residual is above the
 *                                                 mean)
 *
 * The leads are written here, outside the library, on copies of the problem: what helps enters
 * src/discrete/nlgs.c afterwards, what does not stays a measurement. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_silo.h"
#include "core/progress.h"
#include "replay.h"
#include "run/packing_cache.h"
#include "siloflow/case.h"
#include "siloflow/contact.h"
#include "siloflow/steady.h"

static void die(const char *what) {
  fprintf(stderr, "contact_leads: %s\n", what);
  exit(1);
}

static int record(const char *case_name, const char *steps_list, const char *prefix) {
  sf_case c;
  sf_silo *s = replay_case_silo(case_name, &c);
  sf_dem *world = sf_silo_world(s);
  char *list = strdup(steps_list);
  int done = 0;
  double t0 = sf_wall_time();
  for (char *tok = strtok(list, ","); tok; tok = strtok(NULL, ",")) {
    const int k = atoi(tok);
    sf_silo_step_info si;
    for (; done < k; done++) bench_step(s, &si);
    char path[4200];
    snprintf(path, sizeof path, "%s-%d.txt", prefix, k);
    sf_contact_problem_recorder rec = {.path = path};
    sf_dem_set_problem_observer(world, sf_contact_problem_record_once, &rec);
    bench_step(s, &si);
    done++;
    sf_dem_set_problem_observer(world, NULL, NULL);
    printf("%s: step %d, %d contacts, %d sweeps, e_k %.2e, true residual %.3e, %.0f s so far\n",
           path, k + 1, si.dem.contacts, si.dem.nlgs.iterations, si.dem.nlgs.residual,
           si.dem.nlgs.true_residual.quad, sf_wall_time() - t0);
    fflush(stdout);
  }
  free(list);
  sf_silo_destroy(&s);
  return 0;
}

/* Plain NLGS, `sweeps` more sweeps from the current iterate (warm start = the current impulses). */
static void more_sweeps(replay *r, int sweeps, sf_nlgs_stats *st) {
  /* sf_contact_solve applies the impulses it is given to the velocities it is given: hand it the
   * free velocities and the current impulses */
  const size_t nb = (size_t)r->p->nbodies;
  memcpy(r->p->vx, r->v0, nb * sizeof(double));
  memcpy(r->p->vy, r->v0 + nb, nb * sizeof(double));
  memcpy(r->p->w, r->v0 + 2 * nb, nb * sizeof(double));
  sf_nlgs_options o = sf_nlgs_default_options();
  o.tolerance = 0.0;
  o.max_iterations = sweeps;
  sf_contact_solve(r->p, &o, st);
}

static int curve(const char *path, int total) {
  replay r = replay_open(path);
  const int marks[] = {1,     3,     10,    30,    40,    60,    100,   125,  200,
                       250,   300,   500,   1000,  2000,  3000,  5000,  7500, 10000,
                       15000, 20000, 30000, 40000, 60000, 80000, 100000};
  printf("%s: %d contacts\nsweeps,quad,max,e_k,seconds\n", path, r.p->ncontacts);
  int done = 0;
  double t = 0.0;
  for (size_t m = 0; m < sizeof marks / sizeof marks[0] && marks[m] <= total; m++) {
    sf_nlgs_stats st;
    double t0 = sf_wall_time();
    more_sweeps(&r, marks[m] - done, &st);
    t += sf_wall_time() - t0;
    done = marks[m];
    printf("%d,%.4e,%.4e,%.4e,%.3f\n", done, st.true_residual.quad, st.true_residual.max,
           st.residual, t);
    fflush(stdout);
  }
  /* cost of one residual evaluation against one sweep */
  sf_contact_residual res;
  double t0 = sf_wall_time();
  for (int k = 0; k < 50; k++) sf_contact_problem_residual(r.p, SF_LOCAL_COULOMB, 1, &res);
  const double t_res = (sf_wall_time() - t0) / 50;
  sf_nlgs_stats st;
  t0 = sf_wall_time();
  more_sweeps(&r, 50, &st);
  const double t_sweep = (sf_wall_time() - t0) / 51; /* 50 sweeps and the final evaluation */
  printf("one residual evaluation %.3f ms, one sweep %.3f ms (ratio %.2f)\n", 1e3 * t_res,
         1e3 * t_sweep, t_res / t_sweep);
  replay_close(&r);
  return 0;
}

/* ---- The leads: sweeps written out here so that they can visit a subset of contacts ---- */

/* Exact local update of contact k; returns its squared local velocity change |W dr|^2. */
static double update(sf_contact_problem *p, sf_contact_local_fn local, int k) {
  sf_real un, ut;
  sf_contact_local_velocity(p, k, &un, &ut);
  sf_real rn, rt;
  local(un, ut, p->rn[k], p->rt[k], p->bias[k], p->mu[k], p->inv_wnn[k], p->inv_wtt[k], &rn, &rt);
  const double dn = rn - p->rn[k], dt = rt - p->rt[k];
  if (dn != 0.0 || dt != 0.0) sf_contact_apply_impulse(p, k, dn, dt);
  p->rn[k] = rn;
  p->rt[k] = rt;
  const double vn = dn / p->inv_wnn[k], vt = dt / p->inv_wtt[k];
  return vn * vn + vt * vt;
}

typedef enum { LEAD_PLAIN, LEAD_SKIP_ZERO, LEAD_RESIDUAL_DRIVEN } lead_kind;
static const char *const lead_names[] = {"plain sweeps", "skip contacts whose r stayed 0",
                                         "residual-driven (every 3rd sweep: r above the mean)"};

/* Sweeps of the given kind from the warm start until the true residual <= target (checked every
 * 10 full-sweep equivalents) or `cap` sweeps; returns contact updates, and the time. */
static long long run_lead(replay *r, lead_kind kind, double target, int cap, double *seconds,
                          double *reached, int *sweeps) {
  replay_set(r, NULL, NULL);
  sf_contact_problem *p = r->p;
  const int nc = p->ncontacts;
  const sf_contact_local_fn local = sf_contact_local_solver(SF_LOCAL_COULOMB);
  /* warm start and the Delassus diagonal, as the library does */
  sf_contact_residual res;
  sf_contact_problem_residual(p, SF_LOCAL_COULOMB, 1, &res); /* fills 1/W */
  for (int k = 0; k < nc; k++)
    if (p->rn[k] != 0.0 || p->rt[k] != 0.0) sf_contact_apply_impulse(p, k, p->rn[k], p->rt[k]);
  double *d2 = calloc((size_t)nc, sizeof(double));
  int *zero_run = calloc((size_t)nc, sizeof(int));
  long long updates = 0;
  double t0 = sf_wall_time(), next_check = 10.0 * nc;
  int s = 0;
  for (; s < cap; s++) {
    double mean = 0.0;
    if (kind == LEAD_RESIDUAL_DRIVEN && s % 3 == 2) {
      for (int k = 0; k < nc; k++) mean += d2[k];
      mean /= nc;
    }
    /* the stored order (top-down bands), serial */
    for (int k = 0; k < nc; k++) {
      if (kind == LEAD_SKIP_ZERO && zero_run[k] >= 4 && (s % 8) != 0) continue;
      if (kind == LEAD_RESIDUAL_DRIVEN && s % 3 == 2 && d2[k] <= mean) continue;
      d2[k] = update(p, local, k);
      updates++;
      if (kind == LEAD_SKIP_ZERO) zero_run[k] = p->rn[k] == 0.0 ? zero_run[k] + 1 : 0;
    }
    if ((double)updates >= next_check) {
      next_check += 10.0 * nc;
      sf_contact_problem_residual(p, SF_LOCAL_COULOMB, 1, &res);
      if (res.quad <= target) {
        s++;
        break;
      }
    }
  }
  *seconds = sf_wall_time() - t0;
  sf_contact_problem_residual(p, SF_LOCAL_COULOMB, 1, &res);
  *reached = res.quad;
  *sweeps = s;
  free(d2);
  free(zero_run);
  return updates;
}

static int leads(const char *path, double target, int cap) {
  replay r = replay_open(path);
  const int nc = r.p->ncontacts;
  int zero = 0;
  for (int k = 0; k < nc; k++) zero += r.rn0[k] == 0.0;
  printf("%s: %d contacts (%d with a zero warm-start impulse), target residual %.3g\n", path, nc,
         zero, target);
  for (int kind = 0; kind < 3; kind++) {
    double sec, reached;
    int sweeps;
    long long u = run_lead(&r, (lead_kind)kind, target, cap, &sec, &reached, &sweeps);
    printf("  %-52s %6d sweeps, %.4g sweep-equivalents of updates, %.3f s, residual %.3e%s\n",
           lead_names[kind], sweeps, (double)u / nc, sec, reached,
           reached <= target ? "" : " (not reached)");
    fflush(stdout);
  }
  /* the library's solver under the residual rule (checked every 10 sweeps), without and with its
   * skipping of contacts whose impulse stays 0 */
  for (int skip = 0; skip < 2; skip++) {
    replay_set(&r, NULL, NULL);
    sf_nlgs_options o = sf_nlgs_default_options();
    o.residual_tolerance = target;
    o.max_iterations = cap;
    o.skip_zero = skip;
    sf_nlgs_stats st;
    double t0 = sf_wall_time();
    sf_contact_solve(r.p, &o, &st);
    printf("  %-52s %6d sweeps, %.3f s, residual %.3e%s\n",
           skip ? "sf_contact_solve, residual rule, skip_zero" : "sf_contact_solve, residual rule",
           st.iterations, sf_wall_time() - t0, st.true_residual.quad,
           st.converged ? "" : " (not reached)");
  }
  replay_close(&r);
  return 0;
}

/* The discharge of CASE (with KEY=VALUE settings) from the packing deposited with the case's
 * own stopping rule (the cache's), then the true-residual rule RES (0: the case's rule) with the
 * case's cap: Q from the steady window (steady.h) of the outflow sampled every 20 steps, phi and
 * u on the outlet line averaged over the second half of the run, sweeps and residuals per step. */
static int discharge(const char *case_name, double res, int argc, char **argv) {
  sf_case c;
  sf_error err;
  if (sf_case_load(&c, case_name, &err) != SF_OK) die(err.message);
  int cap = 0; /* discharge_cap=N: the cap of the discharge only */
  for (int a = 0; a < argc; a++)
    if (!strncmp(argv[a], "discharge_cap=", 14))
      cap = atoi(argv[a] + 14);
    else if (sf_case_set(&c, argv[a], &err) != SF_OK)
      die(err.message);
  sf_silo_params p = sf_silo_params_from_case(&c);
  p.threads = 1;
  p.nlgs_residual = 0.0; /* the deposition of the cache */
  char cache[4096];
  const char *cache_dir = sf_packing_cache_dir(cache, sizeof cache, &err) == SF_OK ? cache : NULL;
  sf_silo *s = bench_open_silo(&p, cache_dir);
  if (res > 0.0) sf_dem_set_residual_rule(sf_silo_world(s), res, c.numerics.nlgs_residual_interval);
  if (cap > 0)
    sf_dem_set_numerics(sf_silo_world(s), p.theta, p.nlgs_tolerance, cap);
  else
    cap = c.numerics.nlgs_max_iterations;
  const int steps = c.numerics.steps, every = 20, bins = 20;
  const size_t nrows = (size_t)(steps / every) + 1;
  double *t = malloc(nrows * sizeof(double)), *out = malloc(nrows * sizeof(double));
  double *sample = malloc(4 * (size_t)bins * sizeof(double)), cov = 0.0, covu = 0.0, nsamp = 0.0;
  double sweeps = 0.0, quad_sum = 0.0, quad_max = 0.0;
  long capped = 0;
  size_t n = 0;
  t[n] = 0.0;
  out[n++] = 0.0;
  const double t0 = sf_wall_time();
  const clock_t c0 = clock();
  for (int k = 1; k <= steps; k++) {
    sf_silo_step_info si;
    bench_step(s, &si);
    sweeps += si.dem.nlgs.iterations;
    quad_sum += si.dem.nlgs.true_residual.quad;
    quad_max = fmax(quad_max, si.dem.nlgs.true_residual.quad);
    capped += !si.dem.nlgs.converged;
    if (2 * k > steps) {
      sf_silo_outlet_sample(s, bins, sample);
      for (int b = 0; b < bins; b++) {
        cov += sample[4 * b];
        covu += sample[4 * b + 1];
      }
      nsamp += bins;
    }
    if (k % every == 0) {
      t[n] = k * c.numerics.dt;
      out[n++] = sf_silo_get_counters(s)->mass_out;
    }
  }
  const double wall = sf_wall_time() - t0, cpu = (double)(clock() - c0) / CLOCKS_PER_SEC;
  sf_steady_options so = sf_steady_default_options();
  sf_steady_result sr;
  if (sf_steady_window(t, out, n, &so, &sr, &err) != SF_OK) die(err.message);
  printf(
      "discharge,%s,res=%.3g,cap=%d,steps=%d,Q=%.5g,Q_err=%.2g,window=%.3g-%.3g,phi_mean=%.4f,"
      "u_mean=%.4f,sweeps_per_step=%.1f,capped=%ld,mean_quad=%.3e,max_quad=%.3e,wall=%.1f,cpu=%."
      "1f\n",
      case_name, res, cap, steps, sr.found ? sr.rate : NAN, sr.found ? sr.rate_stderr : NAN,
      sr.t_start, sr.t_end, cov / nsamp, cov > 0.0 ? covu / cov : NAN, sweeps / steps, capped,
      quad_sum / steps, quad_max, wall, cpu);
  free(t);
  free(out);
  free(sample);
  sf_silo_destroy(&s);
  return 0;
}

int main(int argc, char **argv) {
  if (argc >= 4 && !strcmp(argv[1], "discharge"))
    return discharge(argv[2], atof(argv[3]), argc - 4, argv + 4);
  if (argc >= 5 && !strcmp(argv[1], "record")) return record(argv[2], argv[3], argv[4]);
  if (argc >= 3 && !strcmp(argv[1], "curve"))
    return curve(argv[2], argc > 3 ? atoi(argv[3]) : 10000);
  if (argc >= 4 && !strcmp(argv[1], "leads"))
    return leads(argv[2], atof(argv[3]), argc > 4 ? atoi(argv[4]) : 20000);
  fprintf(stderr,
          "usage: contact_leads record CASE K1,K2,... PREFIX | curve FILE [SWEEPS] | leads FILE "
          "TARGET [SWEEPS] | discharge CASE RES [KEY=VALUE...]\n");
  return 2;
}
