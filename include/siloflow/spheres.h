/* spheres.h — a 3D world of rigid spheres and fixed walls (shapes3d.h), advanced by
 * non-smooth contact dynamics: Moreau–Jean time stepping, Signorini + Coulomb on impulses,
 * non-linear Gauss–Seidel with the exact local solve of contact3d.h (docs/discrete-3d.md).
 *
 * One step of length dt (s), with theta in [1/2, 1], as the disks' (discrete.h):
 *   1. detection at the start-of-step positions x^n: every sphere pair (a 3D cell list, or
 *      brute force as the test oracle) and sphere–wall pair whose gap g is below the alert
 *      distance and that may close within the step; for each its normal n, gap g, frame;
 *   2. free velocities v_free = v^n + dt g, spins unchanged;
 *   3. bias b = g* / (theta dt) if g* = g + (1 - theta) dt u_n^n > 0, else e min(u_n^n, 0);
 *   4. NLGS on the contact problem (warm start: the previous step's impulses of the same
 *      pair of ids, the tangential part carried as a vector and projected on the new
 *      tangent plane), stopped by the true residual of contact3d.h with the velocity scale
 *      V = max(|g| dt, largest free speed);
 *   5. x^{n+1} = x^n + dt ((1 - theta) v^n + theta v^{n+1}) (orientations are not tracked).
 *
 * A sphere of radius r has mass m = rho 4/3 pi r^3 (kg) and moment of inertia
 * I = inertia_factor m r^2 (2/5 for a solid sphere). Lengths m, times s, velocities m/s, spins
 * rad/s, impulses kg m/s. Everything is allocated at creation; a step allocates nothing. */
#ifndef SILOFLOW_SPHERES_H
#define SILOFLOW_SPHERES_H

#include <stdbool.h>
#include <stdint.h>

#include "siloflow/contact3d.h"
#include "siloflow/discrete.h"
#include "siloflow/rng.h"
#include "siloflow/shapes3d.h"
#include "siloflow/status.h"
#include "siloflow/types.h"

typedef struct sf_spheres_params {
  double dt;             /* time step, s (default 5e-4) */
  double theta;          /* Moreau–Jean theta in [0.5, 1] (default 0.5) */
  double g[3];           /* gravity, m/s^2 (default 0, -9.81, 0) */
  double rho;            /* grain density, kg/m^3 (default 2500) */
  double inertia_factor; /* I = inertia_factor m r^2, in (0, 1] (default 2/5, solid sphere) */
  double friction;       /* sphere–sphere Coulomb coefficient (default 0.4) */
  double restitution;    /* Newton normal restitution in [0, 1] (default 0) */
  double tolerance;      /* on the true residual of contact3d.h (default 1e-4) */
  int max_iterations;    /* sweeps cap (default 1000) */
  int residual_interval; /* sweeps between evaluations of the residual (default 8, contact3d.h) */
  int threads;           /* OpenMP threads for detection and sweeps (default 1) */
  int parallel_min_contacts; /* serial sweeps below this many contacts (default 4000) */
  double alert;              /* minimum alert distance, m (0: 0.1 of the largest diameter) */
  double max_radius;         /* largest radius that will ever be added, m (sizes the cells) */
  double lo[3], hi[3];       /* the domain: a sphere whose centre leaves it is an error, m */
  int capacity;              /* maximum number of spheres (default 1000) */
  int wall_capacity;         /* maximum number of walls (default 32) */
  sf_detect_method detect;   /* SF_DETECT_CELLS (default) or SF_DETECT_BRUTE (test oracle) */
} sf_spheres_params;

typedef struct sf_spheres sf_spheres;

/* The spheres (pointers into the world, valid until it is destroyed); vectors interleaved,
 * sphere k's position is x[3k .. 3k+2]. */
typedef struct sf_spheres_bodies {
  int n;
  sf_real *x;       /* centres, m */
  sf_real *v;       /* velocities, m/s */
  sf_real *w;       /* spins, rad/s */
  const sf_real *r; /* radii, m */
  const sf_real *m; /* masses, kg */
} sf_spheres_bodies;

/* The contacts of the last step (sweep order) with their final impulses. */
typedef struct sf_spheres_contacts {
  int n;
  const int *body_i, *body_j; /* body_j < 0: wall -1 - body_j */
  const sf_real *frame;       /* 9 per contact: n (from j to i), t1, t2 */
  const sf_real *gap;         /* start-of-step gap, m (negative: overlap) */
  const sf_real *imp;         /* 3 per contact: r_n, r_t1, r_t2, kg m/s */
} sf_spheres_contacts;

typedef struct sf_spheres_step_stats {
  int contacts;       /* contacts in the problem */
  int active;         /* contacts with r_n > 0 */
  int phases, groups; /* sweep layout (bands, gauss_seidel.h) */
  sf_contact3_stats solve;
  double alert; /* alert distance used, m */
} sf_spheres_step_stats;

sf_spheres_params sf_spheres_default_params(void);
/* A world for p->capacity spheres; SF_ERR_INPUT on invalid parameters (the message gives the
 * accepted ranges), SF_ERR_NOMEM. */
sf_status sf_spheres_create(const sf_spheres_params *p, sf_spheres **out, sf_error *err);
void sf_spheres_destroy(sf_spheres **world);
const sf_spheres_params *sf_spheres_get_params(const sf_spheres *world);

/* Adds a sphere at rest at x (or fails: capacity, radius not in (0, max_radius], outside the
 * domain); its index is its id. */
sf_status sf_spheres_add(sf_spheres *world, const double x[3], double r, int *index, sf_error *err);
/* A fixed wall of Coulomb coefficient mu; returns its id, or -1 when the capacity is reached. */
int sf_spheres_add_wall(sf_spheres *world, const sf_shape3 *shape, double mu);
/* Switches a wall on or off (the door over an orifice during deposition). */
void sf_spheres_wall_set_active(sf_spheres *world, int wall, bool active);
/* Changes theta, the tolerance and the cap between steps. */
void sf_spheres_set_numerics(sf_spheres *world, double theta, double tolerance, int max_iterations);

/* Threads for the next steps, 1 .. the `threads` of creation (its buffers); the results do
 * not depend on it. */
void sf_spheres_set_threads(sf_spheres *world, int threads);

sf_spheres_bodies sf_spheres_get_bodies(sf_spheres *world);
sf_spheres_contacts sf_spheres_get_contacts(const sf_spheres *world);
double sf_spheres_time(const sf_spheres *world);
int64_t sf_spheres_step_count(const sf_spheres *world);
/* Steps whose solve stopped at the cap of sweeps (the safety net), since creation. */
int64_t sf_spheres_capped_steps(const sf_spheres *world);

/* One time step (top of this file). SF_ERR_NUMERIC on a non-finite state, a sphere outside
 * the domain, one moving about a diameter per step or too many contacts; a solve stopped by
 * the cap is not a failure (stats->solve.converged, sf_spheres_capped_steps). */
sf_status sf_spheres_step(sf_spheres *world, sf_spheres_step_stats *stats, sf_error *err);

/* Detection only (tests): the sphere pairs (i < j) with gap below `alert` (capped at two
 * largest diameters), as pairs[2k], pairs[2k + 1] sorted by (i, j); the count, or -1 when
 * above max_pairs. */
int sf_spheres_detect_pairs(sf_spheres *world, sf_detect_method method, double alert, int *pairs,
                            int max_pairs);

/* Total kinetic energy, J (translation + rotation). */
double sf_spheres_kinetic_energy(const sf_spheres *world);
/* FNV-1a hash of the bytes of positions, velocities and spins (determinism tests). */
uint64_t sf_spheres_state_hash(const sf_spheres *world);

/* ---- State for checkpoints: everything a bit-identical restart needs ---------------------- */

typedef struct sf_spheres_state_view {
  int n;                /* spheres */
  sf_real *x, *v, *w;   /* 3 per sphere */
  sf_real *r;           /* 1 per sphere */
  int ncontacts;        /* warm-start list of the last step */
  int *body_i, *body_j; /* its pairs (body_j < 0: wall -1 - body_j) */
  sf_real *rn;          /* normal impulses, kg m/s */
  sf_real *rt;          /* tangential impulses as 3-vectors, kg m/s */
  double t;             /* s */
  int64_t step, capped; /* steps done, steps stopped at the cap */
} sf_spheres_state_view;

/* The live arrays (write through them to restore, then call sf_spheres_restore). */
sf_spheres_state_view sf_spheres_state(sf_spheres *world);
/* The capacity of the warm-start list. */
int sf_spheres_contact_capacity(const sf_spheres *world);
/* After writing x .. r of n spheres and the warm-start list into the arrays of
 * sf_spheres_state, makes them the world's state (masses recomputed from r). SF_ERR_INPUT when
 * a count exceeds its capacity, a radius is out of (0, max_radius] or a contact names a body
 * or wall that does not exist. */
sf_status sf_spheres_restore(sf_spheres *world, int n, int ncontacts, double t, int64_t step,
                             int64_t capped, sf_error *err);

/* A radius drawn uniform in d/2 (1 +- dispersion/2) (dispersion in [0, 2)), m. */
double sf_spheres_draw_radius(sf_rng *rng, double d, double dispersion);

#endif
