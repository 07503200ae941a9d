/* gauss_seidel.h — the global loop of the non-linear Gauss–Seidel, written once for any
 * contact dimension (docs/discrete-3d.md, "The global loop").
 *
 * The contacts are stored in *groups* (each swept sequentially, in its stored order) and the
 * groups in *phases*: two groups of one phase share no body, so a phase's groups are swept
 * in parallel (an OpenMP loop, static schedule) and the result has the same bits for any
 * thread count. What depends on the dimension is given as a kernel: `sweep` updates the
 * contacts [k0, k1) in order with the exact local solve, `residual` returns, without writing
 * anything, the largest change of a contact's local relative velocity (m/s) that solving it
 * again exactly with the current velocities would make, over [k0, k1).
 *
 * Stopping rule (a true residual): after sweep 1, every `check_interval`-th sweep and the
 * last one allowed, the residual pass runs over all contacts (it costs about one sweep, so
 * checking after every sweep would nearly double the cost; an interval of 8 adds about an
 * eighth and at most 7 sweeps more than needed); the loop stops when
 *     e = max_c |W_c (r_c^loc - r_c)| / V <= tolerance
 * (r_c^loc the re-solved impulse, W_c the Delassus block, V the problem's velocity scale) or
 * after max_iterations sweeps (the cap, a safety net the caller counts). A maximum does not
 * depend on the order of its terms, so e is the same for any thread count. */
#ifndef SF_DISCRETE_GAUSS_SEIDEL_H
#define SF_DISCRETE_GAUSS_SEIDEL_H

#include <stdbool.h>

typedef struct sf_gs_layout {
  int nphases, ngroups;
  const int *phase_start; /* nphases + 1 group indices */
  const int *group_start; /* ngroups + 1 contact indices */
} sf_gs_layout;

typedef struct sf_gs_kernel {
  void *problem;
  void (*sweep)(void *problem, int k0, int k1);
  double (*residual)(const void *problem, int k0, int k1);
} sf_gs_kernel;

typedef struct sf_gs_control {
  double tolerance;      /* on e above */
  int max_iterations;    /* sweeps cap (>= 1) */
  int threads;           /* OpenMP threads (1: serial) */
  bool parallel;         /* false: serial sweeps whatever `threads` (small problems) */
  double velocity_scale; /* V, m/s (> 0) */
  int check_interval;    /* sweeps between residual passes (after the first sweep), >= 1 */
} sf_gs_control;

typedef struct sf_gs_result {
  int iterations;  /* sweeps done */
  double residual; /* e after the last sweep */
  bool converged;  /* e <= tolerance */
} sf_gs_result;

/* Sweeps until the stopping rule above holds. `partial` is scratch of layout->ngroups
 * doubles. With no contact: 0 sweeps, e = 0, converged. */
void sf_gs_run(const sf_gs_layout *layout, const sf_gs_kernel *kernel, const sf_gs_control *c,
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
