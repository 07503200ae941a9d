/* discrete.h — a 2D world of rigid disks and fixed walls, advanced by non-smooth contact
 * dynamics (Moreau–Jean time stepping, Signorini + Coulomb on impulses, non-linear
 * Gauss–Seidel; the contact problem of one step is described in contact.h).
 *
 * One step of length dt (s), with theta in [1/2, 1]:
 *   1. contact detection at the start-of-step positions x^n: every disk pair (cell list,
 *      or brute force as the test oracle) and disk–wall pair whose gap g is below the
 *      alert distance; for each its normal n, gap g and the start-of-step u_n^n;
 *   2. free velocities v_free = v^n + dt g (gravity impulse);
 *   3. bias of the Signorini condition from the predicted gap g* = g + (1-theta) dt u_n^n:
 *          b = g* / (theta dt)         if g* > 0   (open: approach allowed up to closing),
 *          b = e min(u_n^n, 0)       otherwise   (closed: Newton restitution e, 0 here),
 *      so that the end-of-step gap g + dt((1-theta) u_n^n + theta u_n^{n+1}) stays >= 0 for
 *      open contacts and closed ones do not approach any further;
 *   4. NLGS on the contact problem (warm start: the previous step's impulses of the same
 *      pair of ids);
 *   5. x^{n+1} = x^n + dt ((1-theta) v^n + theta v^{n+1}) (angles are not tracked).
 *
 * Masses are 2D: a disk of radius r has mass rho pi r^2 per metre of thickness (kg/m) and
 * moment of inertia m r^2 / 2. All lengths m, times s, velocities m/s, spins rad/s.
 * The world allocates everything at creation (capacity of disks and contacts); stepping
 * allocates nothing. */
#ifndef SILOFLOW_DISCRETE_H
#define SILOFLOW_DISCRETE_H

#include <stdbool.h>
#include <stdint.h>

#include "siloflow/contact.h"
#include "siloflow/status.h"
#include "siloflow/types.h"

typedef enum {
  SF_DETECT_CELLS, /* cell list, cell size = largest diameter + alert distance */
  SF_DETECT_BRUTE  /* all pairs, O(N^2): the test oracle */
} sf_detect_method;

typedef enum {
  SF_ORDER_BANDS,  /* groups = horizontal bands of contacts swept top-down, 2 phases */
  SF_ORDER_COLOURS /* greedy per-contact colouring: phases = colours */
} sf_contact_order;

typedef struct sf_dem_params {
  double dt;                     /* time step, s (default 5e-4) */
  double theta;                  /* Moreau–Jean theta in [0.5, 1] (default 0.5) */
  double gx, gy;                 /* gravity, m/s^2 (default 0, -9.81) */
  double rho;                    /* disk density, kg/m^3 (default 2500) */
  double friction;               /* disk–disk Coulomb coefficient (default 0.4) */
  double restitution;            /* Newton normal restitution (default 0) */
  double nlgs_tolerance;         /* see contact.h (default 1e-4) */
  int nlgs_max_iterations;       /* default 1000 */
  double nlgs_relaxation;        /* omega of the projected over-relaxation, in (0, 2); 0 or 1: plain
                                  * NLGS (default 1; see contact.h) */
  double nlgs_residual;          /* > 0: stop on the true residual (contact.h) instead of the
                                  * impulse change; 0: off (default) */
  int nlgs_residual_interval;    /* sweeps between its checks (default 10) */
  bool nlgs_skip_zero;           /* with nlgs_residual > 0: skip contacts whose impulse stays 0
                                  * (sf_nlgs_options.skip_zero; default false) */
  int threads;                   /* OpenMP threads (default 1) */
  int parallel_min_contacts;     /* serial sweeps below this many contacts (default 4000) */
  double alert;                  /* minimum alert distance, m (0: 0.1 of the largest diameter) */
  double max_radius;             /* largest radius that will ever be added, m (sizes the cells) */
  double xmin, xmax, ymin, ymax; /* the domain: a disk whose centre leaves it is an error, m */
  int capacity;                  /* maximum number of disks */
  int wall_capacity;             /* maximum number of walls (default 64) */
  sf_detect_method detect;
  sf_contact_order order; /* Gauss–Seidel layout (default bands, see contact.h) */
} sf_dem_params;

typedef struct sf_dem sf_dem;

/* The disks, structure of arrays (pointers into the world; valid until it is destroyed). */
typedef struct sf_dem_bodies {
  int n;
  sf_real *x, *y;   /* centre, m */
  sf_real *vx, *vy; /* velocity, m/s */
  sf_real *w;       /* spin, rad/s (counter-clockwise) */
  const sf_real *r; /* radius, m */
  const sf_real *m; /* mass per metre of thickness, kg/m */
} sf_dem_bodies;

/* The contacts of the last step (sweep order), with their final impulses. */
typedef struct sf_dem_contacts {
  int n;
  const int *body_i, *body_j; /* body_j < 0: wall -1 - body_j */
  const sf_real *nx, *ny;     /* normal from j to i */
  const sf_real *gap;         /* start-of-step gap, m (negative: overlap) */
  const sf_real *rn, *rt;     /* impulses, kg m/s per metre of thickness */
} sf_dem_contacts;

typedef struct sf_dem_step_stats {
  int contacts;       /* contacts detected (gap below the alert distance) */
  int active;         /* contacts with r_n > 0 */
  int phases, groups; /* layout of the sweep (contact.h) */
  sf_nlgs_stats nlgs;
  double alert; /* alert distance used, m */
} sf_dem_step_stats;

sf_dem_params sf_dem_default_params(void);
/* A world for p->capacity disks; checks the parameters. */
sf_status sf_dem_create(const sf_dem_params *p, sf_dem **out, sf_error *err);
void sf_dem_destroy(sf_dem **world);
const sf_dem_params *sf_dem_get_params(const sf_dem *world);

/* Adds a disk at rest (or fails when the capacity is reached); its index is its id. */
sf_status sf_dem_add_disk(sf_dem *world, double x, double y, double r, int *index, sf_error *err);
/* A wall segment from (ax, ay) to (bx, by) (two-sided, rounded ends); returns its id or -1. */
int sf_dem_add_segment(sf_dem *world, double ax, double ay, double bx, double by, double mu);
/* A circular arc of centre (cx, cy), radius R, angles [a0, a1] rad counter-clockwise
 * (a0 < a1 <= a0 + 2 pi); disks touch it from outside the circle. Returns its id or -1. */
int sf_dem_add_arc(sf_dem *world, double cx, double cy, double R, double a0, double a1, double mu);
/* Switches a wall on or off (e.g. the door closing the outlet during deposition). */
void sf_dem_wall_set_active(sf_dem *world, int wall, bool active);
/* Signed distance from point (px, py) to wall surface, m, and the unit normal from the wall. */
double sf_dem_wall_distance(const sf_dem *world, int wall, double px, double py, double *nx,
                            double *ny);

/* Changes theta and the NLGS tolerance and cap between steps (deposition uses its own). */
void sf_dem_set_numerics(sf_dem *world, double theta, double nlgs_tolerance,
                         int nlgs_max_iterations);
/* Sets the true-residual stopping rule (contact.h) for the next steps: tolerance > 0 (0: the
 * impulse-change rule), checked every `interval` >= 1 sweeps. */
void sf_dem_set_residual_rule(sf_dem *world, double tolerance, int interval);
/* Switches the skipping of contacts whose impulse stays 0 (sf_nlgs_options.skip_zero). */
void sf_dem_set_skip_zero(sf_dem *world, bool skip);
/* Sets the NLGS relaxation omega in (0, 2) for the next steps (1: plain NLGS; contact.h). */
void sf_dem_set_relaxation(sf_dem *world, double omega);

/* Moves disk k (re-insertion); its velocity and spin are set to (vx, vy, w). */
void sf_dem_place_disk(sf_dem *world, int k, double x, double y, double vx, double vy, double w);

sf_dem_bodies sf_dem_get_bodies(sf_dem *world);
sf_dem_contacts sf_dem_get_contacts(const sf_dem *world);
double sf_dem_time(const sf_dem *world);
int64_t sf_dem_step_count(const sf_dem *world);

/* One time step (see the top of this file). Fails with SF_ERR_NUMERIC on a NaN, a disk
 * outside the domain or too many contacts; a non-converged NLGS is not a failure (see
 * stats->nlgs.converged). */
sf_status sf_dem_step(sf_dem *world, sf_dem_step_stats *stats, sf_error *err);

/* The check sf_dem_step begins with, alone: SF_ERR_NUMERIC when a disk is outside the domain,
 * has a non-finite velocity or spin, or moves about a diameter per step (alert distance above
 * 4 max_radius). A caller that checks after a step learns which step damaged the state. */
sf_status sf_dem_check_state(const sf_dem *world, sf_error *err);

/* An observer of the contact problems: sf_dem_step calls it with the problem it is about to
 * solve (free velocities, warm-start impulses), after the problem is complete and before the
 * NLGS starts; the observer must not change it. A status other than SF_OK stops the step with
 * that status (the world is then left mid-step: restore it from a saved state). The step
 * itself never writes a file: recording a problem for replay is an observer
 * (sf_contact_problem_record_once, contact.h). */
typedef sf_status (*sf_dem_problem_observer)(const sf_contact_problem *problem, void *user,
                                             sf_error *err);
/* Sets the observer (NULL removes it) and the pointer it is handed. */
void sf_dem_set_problem_observer(sf_dem *world, sf_dem_problem_observer observer, void *user);

/* Detection only (for tests): the pairs (i, j) of disks with gap below `alert`, i < j, as
 * pairs[2k], pairs[2k+1] sorted by (i, j). Returns the count, or -1 if above max_pairs. */
int sf_dem_detect_pairs(sf_dem *world, sf_detect_method method, double alert, int *pairs,
                        int max_pairs);

/* Total kinetic energy per metre of thickness, J/m (translation + rotation). */
double sf_dem_kinetic_energy(const sf_dem *world);
/* FNV-1a hash of the bytes of positions, velocities and spins (determinism tests). */
uint64_t sf_dem_state_hash(const sf_dem *world);

/* ---- State for checkpoints: everything a bit-identical restart needs ---------------------- */

typedef struct sf_dem_state_view {
  int n;                            /* disks */
  sf_real *x, *y, *vx, *vy, *w, *r; /* n each */
  int ncontacts;                    /* warm-start list of the last step */
  int *body_i, *body_j;
  sf_real *rn, *rt;
  double t;
  int64_t step;
} sf_dem_state_view;

/* The live arrays (write through them to restore: set n/ncontacts with sf_dem_restore). */
sf_dem_state_view sf_dem_state(sf_dem *world);
/* The capacity of the warm-start list (sf_dem_state_view.ncontacts never exceeds it). */
int sf_dem_contact_capacity(const sf_dem *world);
/* After writing x.. r of n disks and the warm-start list into the arrays of sf_dem_state,
 * makes them the world's state (masses recomputed from r). */
sf_status sf_dem_restore(sf_dem *world, int n, int ncontacts, double t, int64_t step,
                         sf_error *err);

#endif
