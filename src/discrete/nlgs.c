/* nlgs.c — non-linear Gauss–Seidel for the frictional contact problem of contact.h.
 *
 * Local problem of contact c, all other impulses frozen (Jean 1999, "The non-smooth contact
 * dynamics method"; Siconos' fc2d local solvers). With the contact's own impulse removed,
 * the local velocity is u = u_free + W r with W = diag(W_nn, W_tt) for disks, so the 2D
 * Signorini–Coulomb problem decouples and has the closed-form solution
 *
 *     r_n = max(0, -(u_n,free + b) / W_nn)                       (normal projection)
 *     r_t = clamp(-u_t,free / W_tt, -mu r_n, +mu r_n)            (projection on the cone)
 *
 * which satisfies both laws exactly: if the clamp is inactive u_t = 0 (sticking), else
 * r_t = -mu r_n sign(u_t,free) and u_t has the sign of u_t,free (sliding).
 *
 * The global loop (sweep order, threads, stopping rules) is the one of the 3D spheres,
 * sf_gs_run of gauss_seidel.c: phase by phase, the groups of a phase in parallel, each group
 * sequentially in its stored order. Groups of one phase share no disk (walls are fixed and
 * carry no velocity), so their updates commute: the result has the same bits for any thread
 * count. This file gives it the kernel: the sweep of a group (returning the group's impulse
 * sums of the change e_k) and the read-only true residual of a group (contact.h).
 *
 * Relaxation (projected SOR, LMGC90's RELAX): each local update uses omega / W instead of 1 / W
 * (contact.h); same fixed points for any omega > 0, omega = 1 is plain NLGS. */
#include <math.h>
#include <string.h>

#include "discrete/gauss_seidel.h"
#include "siloflow/assert.h"
#include "siloflow/contact.h"

static void local_coulomb(sf_real un, sf_real ut, sf_real rn0, sf_real rt0, sf_real bias,
                          sf_real mu, sf_real inv_wnn, sf_real inv_wtt, sf_real *rn, sf_real *rt) {
  sf_real n = rn0 - (un + bias) * inv_wnn;
  n = n > 0.0 ? n : 0.0;
  sf_real t = rt0 - ut * inv_wtt;
  sf_real bound = mu * n;
  if (t > bound) t = bound;
  if (t < -bound) t = -bound;
  *rn = n;
  *rt = t;
}

static void local_frictionless(sf_real un, sf_real ut, sf_real rn0, sf_real rt0, sf_real bias,
                               sf_real mu, sf_real inv_wnn, sf_real inv_wtt, sf_real *rn,
                               sf_real *rt) {
  (void)ut;
  (void)rt0;
  (void)mu;
  (void)inv_wtt;
  sf_real n = rn0 - (un + bias) * inv_wnn;
  *rn = n > 0.0 ? n : 0.0;
  *rt = 0.0;
}

sf_contact_local_fn sf_contact_local_solver(sf_contact_law law) {
  switch (law) {
    case SF_LOCAL_FRICTIONLESS:
      return local_frictionless;
    case SF_LOCAL_COULOMB:
    default:
      return local_coulomb;
  }
}

sf_nlgs_options sf_nlgs_default_options(void) {
  sf_nlgs_options o = {.tolerance = 1e-4,
                       .max_iterations = 1000,
                       .threads = 1,
                       .law = SF_LOCAL_COULOMB,
                       .parallel_min_contacts = 4000,
                       .relaxation = 1.0,
                       .residual_tolerance = 0.0,
                       .residual_interval = 10,
                       .residual_norm = SF_RESIDUAL_QUAD,
                       .skip_zero = false};
  return o;
}

int sf_contact_colour(int ncontacts, const int *body_i, const int *body_j, int nbodies,
                      unsigned long long *used, int *colour) {
  memset(used, 0, (size_t)nbodies * sizeof *used);
  int ncolours = 0;
  for (int k = 0; k < ncontacts; k++) {
    int i = body_i[k], j = body_j[k];
    SF_ASSERT(i >= 0 && i < nbodies && j < nbodies);
    unsigned long long mask = used[i] | (j >= 0 ? used[j] : 0ULL);
    if (mask == ~0ULL) return -1;
    int c = 0;
    while (mask & (1ULL << c)) c++;
    colour[k] = c;
    used[i] |= 1ULL << c;
    if (j >= 0) used[j] |= 1ULL << c;
    if (c + 1 > ncolours) ncolours = c + 1;
  }
  return ncolours;
}

/* Adds impulse (dn, dt) of contact k to its bodies' velocities. */
static inline void apply_impulse(sf_contact_problem *p, int k, sf_real dn, sf_real dt) {
  const sf_real nx = p->nx[k], ny = p->ny[k];
  const sf_real px = dn * nx - dt * ny, py = dn * ny + dt * nx; /* r = dn n + dt t */
  const int i = p->body_i[k], j = p->body_j[k];
  p->vx[i] += p->inv_m[i] * px;
  p->vy[i] += p->inv_m[i] * py;
  p->w[i] -= p->r[i] * dt * p->inv_I[i];
  if (j >= 0) {
    p->vx[j] -= p->inv_m[j] * px;
    p->vy[j] -= p->inv_m[j] * py;
    p->w[j] -= p->r[j] * dt * p->inv_I[j];
  }
}

/* The local relative velocity (u_n, u_t) of contact k at the current body velocities. */
static inline __attribute__((always_inline)) void local_velocity(const sf_contact_problem *p, int k,
                                                                 sf_real *un, sf_real *ut) {
  const int i = p->body_i[k], j = p->body_j[k];
  const sf_real nx = p->nx[k], ny = p->ny[k];
  sf_real dvx = p->vx[i], dvy = p->vy[i], spin = p->r[i] * p->w[i];
  if (j >= 0) {
    dvx -= p->vx[j];
    dvy -= p->vy[j];
    spin += p->r[j] * p->w[j];
  }
  *un = dvx * nx + dvy * ny;
  *ut = -dvx * ny + dvy * nx - spin;
}

/* One contact's Gauss–Seidel update; returns |dr| and adds |r| to *rsum. Always inlined, so
 * that a constant `local` (the sweep below passes the Coulomb solver directly) is inlined too
 * instead of being called through a pointer for every contact. */
static inline __attribute__((always_inline)) sf_real update_contact(sf_contact_problem *p, int k,
                                                                    sf_contact_local_fn local,
                                                                    sf_real omega, sf_real *rsum) {
  sf_real un, ut;
  local_velocity(p, k, &un, &ut);
  const sf_real rn0 = p->rn[k], rt0 = p->rt[k];
  sf_real rn1, rt1;
  /* omega = 1: omega * x == x exactly, so plain NLGS keeps its bits */
  local(un, ut, rn0, rt0, p->bias[k], p->mu[k], omega * p->inv_wnn[k], omega * p->inv_wtt[k], &rn1,
        &rt1);
  const sf_real dn = rn1 - rn0, dt = rt1 - rt0;
  if (dn != 0.0 || dt != 0.0) apply_impulse(p, k, dn, dt);
  p->rn[k] = rn1;
  p->rt[k] = rt1;
  *rsum += fabs(rn1) + fabs(rt1);
  return fabs(dn) + fabs(dt);
}

/* The local residual of contact k at the current iterate, nothing updated (contact.h): the
 * velocity change |W_kk (r' - r)|^2 that the exact local solution r' would make, returned, and
 * the contact's velocity scale max(|W_kk r|^2, |W_kk r'|^2) in *scale2. */
static inline __attribute__((always_inline)) sf_real contact_residual(const sf_contact_problem *p,
                                                                      int k,
                                                                      sf_contact_local_fn local,
                                                                      sf_real *scale2) {
  sf_real un, ut;
  local_velocity(p, k, &un, &ut);
  const sf_real rn0 = p->rn[k], rt0 = p->rt[k];
  const sf_real wnn = 1.0 / p->inv_wnn[k], wtt = 1.0 / p->inv_wtt[k];
  sf_real rn1, rt1;
  local(un, ut, rn0, rt0, p->bias[k], p->mu[k], p->inv_wnn[k], p->inv_wtt[k], &rn1, &rt1);
  const sf_real vn = wnn * (rn1 - rn0), vt = wtt * (rt1 - rt0);
  const sf_real s0 = wnn * wnn * rn0 * rn0 + wtt * wtt * rt0 * rt0;
  const sf_real s1 = wnn * wnn * rn1 * rn1 + wtt * wtt * rt1 * rt1;
  *scale2 = s0 > s1 ? s0 : s1;
  return vn * vn + vt * vt;
}

void sf_contact_local_velocity(const sf_contact_problem *p, int k, sf_real *un, sf_real *ut) {
  local_velocity(p, k, un, ut);
}

void sf_contact_apply_impulse(sf_contact_problem *p, int k, sf_real dn, sf_real dt) {
  apply_impulse(p, k, dn, dt);
}

/* Delassus diagonal 1/W_nn, 1/W_tt of every contact (serial, in contact order). */
static void delassus_diagonal(sf_contact_problem *p) {
  for (int k = 0; k < p->ncontacts; k++) {
    const int i = p->body_i[k], j = p->body_j[k];
    sf_real wnn = p->inv_m[i], wtt = p->inv_m[i] + p->r[i] * p->r[i] * p->inv_I[i];
    if (j >= 0) {
      wnn += p->inv_m[j];
      wtt += p->inv_m[j] + p->r[j] * p->r[j] * p->inv_I[j];
    }
    SF_ASSERT(wnn > 0.0 && wtt > 0.0);
    p->inv_wnn[k] = 1.0 / wnn;
    p->inv_wtt[k] = 1.0 / wtt;
  }
}

/* The kernel of the global loop (gauss_seidel.h). */
typedef struct nlgs_kernel {
  sf_contact_problem *p;
  sf_contact_local_fn local;
  sf_real omega;
  unsigned char *zero_run; /* skip_zero: the run of zero impulses per contact, or NULL */
} nlgs_kernel;

/* The contacts [k0, k1) in order with the local solver `local` (a constant where inlined). */
static inline __attribute__((always_inline)) double sweep_group(const nlgs_kernel *x, int k0,
                                                                int k1, sf_contact_local_fn local,
                                                                double *size) {
  /* copies: a store to the velocities could alias x->omega, which would be read again */
  sf_contact_problem *p = x->p;
  const sf_real omega = x->omega;
  sf_real d = 0.0, r = 0.0;
  for (int k = k0; k < k1; k++) d += update_contact(p, k, local, omega, &r);
  *size = r; /* not returned beside d as a pair: the two sums would be packed in one vector kept
              * in memory across the loop (measured 1 % slower) */
  return d;
}

static double sweep_coulomb(void *ctx, int sweep, int k0, int k1, double *size) {
  (void)sweep;
  return sweep_group(ctx, k0, k1, local_coulomb, size);
}

static double sweep_any(void *ctx, int sweep, int k0, int k1, double *size) {
  (void)sweep;
  const nlgs_kernel *x = ctx;
  return sweep_group(x, k0, k1, x->local, size);
}

/* skip_zero: a contact whose impulse came out 0 in its last 4 updates is updated only every
 * 8th sweep. */
static double sweep_skipping_zeros(void *ctx, int sweep, int k0, int k1, double *size) {
  const nlgs_kernel *x = ctx;
  sf_contact_problem *p = x->p;
  unsigned char *zero_run = x->zero_run;
  const sf_contact_local_fn local = x->local;
  const sf_real omega = x->omega;
  const bool coulomb = local == local_coulomb, all = sweep % 8 == 0;
  sf_real d = 0.0, r = 0.0;
  for (int k = k0; k < k1; k++) {
    if (zero_run[k] >= 4 && !all) continue;
    d += coulomb ? update_contact(p, k, local_coulomb, omega, &r)
                 : update_contact(p, k, local, omega, &r);
    zero_run[k] = p->rn[k] != 0.0 ? 0 : zero_run[k] < 255 ? zero_run[k] + 1 : 255;
  }
  *size = r;
  return d;
}

/* The true residual's sums over the contacts [k0, k1), nothing written (contact.h). */
static inline __attribute__((always_inline)) sf_gs_residual_sums residual_group(
    const nlgs_kernel *x, int k0, int k1, sf_contact_local_fn local) {
  sf_real d = 0.0, s = 0.0, m = 0.0;
  for (int k = k0; k < k1; k++) {
    sf_real s2;
    const sf_real d2 = contact_residual(x->p, k, local, &s2);
    d += d2;
    s += s2;
    if (d2 > m) m = d2;
  }
  return (sf_gs_residual_sums){d, s, m};
}

static sf_gs_residual_sums residual_coulomb(const void *ctx, int k0, int k1) {
  return residual_group(ctx, k0, k1, local_coulomb);
}

static sf_gs_residual_sums residual_any(const void *ctx, int k0, int k1) {
  const nlgs_kernel *x = ctx;
  return residual_group(x, k0, k1, x->local);
}

static sf_gs_layout problem_layout(const sf_contact_problem *p) {
  return (sf_gs_layout){p->nphases, p->ngroups, p->phase_start, p->group_start};
}

bool sf_contact_residual_met(const sf_contact_residual *r, double tolerance,
                             sf_residual_norm norm) {
  if (norm == SF_RESIDUAL_QM16) return r->quad <= tolerance && r->max <= 16.0 * tolerance;
  return r->quad <= tolerance;
}

void sf_contact_problem_residual(sf_contact_problem *p, sf_contact_law law, int threads,
                                 sf_contact_residual *out) {
  const sf_contact_local_fn local = sf_contact_local_solver(law);
  out->quad = out->max = 0.0;
  if (p->ncontacts == 0) return;
  delassus_diagonal(p);
  nlgs_kernel ctx = {.p = p, .local = local, .omega = 1.0, .zero_run = NULL};
  const sf_gs_layout layout = problem_layout(p);
  const sf_gs_kernel kernel = {&ctx, NULL,
                               local == local_coulomb ? residual_coulomb : residual_any};
  const sf_gs_control control = {.norm = SF_GS_NORM_QUAD,
                                 .threads = threads,
                                 .parallel = true,
                                 .velocity_scale = 1.0,
                                 .check_interval = 1};
  sf_gs_result res;
  sf_gs_residual(&layout, &kernel, &control, p->partial, &res);
  out->quad = res.residual;
  out->max = res.max;
}

void sf_contact_solve(sf_contact_problem *p, const sf_nlgs_options *opt, sf_nlgs_stats *stats) {
  const sf_contact_local_fn local = sf_contact_local_solver(opt->law);
  const bool coulomb = local == local_coulomb;
  const int nc = p->ncontacts;
  const sf_real omega = opt->relaxation > 0.0 ? opt->relaxation : 1.0;
  SF_ASSERT(omega < 2.0);
  /* the true residual as the stopping rule (every `every` sweeps), or the impulse change */
  const bool by_residual = opt->residual_tolerance > 0.0;
  stats->iterations = 0;
  stats->residual = 0.0;
  stats->converged = true;
  stats->true_residual = (sf_contact_residual){0.0, 0.0};
  stats->residual_checks = 0;
  if (nc == 0) return;

  /* Delassus diagonal, then the warm start (serial, in contact order). */
  delassus_diagonal(p);
  for (int k = 0; k < nc; k++)
    if (p->rn[k] != 0.0 || p->rt[k] != 0.0) apply_impulse(p, k, p->rn[k], p->rt[k]);

  /* skipping contacts whose impulse stays 0: only under the residual rule, which looks at all */
  unsigned char *zero_run = by_residual && opt->skip_zero ? p->zero_run : NULL;
  if (zero_run) memset(zero_run, 0, (size_t)nc);
  nlgs_kernel ctx = {.p = p, .local = local, .omega = omega, .zero_run = zero_run};
  const sf_gs_layout layout = problem_layout(p);
  const sf_gs_kernel kernel = {&ctx,
                               zero_run  ? sweep_skipping_zeros
                               : coulomb ? sweep_coulomb
                                         : sweep_any,
                               coulomb ? residual_coulomb : residual_any};
  const sf_gs_control control = {
      .rule = by_residual ? SF_GS_STOP_RESIDUAL : SF_GS_STOP_CHANGE,
      .norm = opt->residual_norm == SF_RESIDUAL_QM16 ? SF_GS_NORM_QM16 : SF_GS_NORM_QUAD,
      .tolerance = by_residual ? opt->residual_tolerance : opt->tolerance,
      .max_iterations = opt->max_iterations > 1 ? opt->max_iterations : 1,
      .threads = opt->threads,
      .parallel = nc >= opt->parallel_min_contacts,
      .velocity_scale = 1.0, /* the quad norms carry their own scale */
      .check_interval = opt->residual_interval > 0 ? opt->residual_interval : 1,
      .check_first = false,
      .measure_change = true};
  sf_gs_result res;
  sf_gs_run(&layout, &kernel, &control, p->partial, &res);
  stats->iterations = res.iterations;
  stats->residual = res.change;
  stats->converged = res.converged;
  stats->true_residual = (sf_contact_residual){res.residual, res.max};
  stats->residual_checks = res.checks;
}
