/* contact.h — one time step's frictional contact problem between rigid disks, and its solver.
 *
 * The problem (Moreau–Jean, one step; see docs/discrete.md): bodies b with inverse mass
 * 1/m_b (kg^-1 m, per metre of thickness in 2D), inverse moment of inertia 1/I_b and
 * radius r_b carry the *free* velocities (v_b, omega_b) (the end-of-step velocities
 * without contact impulses). Each contact k joins body i to body j (or to a fixed wall,
 * j < 0) along the unit normal n pointing from j to i, with tangent t = (-n_y, n_x). The
 * local relative velocity at the contact is
 *
 *     u_n = (v_i - v_j) . n,     u_t = (v_i - v_j) . t - r_i omega_i - r_j omega_j,
 *
 * and the impulse r = r_n n + r_t t acts on i (and -r on j). Per contact the Delassus
 * block is diagonal: W_nn = 1/m_i + 1/m_j, W_tt = W_nn + r_i^2/I_i + r_j^2/I_j. The laws:
 *
 *     Signorini   u_n + b >= 0,  r_n >= 0,  r_n (u_n + b) = 0
 *     Coulomb     |r_t| <= mu r_n; |r_t| < mu r_n => u_t = 0; else r_t = -mu r_n sign(u_t)
 *
 * where the bias b (m/s) carries the predicted gap (see sf_dem_step). Solved by non-linear
 * Gauss–Seidel over contacts with the exact local solution (normal projection then
 * tangential projection onto [-mu r_n, mu r_n]).
 *
 * Sweep order: the contacts are stored in *groups* (each swept sequentially, in its stored
 * order) and the groups in *phases* (colours of the group graph): two groups of the same
 * phase share no body, so a phase's groups are swept in parallel and the result does not
 * depend on the thread count. Two layouts are used (sf_dem_params.order): per-contact
 * colouring (phase = colour, groups = blocks of contacts of that colour) and spatial bands
 * (groups = horizontal bands of contacts, top first; phase 0 = even bands, 1 = odd bands).
 * The loop over sweeps and phases, with both stopping rules below, is the one the 3D sphere
 * solver (contact3d.h) runs through too (docs/discrete-3d.md, "The global loop").
 *
 * Convergence is measured on the impulses: after sweep k,
 *     e_k = sum_c (|r_n^k - r_n^{k-1}| + |r_t^k - r_t^{k-1}|) / sum_c (|r_n^k| + |r_t^k|)
 * (0 when every impulse is zero); the solver stops when e_k <= tolerance or after
 * max_iterations sweeps (then converged = false; the caller counts it), unless the true residual
 * below is the stopping rule.
 *
 * The true residual (sf_contact_residual), the distance from a solution rather than the speed of
 * the iterate: every contact is re-solved locally at the current iterate *without* updating
 * anything (a Jacobi pass: all contacts see the same velocities), giving r'_c; its velocity change
 * is dv_c = W_c (r'_c - r_c) (W_c the 2x2 diagonal Delassus block) and its velocity scale s_c =
 * max(|W_c r_c|, |W_c r'_c|). Then
 *     quad = sqrt(sum_c |dv_c|^2 / sum_c s_c^2)          (LMGC90's 'Quad' idea)
 *     max  = max_c |dv_c| / sqrt(sum_c s_c^2 / ncontacts)
 * both 0 when every impulse is and stays 0, quad <= 2, and quad = 0 exactly at a
 * Signorini–Coulomb solution (r' = r is the fixed point of the exact local solver, i.e. the
 * natural-map residual with the diagonal scaling rho_c = 1/W_c). Being a ratio of root mean
 * squares per contact, it reads the same for any packing size. The 'QM/16' test asks quad <= tol
 * and max <= 16 tol. It costs about one sweep (read only, parallel over groups, deterministic).
 * With sf_nlgs_options.residual_tolerance > 0 it is the stopping rule, checked every
 * residual_interval sweeps (and at the cap); the impulse change e_k then only is reported.
 * Without, it is evaluated once after the last sweep and reported (sf_nlgs_stats.true_residual),
 * which leaves the impulses untouched.
 *
 * Relaxation (sf_nlgs_options.relaxation = omega, LMGC90's RELAX; projected SOR): the local
 * solver is called with omega / W_nn and omega / W_tt instead of 1 / W, i.e.
 *     r_n = max(0, r_n0 - omega (u_n + b) / W_nn),  r_t = clamp(r_t0 - omega u_t / W_tt, +-mu r_n).
 * For any omega > 0 its fixed points are exactly the Signorini–Coulomb solutions (r_n = max(0,
 * r_n - omega x) <=> r_n >= 0, x >= 0, r_n x = 0, and the same for the clamp), so it changes
 * the path, not the answer; omega = 1 is the exact local solution of plain NLGS.
 *
 * A problem can be written to a text file (every number with 17 significant digits, so
 * it reads back exactly) and replayed: a test solves it again and compares the impulses. */
#ifndef SILOFLOW_CONTACT_H
#define SILOFLOW_CONTACT_H

#include <stdbool.h>
#include <stdio.h>

#include "siloflow/status.h"
#include "siloflow/types.h"

/* The arrays of a contact problem. Arrays are owned by whoever filled the struct (the
 * disk world, or sf_contact_problem_read). Phase p holds groups [phase_start[p],
 * phase_start[p+1]); group g holds contacts [group_start[g], group_start[g+1]). */
typedef struct sf_contact_problem {
  int nbodies;
  sf_real *vx, *vy, *w; /* in: free velocities (m/s, rad/s); out: end-of-step velocities */
  const sf_real *inv_m; /* 1/m, m/kg (2D: per metre of thickness) */
  const sf_real *inv_I; /* 1/I, 1/(kg m) */
  const sf_real *r;     /* radius, m */
  int ncontacts;
  int nphases, ngroups;
  const int *phase_start;     /* nphases + 1 entries (group indices) */
  const int *group_start;     /* ngroups + 1 entries (contact indices) */
  const int *body_i;          /* index of body i */
  const int *body_j;          /* index of body j, or -1 - wall for a fixed wall */
  const sf_real *nx, *ny;     /* unit normal from j to i */
  const sf_real *bias;        /* b of the Signorini condition, m/s */
  const sf_real *mu;          /* Coulomb coefficient of the contact */
  sf_real *rn, *rt;           /* in: initial guess (warm start); out: impulses, kg m/s per m */
  sf_real *inv_wnn, *inv_wtt; /* scratch: 1/W_nn, 1/W_tt per contact (filled by the solver) */
  sf_real *partial;           /* scratch: 2 * ngroups reals */
  unsigned char *zero_run;    /* scratch for sf_nlgs_options.skip_zero: ncontacts bytes, or NULL */
} sf_contact_problem;

/* The local solver: given the contact's current local velocity (u_n, u_t) (its own
 * impulse (r_n0, r_t0) included), the bias, mu and the inverse Delassus diagonal, returns the
 * exact local solution (r_n, r_t). With u_free = u - W r0 (the contact's own impulse
 * removed): r_n = max(0, -(u_free,n + b)/W_nn) = max(0, r_n0 - (u_n + b)/W_nn) and
 * r_t = clamp(r_t0 - u_t/W_tt, -mu r_n, mu r_n). Chosen once (sf_contact_local_solver)
 * outside the Gauss–Seidel loop. */
typedef void (*sf_contact_local_fn)(sf_real un, sf_real ut, sf_real rn0, sf_real rt0, sf_real bias,
                                    sf_real mu, sf_real inv_wnn, sf_real inv_wtt, sf_real *rn,
                                    sf_real *rt);

typedef enum {
  SF_LOCAL_COULOMB,     /* Signorini + Coulomb (the reference model) */
  SF_LOCAL_FRICTIONLESS /* Signorini only (mu ignored) */
} sf_contact_law;

sf_contact_local_fn sf_contact_local_solver(sf_contact_law law);

/* The true residual of an iterate (top of this file). */
typedef struct sf_contact_residual {
  double quad; /* RMS local velocity change / RMS velocity scale */
  double max;  /* largest local velocity change / RMS velocity scale */
} sf_contact_residual;

typedef enum {
  SF_RESIDUAL_QUAD, /* quad <= tolerance */
  SF_RESIDUAL_QM16  /* quad <= tolerance and max <= 16 tolerance */
} sf_residual_norm;

/* Whether the residual meets the tolerance in the given norm. */
bool sf_contact_residual_met(const sf_contact_residual *r, double tolerance, sf_residual_norm norm);

typedef struct sf_nlgs_options {
  double tolerance;   /* relative change of the impulses (norm above), default 1e-4 */
  int max_iterations; /* sweeps cap, default 1000 */
  int threads;        /* OpenMP threads for the colour loops (1: serial), default 1 */
  sf_contact_law law;
  int parallel_min_contacts; /* fewer contacts: serial sweeps (barriers cost more), default 4000 */
  double relaxation;         /* omega in (0, 2) of the projected over-relaxation below, default 1
                              * (plain non-linear Gauss–Seidel, bit-identical to the unrelaxed code) */
  double residual_tolerance; /* > 0: stop when the true residual meets it (the impulse change is
                              * then not a stopping test); 0: stop on `tolerance` (default 0) */
  int residual_interval;     /* sweeps between true-residual checks (default 10) */
  sf_residual_norm residual_norm; /* default SF_RESIDUAL_QUAD */
  bool skip_zero; /* with the residual rule only (and p->zero_run): a contact whose impulse came
                   * out 0 in its last 4 updates is updated only every 8th sweep (default false;
                   * the true residual still visits every contact, so the answer's test is
                   * unchanged) */
} sf_nlgs_options;

typedef struct sf_nlgs_stats {
  int iterations;                    /* sweeps done */
  double residual;                   /* e_k of the last sweep */
  bool converged;                    /* the stopping test was met before the cap */
  sf_contact_residual true_residual; /* of the final iterate */
  int residual_checks;               /* true-residual evaluations (each costs about one sweep) */
} sf_nlgs_stats;

sf_nlgs_options sf_nlgs_default_options(void);
/* Solves the problem in place: applies the warm-start impulses to the velocities, then
 * sweeps. Deterministic, and identical for every thread count. */
void sf_contact_solve(sf_contact_problem *p, const sf_nlgs_options *opt, sf_nlgs_stats *stats);

/* The local relative velocity (u_n, u_t) of contact k at the current body velocities, and the
 * change of the body velocities by an impulse (dn, dt) of contact k: the two operations H and
 * M^-1 H^T the solver is built of, for programs that write their own iterations. */
void sf_contact_local_velocity(const sf_contact_problem *p, int k, sf_real *un, sf_real *ut);
void sf_contact_apply_impulse(sf_contact_problem *p, int k, sf_real dn, sf_real dt);

/* The true residual of the impulses p->rn, p->rt with the velocities p->vx.. (which must be the
 * free velocities plus the effect of those impulses, as after sf_contact_solve); fills the
 * Delassus scratch, uses p->partial; changes nothing else. */
void sf_contact_problem_residual(sf_contact_problem *p, sf_contact_law law, int threads,
                                 sf_contact_residual *out);

/* Greedy colouring of contacts in their given order: each contact takes the smallest
 * colour not yet used by a contact on its disk(s) (walls do not conflict). Writes
 * colour[k] (0-based) and returns the number of colours, or -1 if more than 64 would be
 * needed. `used` is scratch of nbodies uint64 (zeroed by the function). */
int sf_contact_colour(int ncontacts, const int *body_i, const int *body_j, int nbodies,
                      unsigned long long *used, int *colour);

/* ---- Files ------------------------------------------------------------------------------- */

/* Writes the problem (free velocities, i.e. as given to sf_contact_solve, must be what the
 * arrays hold) as text. */
sf_status sf_contact_problem_write(const sf_contact_problem *p, const char *path, sf_error *err);

/* An observer (sf_dem_set_problem_observer, discrete.h) that writes the first problem it sees
 * to recorder->path and then ignores the others; recorder->written tells whether it has. */
typedef struct sf_contact_problem_recorder {
  const char *path;
  bool written;
} sf_contact_problem_recorder;
sf_status sf_contact_problem_record_once(const sf_contact_problem *p, void *recorder,
                                         sf_error *err);

/* A problem read from a file, owning its arrays. */
typedef struct sf_contact_problem_file sf_contact_problem_file;
sf_status sf_contact_problem_read(const char *path, sf_contact_problem_file **out, sf_error *err);
sf_contact_problem *sf_contact_problem_file_problem(sf_contact_problem_file *f);
void sf_contact_problem_file_destroy(sf_contact_problem_file **f);

#endif
