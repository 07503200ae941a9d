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
  sf_real *c;  /* CONTACT_WORDS per contact, below */
  sf_real *vw; /* 6 per body: v, omega */
} kernel_ctx;

/* The record of contact k in the solver's scratch, in the order the sweep reads it: the frame,
 * the impulse, the bias, mu, the inverse Delassus entries and, per body, the radius, 1/m and
 * the spin coefficient -r/I (0 for a wall). One contiguous record per contact and the
 * velocities and spins of a body side by side: a contact update reads three cache-line runs
 * instead of seven contact arrays and five arrays per body. */
enum {
  C_F = 0,     /* n, t1, t2 */
  C_IMP = 9,   /* r_n, r_t1, r_t2 */
  C_BIAS = 12, /* b */
  C_MU,        /* mu (0: frictionless) */
  C_INV_WNN,   /* 1/W_nn */
  C_INV_WTT,   /* 1/W_tt */
  C_RI,        /* r_i */
  C_MI,        /* 1/m_i */
  C_CI,        /* -r_i/I_i */
  C_RJ,        /* r_j */
  C_MJ,        /* 1/m_j */
  C_CJ,        /* -r_j/I_j */
  CONTACT_WORDS = SF_CONTACT3_CONTACT_WORK
};
_Static_assert(C_CJ < CONTACT_WORDS, "the contact record fits its scratch");
_Static_assert(SF_CONTACT3_BODY_WORK == 6, "a body is v and omega");

/* The local relative velocity of the contact record c in its frame. */
static inline void local_velocity(const sf_real *restrict c, const sf_real *restrict vw, int i,
                                  int j, sf_real u[3]) {
  const sf_real *F = c + C_F, *bi = vw + 6 * i;
  const sf_real ri = c[C_RI];
  sf_real dv[3] = {bi[0], bi[1], bi[2]};
  sf_real s[3] = {ri * bi[3], ri * bi[4], ri * bi[5]};
  if (j >= 0) {
    const sf_real *bj = vw + 6 * j, rj = c[C_RJ];
    for (int a = 0; a < 3; a++) {
      dv[a] -= bj[a];
      s[a] += rj * bj[3 + a];
    }
  }
  /* u = dv - s x n */
  const sf_real rel[3] = {dv[0] - (s[1] * F[2] - s[2] * F[1]), dv[1] - (s[2] * F[0] - s[0] * F[2]),
                          dv[2] - (s[0] * F[1] - s[1] * F[0])};
  u[0] = rel[0] * F[0] + rel[1] * F[1] + rel[2] * F[2];
  u[1] = rel[0] * F[3] + rel[1] * F[4] + rel[2] * F[5];
  u[2] = rel[0] * F[6] + rel[1] * F[7] + rel[2] * F[8];
}

/* Adds the impulse d (local frame) of the contact record c to its bodies. With the
 * right-handed frame, n x P = d_t1 t2 - d_t2 t1, and both bodies turn by -r_b/I_b (n x P). */
static inline void apply_impulse(const sf_real *restrict c, sf_real *restrict vw, int i, int j,
                                 const sf_real d[3]) {
  const sf_real *F = c + C_F;
  sf_real P[3], nxP[3];
  for (int a = 0; a < 3; a++) {
    P[a] = d[0] * F[a] + d[1] * F[3 + a] + d[2] * F[6 + a];
    nxP[a] = d[1] * F[6 + a] - d[2] * F[3 + a];
  }
  sf_real *bi = vw + 6 * i;
  const sf_real mi = c[C_MI], ci = c[C_CI];
  for (int a = 0; a < 3; a++) {
    bi[a] += mi * P[a];
    bi[3 + a] += ci * nxP[a];
  }
  if (j >= 0) {
    sf_real *bj = vw + 6 * j;
    const sf_real mj = c[C_MJ], cj = c[C_CJ];
    for (int a = 0; a < 3; a++) {
      bj[a] -= mj * P[a];
      bj[3 + a] += cj * nxP[a];
    }
  }
}

static inline void resolve(const sf_real *restrict c, const sf_real *restrict vw, int i, int j,
                           sf_real r1[3]) {
  sf_real u[3];
  local_velocity(c, vw, i, j, u);
  sf_contact3_local(u, c + C_IMP, c[C_BIAS], c[C_MU], c[C_INV_WNN], c[C_INV_WTT], r1);
}

static double sweep_kernel(void *ctx, int sweep, int k0, int k1, double *size) {
  (void)sweep;
  (void)size; /* the impulse change is not measured in 3D */
  const kernel_ctx *x = ctx;
  const int *bi = x->p->body_i, *bj = x->p->body_j;
  sf_real *vw = x->vw;
  for (int k = k0; k < k1; k++) {
    sf_real *c = x->c + CONTACT_WORDS * (size_t)k, r1[3];
    const int i = bi[k], j = bj[k];
    resolve(c, vw, i, j, r1);
    sf_real *r0 = c + C_IMP;
    const sf_real d[3] = {r1[0] - r0[0], r1[1] - r0[1], r1[2] - r0[2]};
    if (d[0] != 0.0 || d[1] != 0.0 || d[2] != 0.0) apply_impulse(c, vw, i, j, d);
    r0[0] = r1[0];
    r0[1] = r1[1];
    r0[2] = r1[2];
  }
  return 0.0;
}

/* The largest |W (r^loc - r)|^2 of the contacts [k0, k1) (the MAX norm of gauss_seidel.h). */
static sf_gs_residual_sums residual_kernel(const void *ctx, int k0, int k1) {
  const kernel_ctx *x = ctx;
  const int *bi = x->p->body_i, *bj = x->p->body_j;
  double m = 0.0;
  for (int k = k0; k < k1; k++) {
    const sf_real *c = x->c + CONTACT_WORDS * (size_t)k, *r0 = c + C_IMP;
    sf_real r1[3];
    resolve(c, x->vw, bi[k], bj[k], r1);
    const sf_real dn = (r1[0] - r0[0]) / c[C_INV_WNN];
    const sf_real d1 = (r1[1] - r0[1]) / c[C_INV_WTT];
    const sf_real d2 = (r1[2] - r0[2]) / c[C_INV_WTT];
    const double du2 = dn * dn + d1 * d1 + d2 * d2;
    m = du2 > m ? du2 : m;
  }
  return (sf_gs_residual_sums){0.0, 0.0, m};
}

/* Fills the contact records and the bodies' velocity-spin pairs from the problem. */
static void pack(const sf_contact3_problem *p, bool frictionless, sf_real *work, sf_real *vw) {
  for (int b = 0; b < p->nbodies; b++)
    for (int a = 0; a < 3; a++) {
      vw[6 * b + a] = p->v[3 * b + a];
      vw[6 * b + 3 + a] = p->w[3 * b + a];
    }
  for (int k = 0; k < p->ncontacts; k++) {
    sf_real *c = work + CONTACT_WORDS * (size_t)k;
    const int i = p->body_i[k], j = p->body_j[k];
    for (int a = 0; a < 9; a++) c[C_F + a] = p->frame[9 * k + a];
    for (int a = 0; a < 3; a++) c[C_IMP + a] = p->imp[3 * k + a];
    c[C_BIAS] = p->bias[k];
    c[C_MU] = frictionless ? 0.0 : p->mu[k];
    sf_real wnn = p->inv_m[i], wtt = p->inv_m[i] + p->r[i] * p->r[i] * p->inv_I[i];
    c[C_RI] = p->r[i];
    c[C_MI] = p->inv_m[i];
    c[C_CI] = -p->r[i] * p->inv_I[i];
    c[C_RJ] = c[C_MJ] = c[C_CJ] = 0.0;
    if (j >= 0) {
      wnn += p->inv_m[j];
      wtt += p->inv_m[j] + p->r[j] * p->r[j] * p->inv_I[j];
      c[C_RJ] = p->r[j];
      c[C_MJ] = p->inv_m[j];
      c[C_CJ] = -p->r[j] * p->inv_I[j];
    }
    SF_ASSERT(wnn > 0.0 && wtt > 0.0);
    c[C_INV_WNN] = 1.0 / wnn;
    c[C_INV_WTT] = 1.0 / wtt;
  }
}

/* Writes the velocities, spins and impulses back into the problem. */
static void unpack(sf_contact3_problem *p, const sf_real *work, const sf_real *vw) {
  for (int b = 0; b < p->nbodies; b++)
    for (int a = 0; a < 3; a++) {
      p->v[3 * b + a] = vw[6 * b + a];
      p->w[3 * b + a] = vw[6 * b + 3 + a];
    }
  for (int k = 0; k < p->ncontacts; k++)
    for (int a = 0; a < 3; a++) p->imp[3 * k + a] = work[CONTACT_WORDS * (size_t)k + C_IMP + a];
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
  /* the records, then the warm start (serial, in contact order) */
  pack(p, opt->frictionless, p->work, p->body_work);
  for (int k = 0; k < nc; k++) {
    const sf_real *c = p->work + CONTACT_WORDS * (size_t)k, *r0 = c + C_IMP;
    if (r0[0] != 0.0 || r0[1] != 0.0 || r0[2] != 0.0)
      apply_impulse(c, p->body_work, p->body_i[k], p->body_j[k], r0);
  }
  kernel_ctx ctx = {.p = p, .c = p->work, .vw = p->body_work};
  const sf_gs_layout layout = {p->nphases, p->ngroups, p->phase_start, p->group_start};
  const sf_gs_kernel kernel = {&ctx, sweep_kernel, residual_kernel};
  const sf_gs_control control = {
      .rule = SF_GS_STOP_RESIDUAL,
      .norm = SF_GS_NORM_MAX,
      .tolerance = opt->tolerance,
      .max_iterations = opt->max_iterations,
      .threads = opt->threads,
      .parallel = nc >= opt->parallel_min_contacts,
      .velocity_scale = V,
      .check_interval = opt->residual_interval >= 1 ? opt->residual_interval : 8,
      .check_first = true};
  sf_gs_result res;
  sf_gs_run(&layout, &kernel, &control, p->partial, &res);
  unpack(p, p->work, p->body_work);
  stats->iterations = res.iterations;
  stats->residual = res.residual;
  stats->converged = res.converged;
}
