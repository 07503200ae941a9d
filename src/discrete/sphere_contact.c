/* sphere_contact.c — the 3D contact problem of spheres: exact local Signorini–Coulomb solve
 * (projection onto the friction cone in the local frame), the per-contact kernels of the
 * Gauss–Seidel loop and the solver (contact3d.h; the loop itself is gauss_seidel.c). */
#include <math.h>

#include "discrete/gauss_seidel.h"
#include "siloflow/assert.h"
#include "siloflow/contact3d.h"

sf_contact3_options sf_contact3_default_options(void) {
  sf_contact3_options o = {.tolerance = 1e-4,
                           .max_iterations = 1000,
                           .threads = 1,
                           .parallel_min_contacts = 4000,
                           .frictionless = false,
                           .residual_interval = 8};
  return o;
}

void sf_contact3_local(const sf_real u[3], const sf_real r0[3], sf_real bias, sf_real mu,
                       sf_real inv_wnn, sf_real inv_wtt, sf_real r[3]) {
  sf_real rn = r0[0] - (u[0] + bias) * inv_wnn;
  rn = rn > 0.0 ? rn : 0.0;
  sf_real t1 = r0[1] - u[1] * inv_wtt, t2 = r0[2] - u[2] * inv_wtt;
  const sf_real bound = mu * rn, m2 = t1 * t1 + t2 * t2;
  if (m2 > bound * bound) {
    const sf_real s = bound / sqrt(m2);
    t1 *= s;
    t2 *= s;
  }
  r[0] = rn;
  r[1] = t1;
  r[2] = t2;
}

void sf_contact3_tangents(const sf_real n[3], sf_real t1[3], sf_real t2[3]) {
  const sf_real sign = n[2] >= 0.0 ? 1.0 : -1.0;
  const sf_real a = -1.0 / (sign + n[2]);
  const sf_real b = n[0] * n[1] * a;
  t1[0] = 1.0 + sign * n[0] * n[0] * a;
  t1[1] = sign * b;
  t1[2] = -sign * n[0];
  t2[0] = b;
  t2[1] = sign + n[1] * n[1] * a;
  t2[2] = -n[1];
}

typedef struct kernel_ctx {
  sf_contact3_problem *p;
  bool frictionless;
} kernel_ctx;

/* The local relative velocity of contact k in its frame. */
static inline void local_velocity(const sf_contact3_problem *p, int k, sf_real u[3]) {
  const int i = p->body_i[k], j = p->body_j[k];
  const sf_real *F = p->frame + 9 * k;
  const sf_real *vi = p->v + 3 * i, *wi = p->w + 3 * i;
  sf_real dv[3] = {vi[0], vi[1], vi[2]};
  sf_real s[3] = {p->r[i] * wi[0], p->r[i] * wi[1], p->r[i] * wi[2]};
  if (j >= 0) {
    const sf_real *vj = p->v + 3 * j, *wj = p->w + 3 * j;
    for (int a = 0; a < 3; a++) {
      dv[a] -= vj[a];
      s[a] += p->r[j] * wj[a];
    }
  }
  /* u = dv - s x n */
  const sf_real rel[3] = {dv[0] - (s[1] * F[2] - s[2] * F[1]), dv[1] - (s[2] * F[0] - s[0] * F[2]),
                          dv[2] - (s[0] * F[1] - s[1] * F[0])};
  u[0] = rel[0] * F[0] + rel[1] * F[1] + rel[2] * F[2];
  u[1] = rel[0] * F[3] + rel[1] * F[4] + rel[2] * F[5];
  u[2] = rel[0] * F[6] + rel[1] * F[7] + rel[2] * F[8];
}

/* Adds the impulse d (local frame) of contact k to its bodies. With the right-handed frame,
 * n x P = d_t1 t2 - d_t2 t1, and both bodies turn by -r_b/I_b (n x P). */
static inline void apply_impulse(sf_contact3_problem *p, int k, const sf_real d[3]) {
  const int i = p->body_i[k], j = p->body_j[k];
  const sf_real *F = p->frame + 9 * k;
  sf_real P[3], nxP[3];
  for (int a = 0; a < 3; a++) {
    P[a] = d[0] * F[a] + d[1] * F[3 + a] + d[2] * F[6 + a];
    nxP[a] = d[1] * F[6 + a] - d[2] * F[3 + a];
  }
  sf_real *vi = p->v + 3 * i, *wi = p->w + 3 * i;
  const sf_real mi = p->inv_m[i], ci = -p->r[i] * p->inv_I[i];
  for (int a = 0; a < 3; a++) {
    vi[a] += mi * P[a];
    wi[a] += ci * nxP[a];
  }
  if (j >= 0) {
    sf_real *vj = p->v + 3 * j, *wj = p->w + 3 * j;
    const sf_real mj = p->inv_m[j], cj = -p->r[j] * p->inv_I[j];
    for (int a = 0; a < 3; a++) {
      vj[a] -= mj * P[a];
      wj[a] += cj * nxP[a];
    }
  }
}

static inline void resolve(const sf_contact3_problem *p, int k, bool frictionless, sf_real r1[3]) {
  sf_real u[3];
  local_velocity(p, k, u);
  sf_contact3_local(u, p->imp + 3 * k, p->bias[k], frictionless ? 0.0 : p->mu[k], p->inv_w[2 * k],
                    p->inv_w[2 * k + 1], r1);
}

static void sweep_kernel(void *ctx, int k0, int k1) {
  const kernel_ctx *c = ctx;
  sf_contact3_problem *p = c->p;
  for (int k = k0; k < k1; k++) {
    sf_real r1[3];
    resolve(p, k, c->frictionless, r1);
    sf_real *r0 = p->imp + 3 * k;
    const sf_real d[3] = {r1[0] - r0[0], r1[1] - r0[1], r1[2] - r0[2]};
    if (d[0] != 0.0 || d[1] != 0.0 || d[2] != 0.0) apply_impulse(p, k, d);
    r0[0] = r1[0];
    r0[1] = r1[1];
    r0[2] = r1[2];
  }
}

static double residual_kernel(const void *ctx, int k0, int k1) {
  const kernel_ctx *c = ctx;
  const sf_contact3_problem *p = c->p;
  double m = 0.0;
  for (int k = k0; k < k1; k++) {
    sf_real r1[3];
    resolve(p, k, c->frictionless, r1);
    const sf_real *r0 = p->imp + 3 * k;
    const sf_real dn = (r1[0] - r0[0]) / p->inv_w[2 * k];
    const sf_real d1 = (r1[1] - r0[1]) / p->inv_w[2 * k + 1];
    const sf_real d2 = (r1[2] - r0[2]) / p->inv_w[2 * k + 1];
    const double du = sqrt(dn * dn + d1 * d1 + d2 * d2);
    m = du > m ? du : m;
  }
  return m;
}

void sf_contact3_solve(sf_contact3_problem *p, const sf_contact3_options *opt,
                       sf_contact3_stats *stats) {
  const int nc = p->ncontacts;
  double V = p->velocity_scale;
  if (!(V > 0.0)) {
    double v2 = 0.0;
    for (int b = 0; b < p->nbodies; b++) {
      const sf_real *v = p->v + 3 * b;
      const double s = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
      v2 = s > v2 ? s : v2;
    }
    V = v2 > 0.0 ? sqrt(v2) : 1.0;
  }
  stats->velocity_scale = V;
  /* Delassus diagonal, then the warm start (serial, in contact order) */
  for (int k = 0; k < nc; k++) {
    const int i = p->body_i[k], j = p->body_j[k];
    sf_real wnn = p->inv_m[i], wtt = p->inv_m[i] + p->r[i] * p->r[i] * p->inv_I[i];
    if (j >= 0) {
      wnn += p->inv_m[j];
      wtt += p->inv_m[j] + p->r[j] * p->r[j] * p->inv_I[j];
    }
    SF_ASSERT(wnn > 0.0 && wtt > 0.0);
    p->inv_w[2 * k] = 1.0 / wnn;
    p->inv_w[2 * k + 1] = 1.0 / wtt;
  }
  for (int k = 0; k < nc; k++) {
    const sf_real *r0 = p->imp + 3 * k;
    if (r0[0] != 0.0 || r0[1] != 0.0 || r0[2] != 0.0) apply_impulse(p, k, r0);
  }
  kernel_ctx ctx = {.p = p, .frictionless = opt->frictionless};
  const sf_gs_layout layout = {p->nphases, p->ngroups, p->phase_start, p->group_start};
  const sf_gs_kernel kernel = {&ctx, sweep_kernel, residual_kernel};
  const sf_gs_control control = {
      .tolerance = opt->tolerance,
      .max_iterations = opt->max_iterations,
      .threads = opt->threads,
      .parallel = nc >= opt->parallel_min_contacts,
      .velocity_scale = V,
      .check_interval = opt->residual_interval >= 1 ? opt->residual_interval : 8};
  sf_gs_result res;
  sf_gs_run(&layout, &kernel, &control, p->partial, &res);
  stats->iterations = res.iterations;
  stats->residual = res.residual;
  stats->converged = res.converged;
}
