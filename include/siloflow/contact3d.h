/* contact3d.h — one time step's frictional contact problem between rigid spheres in 3D, and
 * its solver (docs/discrete-3d.md).
 *
 * Bodies b (spheres, or fixed walls) carry inverse mass 1/m_b (1/kg), inverse moment of
 * inertia 1/I_b (1/(kg m^2)), radius r_b and the *free* velocities (v_b, omega_b), the
 * end-of-step velocities without contact impulses. Contact k joins body i to body j (or to a
 * fixed wall, j < 0) with the local frame (n, t1, t2): n the unit normal from j to i, t1, t2
 * unit tangents, the three orthonormal. The contact points are x_i - r_i n on i and
 * x_j + r_j n on j; the relative velocity there is
 *
 *     u = (v_i - v_j) - (r_i omega_i + r_j omega_j) x n,   u_n = u.n, u_t = (u.t1, u.t2),
 *
 * and the impulse P = r_n n + r_t1 t1 + r_t2 t2 acts on i at its contact point (and -P on j
 * at its). The impulse changes u by W_nn r_n n + W_tt r_t: the Delassus block of two spheres
 * is diagonal in the local frame, W = diag(W_nn, W_tt, W_tt) with
 *
 *     W_nn = 1/m_i + 1/m_j,    W_tt = W_nn + r_i^2/I_i + r_j^2/I_j
 *
 * (a wall's terms vanish), because (n x P) x n = P_t. The laws (Signorini and Coulomb):
 *
 *     u_n + b >= 0,  r_n >= 0,  r_n (u_n + b) = 0
 *     |r_t| <= mu r_n;  |r_t| < mu r_n => u_t = 0;  else r_t = -mu r_n u_t / |u_t|
 *
 * with the bias b (m/s) carrying the predicted gap (sf_spheres_step). Since W is diagonal
 * with equal tangential entries the local problem decouples and is solved exactly:
 *
 *     r_n = max(0, r_n0 - (u_n + b)/W_nn)
 *     r_t = proj_{|r_t| <= mu r_n}(r_t0 - u_t/W_tt)   (radial projection onto the disk)
 *
 * (u the current local velocity, the contact's own impulse r0 included): the projection
 * onto the section of the friction cone, exact in the metric of W. No regularisation.
 *
 * Solved by non-linear Gauss–Seidel over the contacts in the group / phase layout of
 * contact.h, with the stopping rule of a true residual: after a sweep every contact is
 * solved again (without applying it) and the largest change of its relative velocity,
 * |W (r^loc - r)|, is compared with the velocity scale V of the problem:
 *     e = max_c |W_c (r_c^loc - r_c)| / V <= tolerance,
 * or the cap of sweeps is reached (converged = false; the caller counts it). This check
 * costs about one sweep; it is made after the first sweep, every residual_interval-th sweep
 * and at the cap. */
#ifndef SILOFLOW_CONTACT3D_H
#define SILOFLOW_CONTACT3D_H

#include <stdbool.h>

#include "siloflow/types.h"

/* The solver's scratch (sf_contact3_problem.work and .body_work): a record per contact (its
 * frame, impulse, bias, mu, inverse Delassus entries and its bodies' coefficients) and the
 * velocity and spin of each body side by side, so that a contact update reads contiguous
 * memory. */
#define SF_CONTACT3_CONTACT_WORK 24
#define SF_CONTACT3_BODY_WORK 6

/* The arrays of a 3D contact problem; owned by whoever filled the struct (the sphere world).
 * Vectors are interleaved: body b's velocity is v[3b .. 3b+2]. */
typedef struct sf_contact3_problem {
  int nbodies;
  sf_real *v;           /* in: free velocities (m/s), 3 per body; out: end-of-step velocities */
  sf_real *w;           /* in: free spins (rad/s), 3 per body; out: end-of-step spins */
  const sf_real *inv_m; /* 1/m, 1/kg */
  const sf_real *inv_I; /* 1/I, 1/(kg m^2) */
  const sf_real *r;     /* radius, m */
  int ncontacts;
  int nphases, ngroups;
  const int *phase_start; /* nphases + 1 entries (group indices) */
  const int *group_start; /* ngroups + 1 entries (contact indices) */
  const int *body_i;      /* index of body i */
  const int *body_j;      /* index of body j, or -1 - wall for a fixed wall */
  const sf_real *frame;   /* 9 per contact: n, t1, t2 */
  const sf_real *bias;    /* b of the Signorini condition, m/s */
  const sf_real *mu;      /* Coulomb coefficient of the contact */
  sf_real *imp;           /* 3 per contact (r_n, r_t1, r_t2), kg m/s: in warm start, out result */
  sf_real *work;          /* scratch: SF_CONTACT3_CONTACT_WORK per contact, filled by the solver */
  sf_real *body_work;     /* scratch: SF_CONTACT3_BODY_WORK per body, filled by the solver */
  double *partial;        /* scratch: ngroups doubles */
  double velocity_scale;  /* V of the stopping rule, m/s (<= 0: the largest free speed, or 1 m/s
                           * when every body is at rest) */
} sf_contact3_problem;

typedef struct sf_contact3_options {
  double tolerance;          /* on e above (default 1e-4) */
  int max_iterations;        /* sweeps cap (default 1000) */
  int threads;               /* OpenMP threads for the phases (default 1) */
  int parallel_min_contacts; /* serial sweeps below this many contacts (default 4000) */
  bool frictionless;         /* Signorini only, mu ignored (default false) */
  int residual_interval;     /* the residual is evaluated after sweep 1, every residual_interval-th
                              * sweep and at the cap (default 8; 1: after every sweep) */
} sf_contact3_options;

typedef struct sf_contact3_stats {
  int iterations;        /* sweeps done */
  double residual;       /* e after the last sweep */
  bool converged;        /* e <= tolerance */
  double velocity_scale; /* V used, m/s */
} sf_contact3_stats;

sf_contact3_options sf_contact3_default_options(void);

/* The exact local solve above: u the contact's current local velocity (u_n, u_t1, u_t2) with
 * its own impulse r0 included, bias b, mu, the inverse Delassus entries. Writes r. */
void sf_contact3_local(const sf_real u[3], const sf_real r0[3], sf_real bias, sf_real mu,
                       sf_real inv_wnn, sf_real inv_wtt, sf_real r[3]);

/* Solves the problem in place: applies the warm-start impulses to the velocities, then sweeps.
 * Deterministic and identical for every thread count. */
void sf_contact3_solve(sf_contact3_problem *p, const sf_contact3_options *opt,
                       sf_contact3_stats *stats);

/* An orthonormal tangent pair (t1, t2) of the unit vector n, continuous in n except on a
 * set of measure zero (Duff et al., "Building an orthonormal basis, revisited", 2017); the
 * frame (n, t1, t2) is right-handed. */
void sf_contact3_tangents(const sf_real n[3], sf_real t1[3], sf_real t2[3]);

#endif
