/* gauss_seidel.h — the global loop of the non-linear Gauss–Seidel, written once for the 2D
 * disks (nlgs.c) and the 3D spheres (sphere_contact.c) (docs/discrete-3d.md, "The global
 * loop").
 *
 * The contacts are stored in *groups* (each swept sequentially, in its stored order) and the
 * groups in *phases*: two groups of one phase share no body, so a phase's groups are swept
 * in parallel (an OpenMP loop, static schedule) and the result has the same bits for any
 * thread count. What depends on the dimension is given as a kernel: `sweep` updates the
 * contacts [k0, k1) of a group in order with the exact local solve and returns the group's
 * impulse sums of e_k below; `residual` re-solves the contacts [k0, k1) exactly with the current
 * velocities, without writing anything, and returns the group's sums of the local velocity
 * changes dv_c = W_c (r_c^loc - r_c) (W_c the Delassus block) and of their scales s_c.
 *
 * Every combination is thread-count independent: group sums are added in group order by one
 * thread, and maxima do not depend on the order of their terms.
 *
 * Stopping rules (sf_gs_control.rule):
 *  - SF_GS_STOP_RESIDUAL, a true residual: the residual pass (about one sweep of cost) runs
 *    after sweep 1 if `check_first`, after every `check_interval`-th sweep and after the last
 *    one allowed; the loop stops when the norm's e <= tolerance or after max_iterations sweeps
 *    (the cap, a safety net the caller counts). Norms (sf_gs_norm), with V the problem's
 *    velocity scale and n the number of contacts:
 *        MAX:  e = max_c |dv_c| / V
 *        QUAD: e = quad = sqrt(sum_c |dv_c|^2 / sum_c s_c^2)
 *        QM16: quad <= tolerance and max = max_c |dv_c| / sqrt(sum_c s_c^2 / n) <= 16 tolerance
 *    (quad and max are 0 when sum_c s_c^2 = 0).
 *  - SF_GS_STOP_CHANGE, the relative change of the impulses after sweep k,
 *        e_k = sum_c |r_c^k - r_c^(k-1)|_1 / sum_c |r_c^k|_1     (0 when every impulse is 0),
 *    from the sweeps' sums, checked after every sweep; the loop stops when e_k <= tolerance or
 *    at the cap, and then runs the residual pass once, so that the result reports the true
 *    residual of the final iterate too. `measure_change` computes e_k under the residual rule
 *    as well (reported, not tested). */
#ifndef SF_DISCRETE_GAUSS_SEIDEL_H
#define SF_DISCRETE_GAUSS_SEIDEL_H

#include <stdbool.h>

typedef struct sf_gs_layout {
  int nphases, ngroups;
  const int *phase_start; /* nphases + 1 group indices */
  const int *group_start; /* ngroups + 1 contact indices */
} sf_gs_layout;

/* What the residual pass measured on one group. */
typedef struct sf_gs_residual_sums {
  double change2; /* sum_c |dv_c|^2, (m/s)^2 (QUAD, QM16) */
  double scale2;  /* sum_c s_c^2, (m/s)^2 (QUAD, QM16) */
  double max2;    /* max_c |dv_c|^2, (m/s)^2 */
} sf_gs_residual_sums;

typedef struct sf_gs_kernel {
  void *problem;
  /* `sweep` is the number of sweeps done before this one (0 for the first); returns the
   * group's sum_c |r_c^k - r_c^(k-1)|_1 and writes its sum_c |r_c^k|_1 to *size (kg m/s; read
   * only by SF_GS_STOP_CHANGE and measure_change) */
  double (*sweep)(void *problem, int sweep, int k0, int k1, double *size);
  sf_gs_residual_sums (*residual)(const void *problem, int k0, int k1);
} sf_gs_kernel;

typedef enum { SF_GS_STOP_RESIDUAL, SF_GS_STOP_CHANGE } sf_gs_rule;
typedef enum { SF_GS_NORM_MAX, SF_GS_NORM_QUAD, SF_GS_NORM_QM16 } sf_gs_norm;

typedef struct sf_gs_control {
  sf_gs_rule rule;
  sf_gs_norm norm;       /* of the true residual (both rules evaluate it) */
  double tolerance;      /* on the rule's e */
  int max_iterations;    /* sweeps cap (>= 1) */
  int threads;           /* OpenMP threads (1: serial) */
  bool parallel;         /* false: serial sweeps whatever `threads` (small problems) */
  double velocity_scale; /* V of the MAX norm, m/s (> 0) */
  int check_interval;    /* sweeps between residual passes (SF_GS_STOP_RESIDUAL), >= 1 */
  bool check_first;      /* SF_GS_STOP_RESIDUAL: a residual pass after sweep 1 as well */
  bool measure_change;   /* SF_GS_STOP_RESIDUAL: compute e_k too (reported only) */
} sf_gs_control;

typedef struct sf_gs_result {
  int iterations;  /* sweeps done */
  double residual; /* the norm's e of the last residual pass (QM16: quad) */
  double max;      /* QUAD, QM16: max above; MAX: e */
  double change;   /* e_k of the last sweep (SF_GS_STOP_CHANGE or measure_change), else 0 */
  int checks;      /* residual passes */
  bool converged;  /* the rule's test held after the last sweep */
} sf_gs_result;

/* Sweeps until the rule above stops. `partial` is scratch of 2 * layout->ngroups doubles; it
 * may be NULL with the MAX norm under SF_GS_STOP_RESIDUAL without measure_change. With no
 * contact: 0 sweeps, every measure 0, converged. */
void sf_gs_run(const sf_gs_layout *layout, const sf_gs_kernel *kernel, const sf_gs_control *c,
               double *partial, sf_gs_result *out);

/* One residual pass alone, nothing swept (c->threads, c->parallel, c->norm, c->velocity_scale,
 * c->tolerance are read): fills out->residual, out->max, out->converged (the norm's test),
 * out->checks = 1, the rest 0. */
void sf_gs_residual(const sf_gs_layout *layout, const sf_gs_kernel *kernel, const sf_gs_control *c,
                    double *partial, sf_gs_result *out);

/* The band layout (docs/discrete.md, "Sweep layout"): contact q has the height key[q] of its
 * contact point; the contacts are binned in rows of height h from `top` down (nbins rows),
 * the rows cut into at most `max_bands` (<= 16) bands of about equal contact counts, each
 * at least one row high, so that bands two apart share no body when two contacts of one
 * body are never more than h apart in height. Phase 0 = the even bands, phase 1 = the odd
 * ones; inside a band the contacts go top-down (a stable counting sort: contacts of one row
 * keep their given order). Writes dest[q] (the sweep position of contact q), phase_start
 * (3 entries), group_start (bands + 1) and returns the number of groups. `bin` is scratch of
 * n ints, `count` of nbins + 1 ints. */
int sf_gs_layout_bands(int n, const double *key, double top, double h, int nbins, int max_bands,
                       int *bin, int *count, int *dest, int *phase_start, int *nphases,
                       int *group_start);

#endif
