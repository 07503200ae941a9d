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
 * Sweep order: phase by phase; the groups of a phase in parallel (OpenMP loop), each group
 * sequentially in its stored order. Groups of one phase share no disk (walls are fixed and
 * carry no velocity), so their updates commute: the result has the same bits for any
 * thread count. The convergence sums are accumulated per group and then added in group
 * order, again independent of the thread count.
 *
 * Relaxation (projected SOR, LMGC90's RELAX): each local update uses omega / W instead of 1 / W
 * (contact.h); same fixed points for any omega > 0, omega = 1 is plain NLGS. */
#include <math.h>
#include <string.h>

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
                       .relaxation = 1.0};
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

/* One contact's Gauss–Seidel update; returns |dr| and adds |r| to *rsum. Always inlined, so
 * that a constant `local` (the sweep below passes the Coulomb solver directly) is inlined too
 * instead of being called through a pointer for every contact. */
static inline __attribute__((always_inline)) sf_real update_contact(sf_contact_problem *p, int k,
                                                                    sf_contact_local_fn local,
                                                                    sf_real omega, sf_real *rsum) {
  const int i = p->body_i[k], j = p->body_j[k];
  const sf_real nx = p->nx[k], ny = p->ny[k];
  sf_real dvx = p->vx[i], dvy = p->vy[i], spin = p->r[i] * p->w[i];
  if (j >= 0) {
    dvx -= p->vx[j];
    dvy -= p->vy[j];
    spin += p->r[j] * p->w[j];
  }
  const sf_real un = dvx * nx + dvy * ny;
  const sf_real ut = -dvx * ny + dvy * nx - spin;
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

void sf_contact_solve(sf_contact_problem *p, const sf_nlgs_options *opt, sf_nlgs_stats *stats) {
  const sf_contact_local_fn local = sf_contact_local_solver(opt->law);
  const bool coulomb = local == local_coulomb;
  const int nc = p->ncontacts;
  const sf_real omega = opt->relaxation > 0.0 ? opt->relaxation : 1.0;
  SF_ASSERT(omega < 2.0);
  stats->iterations = 0;
  stats->residual = 0.0;
  stats->converged = true;
  if (nc == 0) return;

  /* Delassus diagonal, then the warm start (serial, in contact order). */
  for (int k = 0; k < nc; k++) {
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
  for (int k = 0; k < nc; k++)
    if (p->rn[k] != 0.0 || p->rt[k] != 0.0) apply_impulse(p, k, p->rn[k], p->rt[k]);

  const int ngroups = p->ngroups;
  sf_real *dsum = p->partial, *rsum = p->partial + ngroups;
  const int threads = opt->threads > 1 ? opt->threads : 1;
  int iterations = 0;
  sf_real residual = 0.0;
  bool done = false;

#pragma omp parallel num_threads(threads) if (threads > 1 && nc >= opt->parallel_min_contacts)
  {
    while (!done) {
      for (int ph = 0; ph < p->nphases; ph++) {
#pragma omp for schedule(static)
        for (int g = p->phase_start[ph]; g < p->phase_start[ph + 1]; g++) {
          sf_real d = 0.0, r = 0.0;
          if (coulomb)
            for (int k = p->group_start[g]; k < p->group_start[g + 1]; k++)
              d += update_contact(p, k, local_coulomb, omega, &r);
          else
            for (int k = p->group_start[g]; k < p->group_start[g + 1]; k++)
              d += update_contact(p, k, local, omega, &r);
          dsum[g] = d;
          rsum[g] = r;
        }
      }
#pragma omp single
      {
        sf_real d = 0.0, r = 0.0;
        for (int g = 0; g < ngroups; g++) {
          d += dsum[g];
          r += rsum[g];
        }
        iterations++;
        residual = r > 0.0 ? d / r : 0.0;
        if (residual <= opt->tolerance || iterations >= opt->max_iterations) done = true;
      }
    }
  }
  stats->iterations = iterations;
  stats->residual = residual;
  stats->converged = residual <= opt->tolerance;
}
