/* contact_newton.c — two leads for the contact solver measured on recorded problems of the
 * reference silo, against plain Gauss–Seidel in the same run
 * (docs/studies/2026-12-22-contact-newton.md).
 *
 *     contact_newton record CASE K1,K2,... PREFIX
 *         the problems of steps K1+1, K2+1, ... after the opening (packing from the cache, the
 *         case's own stopping rule, one thread) to PREFIX-K.txt, and the abscissa of every
 *         contact point (m, in the problem's contact order) to PREFIX-K.x
 *     contact_newton newton FILE [PRE [SIGMA [STEPS [INNER [POST [GS [MU]]]]]]]
 *         PRE library NLGS sweeps from the warm start (default 30; -1: from zero impulses), then at
 * most STEPS (default 40) proximal-point regularised semismooth Newton steps with a sparse direct
 * solve (UMFPACK), INNER (default 1) per proximal centre, and POST (default 0) NLGS sweeps after
 * each centre; per step the active set, the size and cost of the factorisation and the true
 * residual; the times to the true residual 1e-4 and 1e-5, and (GS = 1, the default) the library's
 * NLGS to the same residuals in the same run; MU (default 1) scales every friction coefficient (0:
 * the frictionless problem, on which the earlier Newton with GMRES converged: a check of the method
 * without friction) contact_newton blocks FILE [TARGET] two-subdomain block Gauss–Seidel (contacts
 * split at the median abscissa of FILE.x, one thread per half, the other half frozen in each block
 * sweep) against serial Gauss–Seidel in the same loop and the library's NLGS at 1 and 2 threads
 * (bands), to the true residual TARGET (default 1e-4)
 *
 * The Newton step. With u = W r + q the local velocities (W = H M^-1 H^T the Delassus operator,
 * q: the free velocities) and rho = 1/W_cc (the diagonal of the contact's 2x2 block), the
 * Alart–Curnier / natural-map function of every contact is
 *     tau_n = r_n - rho_n (u_n + b),  tau_t = r_t - rho_t u_t,
 *     F = r - P(tau),  P(tau) = (max(0, tau_n), clamp(tau_t, -mu max(0, tau_n), mu max(0, tau_n)))
 * (Alart & Curnier 1991; Acary, Brémond & Huber 2018). F = 0 exactly at a Signorini–Coulomb
 * solution, and P(tau) is the exact local solution of the NLGS, so that sum |W_c F_c|^2 is the
 * numerator of the library's true residual (quad, contact.h). The proximal point method
 * (Rockafellar) replaces W by W + eta I and q by q - eta r^k (r^k the centre): the regularised
 * operator is positive definite where W is singular (the hyperstatic sticking network), and its
 * solution is the original one when r^k is. INNER semismooth Newton steps are taken per proximal
 * subproblem, the first from its centre, where the two functions agree: the generalised Jacobian
 * J = I - D + D rho (W + eta I), D = dP/dtau per contact (open: 0; sticking: I; sliding with
 * s = sign tau_t: [[1, 0], [mu s, 0]]) gives, in velocity units,
 *     open:     d = -r
 *     sticking: rows n, t of (W + eta I) d = -F / rho
 *     sliding:  row n of (W + eta I) d = -F_n / rho_n,  r_t + d_t = mu s (r_n + d_n)
 * The known parts of d (open, and the sliding d_t in terms of d_n) are substituted, which leaves
 * one unknown per sliding contact and two per sticking one: a sparse, non-symmetric system (the
 * sliding columns), assembled from the 2x2 blocks H_cb M_b^-1 H_eb^T of the contacts c, e that
 * share a body b and factorised by UMFPACK at every step (the program checks the solve through
 * the body velocities). A backtracking line search (Armijo, halving, at most 12 times) on the
 * subproblem's phi = sum |W_c F_c|^2 damps the step (a failed search ends the subproblem);
 * eta = SIGMA (default 1e-2) times the mean W_nn, fixed.
 *
 * The block Gauss–Seidel. The contacts of each half keep their stored order (top-down bands).
 * A block sweep copies the body velocities to each half, sweeps each half on its own copy (one
 * thread each, the other half's impulses frozen: a Jacobi coupling across the cut), then adds
 * the two halves' velocity changes, v = v_A + v_B - v_0, the same bits whatever the schedule. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <suitesparse/umfpack.h>

#include "bench_silo.h"
#include "core/progress.h"
#include "replay.h"
#include "run/packing_cache.h"
#include "siloflow/case.h"
#include "siloflow/contact.h"
#include "siloflow/discrete.h"

static void die(const char *what) {
  fprintf(stderr, "contact_newton: %s\n", what);
  exit(1);
}

static void *xcalloc(size_t n, size_t size) {
  void *p = calloc(n ? n : 1, size);
  if (!p) die("out of memory");
  return p;
}

/* ---- record: the problem and its contact abscissae ---------------------------------------- */

typedef struct recorder {
  char path[4200];
  sf_dem *world;
  bool armed;
} recorder;

static sf_status record_with_abscissae(const sf_contact_problem *p, void *user, sf_error *err) {
  recorder *rec = user;
  if (!rec->armed) return SF_OK;
  rec->armed = false;
  char txt[4300], xs[4300];
  snprintf(txt, sizeof txt, "%s.txt", rec->path);
  snprintf(xs, sizeof xs, "%s.x", rec->path);
  sf_status s = sf_contact_problem_write(p, txt, err);
  if (s != SF_OK) return s;
  const sf_dem_bodies b = sf_dem_get_bodies(rec->world);
  FILE *f = fopen(xs, "w");
  if (!f) return sf_error_set(err, SF_ERR_IO, "cannot write '%s'", xs);
  for (int k = 0; k < p->ncontacts; k++) {
    const int i = p->body_i[k];
    fprintf(f, "%.9g\n", b.x[i] - p->r[i] * p->nx[k]); /* the contact point on disk i */
  }
  return fclose(f) == 0 ? SF_OK : sf_error_set(err, SF_ERR_IO, "error writing '%s'", xs);
}

static int record(const char *case_name, const char *steps_list, const char *prefix) {
  sf_case c;
  sf_silo *s = replay_case_silo(case_name, &c);
  recorder rec = {.world = sf_silo_world(s)};
  sf_dem_set_problem_observer(rec.world, record_with_abscissae, &rec);
  char *list = strdup(steps_list);
  int done = 0;
  for (char *tok = strtok(list, ","); tok; tok = strtok(NULL, ",")) {
    sf_silo_step_info si;
    for (const int k = atoi(tok); done < k; done++) bench_step(s, &si);
    snprintf(rec.path, sizeof rec.path, "%s-%d", prefix, done);
    rec.armed = true;
    bench_step(s, &si);
    done++;
    printf("%s.txt: step %d, %d contacts, true residual %.3e after %d sweeps\n", rec.path, done,
           si.dem.contacts, si.dem.nlgs.true_residual.quad, si.dem.nlgs.iterations);
    fflush(stdout);
  }
  free(list);
  sf_silo_destroy(&s);
  return 0;
}

/* The library's NLGS from the warm start to the true residual `target` (checked every 10
 * sweeps), `threads` threads: sweeps and wall time. */
static double nlgs_to(replay *r, double target, int threads, int cap, sf_nlgs_stats *st) {
  replay_set(r, NULL, NULL);
  sf_nlgs_options o = sf_nlgs_default_options();
  o.residual_tolerance = target;
  o.max_iterations = cap;
  o.threads = threads;
  const double t0 = sf_wall_time();
  sf_contact_solve(r->p, &o, st);
  return sf_wall_time() - t0;
}

/* ---- the proximal-point semismooth Newton -------------------------------------------------- */

enum { OPEN, STICK, SLIDE };

typedef struct newton {
  replay *rp;
  int nc, nb;
  double *wnn, *wtt;              /* Delassus diagonal */
  double *rn, *rt, *trn, *trt;    /* iterate, trial */
  double *cn, *ct;                /* centre of the proximal subproblem */
  double *fn, *ft;                /* F at the iterate */
  double *dn, *dt;                /* direction */
  double *kn, *kt;                /* known part of the direction */
  int *state, *sgn, *col;         /* per contact: state, sliding sign, first unknown (or -1) */
  int *body_start, *body_contact; /* contacts of each body (CSR) */
  double *zero;                   /* 3 nb zeros: velocities of W d */
  int *ti, *tj, *ap, *ai;         /* triplets and the compressed columns */
  double *tx, *ax, *rhs, *x;
} newton;

static newton newton_create(replay *rp) {
  sf_contact_problem *p = rp->p;
  newton s = {.rp = rp, .nc = rp->nc, .nb = rp->nb};
  const size_t nc = (size_t)s.nc, nb = (size_t)s.nb;
  double **arrays[] = {&s.wnn, &s.wtt, &s.rn, &s.rt, &s.trn, &s.trt, &s.cn,  &s.ct,
                       &s.fn,  &s.ft,  &s.dn, &s.dt, &s.kn,  &s.kt,  &s.rhs, &s.x};
  for (size_t a = 0; a < sizeof arrays / sizeof *arrays; a++)
    *arrays[a] = xcalloc(2 * nc, sizeof(double));
  s.state = xcalloc(nc, sizeof(int));
  s.sgn = xcalloc(nc, sizeof(int));
  s.col = xcalloc(nc, sizeof(int));
  s.zero = xcalloc(3 * nb, sizeof(double));
  s.body_start = xcalloc(nb + 1, sizeof(int));
  s.body_contact = xcalloc(2 * nc, sizeof(int));
  replay_set(rp, NULL, NULL);
  replay_residual(rp); /* fills the library's 1/W_nn, 1/W_tt */
  for (int k = 0; k < s.nc; k++) {
    s.wnn[k] = 1.0 / p->inv_wnn[k];
    s.wtt[k] = 1.0 / p->inv_wtt[k];
    s.body_start[p->body_i[k] + 1]++;
    if (p->body_j[k] >= 0) s.body_start[p->body_j[k] + 1]++;
  }
  size_t pairs = 0;
  for (int b = 0; b < s.nb; b++) {
    const size_t m = (size_t)s.body_start[b + 1];
    pairs += m * m;
    s.body_start[b + 1] += s.body_start[b];
  }
  int *fill = xcalloc(nb, sizeof(int));
  for (int k = 0; k < s.nc; k++) {
    const int i = p->body_i[k], j = p->body_j[k];
    s.body_contact[s.body_start[i] + fill[i]++] = k;
    if (j >= 0) s.body_contact[s.body_start[j] + fill[j]++] = k;
  }
  free(fill);
  const size_t nz = 4 * pairs + 2 * nc; /* every 2x2 block of a shared body, and eta */
  s.ti = xcalloc(nz, sizeof(int));
  s.tj = xcalloc(nz, sizeof(int));
  s.tx = xcalloc(nz, sizeof(double));
  s.ai = xcalloc(nz, sizeof(int));
  s.ax = xcalloc(nz, sizeof(double));
  s.ap = xcalloc(2 * nc + 1, sizeof(int));
  return s;
}

static void newton_destroy(newton *s) {
  void *all[] = {s->cn,  s->ct, s->wnn,   s->wtt, s->rn,  s->rt,         s->trn,
                 s->trt, s->fn, s->ft,    s->dn,  s->dt,  s->kn,         s->kt,
                 s->rhs, s->x,  s->state, s->sgn, s->col, s->zero,       s->ti,
                 s->tj,  s->tx, s->ai,    s->ax,  s->ap,  s->body_start, s->body_contact};
  for (size_t a = 0; a < sizeof all / sizeof *all; a++) free(all[a]);
}

/* F of the proximal subproblem (W + eta I, q - eta c) at (rn, rt) (centre c = (s->cn, s->ct); eta =
 * 0: the problem itself), the contacts' states, and phi = sum |W_c F_c|^2. */
static double evaluate(newton *s, const double *rn, const double *rt, double eta, bool classify) {
  sf_contact_problem *p = s->rp->p;
  replay_set(s->rp, rn, rt);
  for (int k = 0; k < s->nc; k++)
    if (rn[k] != 0.0 || rt[k] != 0.0) sf_contact_apply_impulse(p, k, rn[k], rt[k]);
  double phi = 0.0;
  for (int k = 0; k < s->nc; k++) {
    sf_real un, ut;
    sf_contact_local_velocity(p, k, &un, &ut);
    un += eta * (rn[k] - s->cn[k]);
    ut += eta * (rt[k] - s->ct[k]);
    const double tn = rn[k] - (un + p->bias[k]) * p->inv_wnn[k], tt = rt[k] - ut * p->inv_wtt[k];
    const double pn = tn > 0.0 ? tn : 0.0, bound = p->mu[k] * pn;
    const double pt = tt > bound ? bound : (tt < -bound ? -bound : tt);
    s->fn[k] = rn[k] - pn;
    s->ft[k] = rt[k] - pt;
    phi +=
        s->wnn[k] * s->wnn[k] * s->fn[k] * s->fn[k] + s->wtt[k] * s->wtt[k] * s->ft[k] * s->ft[k];
    if (classify) {
      s->state[k] = tn <= 0.0 ? OPEN : (fabs(tt) < bound ? STICK : SLIDE);
      s->sgn[k] = tt >= 0.0 ? 1 : -1;
    }
  }
  return phi;
}

/* The 2x2 block H_cb M_b^-1 H_eb^T of contacts c and e on body b: B[a][a'], a = n, t. */
static void block(const sf_contact_problem *p, int c, int e, int b, double B[2][2]) {
  double Hc[2][3], He[2][3];
  const int ks[2] = {c, e};
  double(*H[2])[3] = {Hc, He};
  for (int q = 0; q < 2; q++) {
    const int k = ks[q];
    const double sg = p->body_i[k] == b ? 1.0 : -1.0, nx = p->nx[k], ny = p->ny[k];
    H[q][0][0] = sg * nx, H[q][0][1] = sg * ny, H[q][0][2] = 0.0;
    H[q][1][0] = -sg * ny, H[q][1][1] = sg * nx, H[q][1][2] = -p->r[b];
  }
  const double m[3] = {p->inv_m[b], p->inv_m[b], p->inv_I[b]};
  for (int a = 0; a < 2; a++)
    for (int a2 = 0; a2 < 2; a2++)
      B[a][a2] =
          Hc[a][0] * m[0] * He[a2][0] + Hc[a][1] * m[1] * He[a2][1] + Hc[a][2] * m[2] * He[a2][2];
}

typedef struct step_info {
  int open, stick, slide, unknowns;
  long nnz;
  double lu_nnz, t_factor, t_symbolic; /* t_factor: compression, symbolic, numeric, solve */
  double check; /* |(W + eta I) d + F / rho| / |F / rho| over the equations: the solve's error */
  int status;
} step_info;

/* The Newton direction (dn, dt) of the proximal subproblem centred at the iterate. */
static void direction(newton *s, double eta, step_info *info) {
  sf_contact_problem *p = s->rp->p;
  const int nc = s->nc;
  int n = 0;
  info->open = info->stick = info->slide = 0;
  for (int k = 0; k < nc; k++) {
    s->kn[k] = s->kt[k] = 0.0;
    s->col[k] = -1;
    if (s->state[k] == OPEN) {
      s->kn[k] = -s->rn[k], s->kt[k] = -s->rt[k], info->open++;
    } else if (s->state[k] == SLIDE) {
      s->kt[k] = p->mu[k] * s->sgn[k] * s->rn[k] - s->rt[k];
      s->col[k] = n++, info->slide++;
    } else {
      s->col[k] = n, n += 2, info->stick++;
    }
  }
  info->unknowns = n;
  /* W times the known part, through the body velocities: velocities of the impulses k from 0 */
  sf_contact_problem q = *p;
  const size_t nb = (size_t)s->nb;
  q.vx = s->zero, q.vy = s->zero + nb, q.w = s->zero + 2 * nb;
  memset(s->zero, 0, 3 * nb * sizeof(double));
  for (int k = 0; k < nc; k++)
    if (s->kn[k] != 0.0 || s->kt[k] != 0.0) sf_contact_apply_impulse(&q, k, s->kn[k], s->kt[k]);
  for (int k = 0; k < nc; k++) {
    if (s->col[k] < 0) continue;
    sf_real wn, wt;
    sf_contact_local_velocity(&q, k, &wn, &wt);
    s->rhs[s->col[k]] = -s->fn[k] * s->wnn[k] - wn;
    if (s->state[k] == STICK) s->rhs[s->col[k] + 1] = -s->ft[k] * s->wtt[k] - wt;
  }
  /* triplets: blocks of the contacts sharing a body, the sliding columns folded, and eta */
  long nz = 0;
  for (int b = 0; b < s->nb; b++)
    for (int x = s->body_start[b]; x < s->body_start[b + 1]; x++) {
      const int c = s->body_contact[x];
      if (s->col[c] < 0) continue;
      for (int y = s->body_start[b]; y < s->body_start[b + 1]; y++) {
        const int e = s->body_contact[y];
        if (s->col[e] < 0) continue;
        double B[2][2];
        block(p, c, e, b, B);
        const int rows = s->state[c] == STICK ? 2 : 1;
        for (int a = 0; a < rows; a++) {
          if (s->state[e] == STICK) {
            for (int a2 = 0; a2 < 2; a2++)
              s->ti[nz] = s->col[c] + a, s->tj[nz] = s->col[e] + a2, s->tx[nz++] = B[a][a2];
          } else {
            s->ti[nz] = s->col[c] + a, s->tj[nz] = s->col[e];
            s->tx[nz++] = B[a][0] + p->mu[e] * s->sgn[e] * B[a][1];
          }
        }
      }
    }
  for (int c = 0; c < n; c++) s->ti[nz] = c, s->tj[nz] = c, s->tx[nz++] = eta;
  info->nnz = nz;
  const double t0 = sf_wall_time();
  info->status =
      umfpack_di_triplet_to_col(n, n, (int)nz, s->ti, s->tj, s->tx, s->ap, s->ai, s->ax, NULL);
  void *sym = NULL, *num = NULL;
  double info_u[UMFPACK_INFO];
  if (info->status == UMFPACK_OK)
    info->status = umfpack_di_symbolic(n, n, s->ap, s->ai, s->ax, &sym, NULL, info_u);
  info->t_symbolic = sf_wall_time() - t0;
  if (info->status == UMFPACK_OK)
    info->status = umfpack_di_numeric(s->ap, s->ai, s->ax, sym, &num, NULL, info_u);
  info->lu_nnz = info_u[UMFPACK_LNZ] + info_u[UMFPACK_UNZ];
  if (info->status == UMFPACK_OK)
    info->status =
        umfpack_di_solve(UMFPACK_A, s->ap, s->ai, s->ax, s->x, s->rhs, num, NULL, info_u);
  umfpack_di_free_symbolic(&sym);
  umfpack_di_free_numeric(&num);
  info->t_factor = sf_wall_time() - t0;
  for (int k = 0; k < nc; k++) {
    s->dn[k] = s->kn[k], s->dt[k] = s->kt[k];
    if (s->state[k] == STICK) {
      s->dn[k] = s->x[s->col[k]], s->dt[k] = s->x[s->col[k] + 1];
    } else if (s->state[k] == SLIDE) {
      s->dn[k] = s->x[s->col[k]];
      s->dt[k] += p->mu[k] * s->sgn[k] * s->dn[k];
    }
  }
  /* check: the rows of (W + eta I) d = -F / rho, W d through the body velocities */
  memset(s->zero, 0, 3 * nb * sizeof(double));
  for (int k = 0; k < nc; k++)
    if (s->dn[k] != 0.0 || s->dt[k] != 0.0) sf_contact_apply_impulse(&q, k, s->dn[k], s->dt[k]);
  double err2 = 0.0, ref2 = 0.0;
  for (int k = 0; k < nc; k++) {
    if (s->col[k] < 0) continue;
    sf_real wn, wt;
    sf_contact_local_velocity(&q, k, &wn, &wt);
    const double en = wn + eta * s->dn[k] + s->fn[k] * s->wnn[k];
    err2 += en * en, ref2 += s->fn[k] * s->wnn[k] * s->fn[k] * s->wnn[k];
    if (s->state[k] == STICK) {
      const double et = wt + eta * s->dt[k] + s->ft[k] * s->wtt[k];
      err2 += et * et, ref2 += s->ft[k] * s->wtt[k] * s->ft[k] * s->wtt[k];
    }
  }
  info->check = ref2 > 0.0 ? sqrt(err2 / ref2) : 0.0;
}

/* Times at which the true residual first met 1e-4 and 1e-5 (negative: not met). */
typedef struct milestones {
  double t4, t5;
  int it4, it5;
} milestones;

static void note(milestones *m, double quad, double t, int it) {
  if (quad <= 1e-4 && m->t4 < 0.0) m->t4 = t, m->it4 = it;
  if (quad <= 1e-5 && m->t5 < 0.0) m->t5 = t, m->it5 = it;
}

/* The iterate (s->rn, s->rt) improved by `sweeps` NLGS sweeps of the library. */
static void sweeps_from(newton *s, int sweeps) {
  replay_set(s->rp, s->rn, s->rt);
  sf_nlgs_options o = sf_nlgs_default_options();
  o.tolerance = 0.0;
  o.max_iterations = sweeps;
  sf_nlgs_stats st;
  sf_contact_solve(s->rp->p, &o, &st);
  memcpy(s->rn, s->rp->p->rn, (size_t)s->nc * sizeof(double));
  memcpy(s->rt, s->rp->p->rt, (size_t)s->nc * sizeof(double));
}

typedef struct newton_settings {
  int pre;            /* NLGS sweeps from the warm start */
  double sigma;       /* eta / mean W_nn at the start */
  int factorisations; /* at most this many Newton steps */
  int inner;          /* Newton steps per proximal centre */
  int post;           /* NLGS sweeps after each proximal subproblem */
  bool gs;            /* the NLGS to 1e-4 and 1e-5 for comparison */
  double mu_scale;    /* every friction coefficient times this (0: the frictionless problem) */
} newton_settings;

static int newton_run(const char *path, const newton_settings *set) {
  replay rp = replay_open(path);
  sf_real *mu = (sf_real *)rp.p->mu; /* the file's own array, which it allocated writable */
  for (int k = 0; k < rp.nc; k++) mu[k] *= set->mu_scale;
  newton s = newton_create(&rp);
  double wmean = 0.0;
  for (int k = 0; k < s.nc; k++) wmean += s.wnn[k];
  wmean /= s.nc;
  printf(
      "%s: %d contacts, %d bodies; %d sweeps, then proximal Newton (eta = %.3g mean W_nn, %d "
      "step%s per centre, %d sweeps after each centre)\n",
      path, s.nc, s.nb, set->pre, set->sigma, set->inner, set->inner > 1 ? "s" : "", set->post);
  milestones m = {-1.0, -1.0, 0, 0};
  const double t0 = sf_wall_time();
  memcpy(s.rn, rp.rn0, (size_t)s.nc * sizeof(double));
  memcpy(s.rt, rp.rt0, (size_t)s.nc * sizeof(double));
  if (set->pre < 0) /* a cold start: every impulse 0 */
    memset(s.rn, 0, (size_t)s.nc * sizeof(double)), memset(s.rt, 0, (size_t)s.nc * sizeof(double));
  if (set->pre > 0) sweeps_from(&s, set->pre);
  memcpy(rp.p->rn, s.rn, (size_t)s.nc * sizeof(double));
  memcpy(rp.p->rt, s.rt, (size_t)s.nc * sizeof(double));
  sf_contact_residual res = replay_residual(&rp);
  note(&m, res.quad, sf_wall_time() - t0, 0);
  printf("  after %d sweeps: quad %.3e, %.3f s\n", set->pre, res.quad, sf_wall_time() - t0);
  printf(
      "  step,open,stick,slide,unknowns,nnz,lu_nnz,direct_s,symbolic_s,solve_error,alpha,eta/W,"
      "quad,max,seconds\n");
  double eta = set->sigma * wmean;
  int it = 0;
  while (it < set->factorisations && res.quad > 1e-5) {
    memcpy(s.cn, s.rn, (size_t)s.nc * sizeof(double)); /* a new centre */
    memcpy(s.ct, s.rt, (size_t)s.nc * sizeof(double));
    for (int inner = 0; inner < set->inner && it < set->factorisations; inner++) {
      double phi = evaluate(&s, s.rn, s.rt, eta, true);
      step_info info;
      direction(&s, eta, &info);
      it++;
      if (info.status != UMFPACK_OK) {
        printf("  UMFPACK status %d at step %d\n", info.status, it);
        it = set->factorisations;
        break;
      }
      double alpha = 1.0;
      int halvings = 0;
      for (; halvings <= 12; halvings++, alpha *= 0.5) {
        for (int k = 0; k < s.nc; k++)
          s.trn[k] = s.rn[k] + alpha * s.dn[k], s.trt[k] = s.rt[k] + alpha * s.dt[k];
        if (evaluate(&s, s.trn, s.trt, eta, false) <= (1.0 - 1e-4 * alpha) * phi) break;
      }
      const bool accepted = halvings <= 12;
      if (accepted) {
        memcpy(s.rn, s.trn, (size_t)s.nc * sizeof(double));
        memcpy(s.rt, s.trt, (size_t)s.nc * sizeof(double));
      }
      memcpy(rp.p->rn, s.rn, (size_t)s.nc * sizeof(double));
      memcpy(rp.p->rt, s.rt, (size_t)s.nc * sizeof(double));
      res = replay_residual(&rp);
      const double t = sf_wall_time() - t0;
      note(&m, res.quad, t, it);
      printf("  %d,%d,%d,%d,%d,%ld,%.3g,%.3f,%.3f,%.1e,%.3g,%.3g,%.3e,%.3e,%.3f\n", it, info.open,
             info.stick, info.slide, info.unknowns, info.nnz, info.lu_nnz, info.t_factor,
             info.t_symbolic, info.check, accepted ? alpha : 0.0, eta / wmean, res.quad, res.max,
             t);
      fflush(stdout);
      if (!accepted) break;
    }
    if (set->post > 0) {
      sweeps_from(&s, set->post);
      memcpy(rp.p->rn, s.rn, (size_t)s.nc * sizeof(double));
      memcpy(rp.p->rt, s.rt, (size_t)s.nc * sizeof(double));
      res = replay_residual(&rp);
      const double t = sf_wall_time() - t0;
      note(&m, res.quad, t, it);
      printf("  +%d sweeps: quad %.3e, max %.3e, %.3f s\n", set->post, res.quad, res.max, t);
    }
  }
  printf("  newton: to 1e-4 %s (%d Newton steps, %.3f s), to 1e-5 %s (%d steps, %.3f s)\n",
         m.t4 >= 0 ? "reached" : "NOT reached", m.it4, m.t4, m.t5 >= 0 ? "reached" : "NOT reached",
         m.it5, m.t5);
  const double targets[2] = {1e-4, 1e-5};
  for (int q = 0; q < 2 && set->gs; q++) {
    sf_nlgs_stats st;
    const double t = nlgs_to(&rp, targets[q], 1, 60000, &st);
    printf("  nlgs (library, 1 thread) to %.0e: %d sweeps, %.3f s, quad %.3e%s\n", targets[q],
           st.iterations, t, st.true_residual.quad, st.converged ? "" : " (cap)");
    fflush(stdout);
  }
  newton_destroy(&s);
  replay_close(&rp);
  return 0;
}

/* ---- two-subdomain block Gauss–Seidel ------------------------------------------------------ */

/* One exact local update of contact k on the velocities of q. */
static inline void gs_update(sf_contact_problem *q, int k) {
  sf_real un, ut;
  sf_contact_local_velocity(q, k, &un, &ut);
  const sf_real rn0 = q->rn[k], rt0 = q->rt[k];
  sf_real n = rn0 - (un + q->bias[k]) * q->inv_wnn[k];
  n = n > 0.0 ? n : 0.0;
  sf_real t = rt0 - ut * q->inv_wtt[k];
  const sf_real bound = q->mu[k] * n;
  t = t > bound ? bound : (t < -bound ? -bound : t);
  if (n != rn0 || t != rt0) sf_contact_apply_impulse(q, k, n - rn0, t - rt0);
  q->rn[k] = n;
  q->rt[k] = t;
}

static double *read_abscissae(const char *path, int nc) {
  char xs[4300];
  snprintf(xs, sizeof xs, "%.*s.x", (int)(strlen(path) - 4), path); /* FILE.txt -> FILE.x */
  FILE *f = fopen(xs, "r");
  if (!f) die("no abscissa file (contact_newton record writes it beside the problem)");
  double *x = xcalloc((size_t)nc, sizeof(double));
  for (int k = 0; k < nc; k++)
    if (fscanf(f, "%lf", &x[k]) != 1) die("short abscissa file");
  fclose(f);
  return x;
}

static int cmp_double(const void *a, const void *b) {
  const double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

/* Block sweeps (halves = 2, one thread each) or plain serial sweeps in the same loop (halves =
 * 1) from the warm start until the true residual <= target (checked every 10 sweeps). */
static double block_run(replay *rp, const int *half, int halves, double target, int cap,
                        int *sweeps, double *reached) {
  replay_set(rp, NULL, NULL);
  sf_contact_problem *p = rp->p;
  const int nc = rp->nc, nb = rp->nb;
  sf_contact_residual res = replay_residual(rp); /* warm start applied, 1/W filled */
  int *list = xcalloc((size_t)nc, sizeof(int)), start[3] = {0, 0, 0};
  for (int h = 0; h < halves; h++) {
    start[h + 1] = start[h];
    for (int k = 0; k < nc; k++)
      if (halves == 1 || half[k] == h) list[start[h + 1]++] = k;
  }
  double *copy[2], *v0 = xcalloc(3 * (size_t)nb, sizeof(double));
  sf_contact_problem view[2] = {*p, *p};
  for (int h = 0; h < 2; h++) {
    copy[h] = xcalloc(3 * (size_t)nb, sizeof(double));
    view[h].vx = copy[h], view[h].vy = copy[h] + nb, view[h].w = copy[h] + 2 * nb;
  }
  const size_t bytes = (size_t)nb * sizeof(double);
  const double t0 = sf_wall_time();
  int s = 0;
  while (s < cap) {
    if (halves == 1) {
      for (int x = 0; x < nc; x++) gs_update(p, list[x]);
    } else {
      memcpy(v0, p->vx, bytes), memcpy(v0 + nb, p->vy, bytes), memcpy(v0 + 2 * nb, p->w, bytes);
#pragma omp parallel num_threads(2)
      {
        const int h = omp_get_thread_num();
        memcpy(copy[h], v0, 3 * bytes);
        for (int x = start[h]; x < start[h + 1]; x++) gs_update(&view[h], list[x]);
#pragma omp barrier
#pragma omp for schedule(static)
        for (int b = 0; b < nb; b++) {
          p->vx[b] = copy[0][b] + copy[1][b] - v0[b];
          p->vy[b] = copy[0][nb + b] + copy[1][nb + b] - v0[nb + b];
          p->w[b] = copy[0][2 * nb + b] + copy[1][2 * nb + b] - v0[2 * nb + b];
        }
      }
    }
    s++;
    if (s % 10 == 0) {
      sf_contact_problem_residual(p, SF_LOCAL_COULOMB, 1, &res);
      if (res.quad <= target) break;
    }
  }
  const double t = sf_wall_time() - t0;
  *sweeps = s;
  *reached = res.quad;
  free(list);
  free(v0);
  free(copy[0]);
  free(copy[1]);
  return t;
}

static int blocks(const char *path, double target) {
  replay rp = replay_open(path);
  const int nc = rp.nc;
  double *x = read_abscissae(path, nc), *sorted = xcalloc((size_t)nc, sizeof(double));
  memcpy(sorted, x, (size_t)nc * sizeof(double));
  qsort(sorted, (size_t)nc, sizeof(double), cmp_double);
  const double cut = sorted[nc / 2];
  int *half = xcalloc((size_t)nc, sizeof(int)), across = 0;
  for (int k = 0; k < nc; k++) half[k] = x[k] >= cut;
  {                                                  /* bodies that carry contacts of both halves */
    int *side = xcalloc((size_t)rp.nb, sizeof(int)); /* bit 0: a contact in half 0, bit 1: in 1 */
    for (int k = 0; k < nc; k++) {
      side[rp.p->body_i[k]] |= 1 << half[k];
      if (rp.p->body_j[k] >= 0) side[rp.p->body_j[k]] |= 1 << half[k];
    }
    for (int b = 0; b < rp.nb; b++) across += side[b] == 3;
    free(side);
  }
  printf("%s: %d contacts, cut at x = %.4g m, %d bodies with contacts on both sides, target %.0e\n",
         path, nc, cut, across, target);
  const int cap = 40000;
  for (int halves = 1; halves <= 2; halves++) {
    int sweeps;
    double reached;
    const double t = block_run(&rp, half, halves, target, cap, &sweeps, &reached);
    printf("  %-44s %6d sweeps, %.3f s, quad %.3e%s\n",
           halves == 1 ? "serial GS, same loop (1 thread)" : "two-subdomain block GS (2 threads)",
           sweeps, t, reached, reached <= target ? "" : " (cap)");
    fflush(stdout);
  }
  for (int threads = 1; threads <= 2; threads++) {
    sf_nlgs_stats st;
    const double t = nlgs_to(&rp, target, threads, cap, &st);
    printf("  library NLGS, bands, %d thread%s %19s %6d sweeps, %.3f s, quad %.3e%s\n", threads,
           threads > 1 ? "s" : "", "", st.iterations, t, st.true_residual.quad,
           st.converged ? "" : " (cap)");
    fflush(stdout);
  }
  free(x);
  free(sorted);
  free(half);
  replay_close(&rp);
  return 0;
}

int main(int argc, char **argv) {
  if (argc >= 5 && !strcmp(argv[1], "record")) return record(argv[2], argv[3], argv[4]);
  if (argc >= 3 && !strcmp(argv[1], "newton")) {
    const newton_settings set = {.pre = argc > 3 ? atoi(argv[3]) : 30,
                                 .sigma = argc > 4 ? atof(argv[4]) : 1e-2,
                                 .factorisations = argc > 5 ? atoi(argv[5]) : 40,
                                 .inner = argc > 6 ? atoi(argv[6]) : 1,
                                 .post = argc > 7 ? atoi(argv[7]) : 0,
                                 .gs = argc > 8 ? atoi(argv[8]) != 0 : true,
                                 .mu_scale = argc > 9 ? atof(argv[9]) : 1.0};
    return newton_run(argv[2], &set);
  }
  if (argc >= 3 && !strcmp(argv[1], "blocks"))
    return blocks(argv[2], argc > 3 ? atof(argv[3]) : 1e-4);
  fprintf(stderr,
          "usage: contact_newton record CASE K1,K2,... PREFIX | newton FILE [PRE [SIGMA [STEPS "
          "[INNER [POST [GS [MU]]]]]]] | blocks FILE [TARGET]\n");
  return 2;
}
