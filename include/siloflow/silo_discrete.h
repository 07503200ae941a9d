/* silo_discrete.h — the 2D lateral-orifice silo of rigid disks (docs/model.md §3): geometry,
 * deposition, the packing cache, the opening, re-insertion, and the outlet diagnostics
 * (crossings of the outlet line, outlet profiles).
 *
 * Geometry (x horizontal, y up, floor at y = 0, inner faces at x = 0 and x = L): the
 * walls are d_M thick (d_M = largest diameter, d (1 + dispersion/2)). The right wall has
 * the outlet: its lower piece ends at height y0 with a semicircular end of radius d_M/2
 * centred at (L + d_M/2, y0 - d_M/2); its upper piece starts at y0 + D with a semicircular
 * end centred at (L + d_M/2, y0 + D + d_M/2). The aperture between the two rounded ends
 * is D; the *outlet line* is their common vertical x_out = L + d_M/2. During deposition a
 * door segment closes the aperture along x = L. Outside the silo (x > L + d_M) the disks
 * fall freely; one whose centre is below the floor level (y < 0) there has "fallen clear"
 * and is re-inserted on top of the column.
 *
 * Re-insertion rule (docs/discrete.md, "Re-insertion"): on top of the *column*, the disks
 * connected to the walls (floor included) through contacts with a positive normal impulse in
 * the step just taken (disks re-inserted earlier and still falling are not supports). x is
 * uniform in [r, L - r] from the run's RNG; y the lowest height at which the disk, lowered
 * from above at that x, touches no disk of the column (the maximum over column disks k with
 * |x - x_k| < r + r_k of y_k + sqrt((r + r_k)^2 - (x - x_k)^2), or r on an empty floor), plus
 * a clearance of 0.05 d; at rest. A draw is kept when the disk is at least 0.05 d from every
 * disk outside the column, else x is drawn again (64 draws at most; then the draw where the
 * disk, lowered onto every disk, stops lowest). It never overlaps anything; a height above
 * the walls is a numerical failure.
 *
 * Masses are per metre of thickness (kg/m): rho_p times the disk area. */
#ifndef SILOFLOW_SILO_DISCRETE_H
#define SILOFLOW_SILO_DISCRETE_H

#include <signal.h>
#include <stdbool.h>
#include <stdint.h>

#include "siloflow/case.h"
#include "siloflow/checkpoint.h"
#include "siloflow/discrete.h"
#include "siloflow/geometry.h"
#include "siloflow/log.h"
#include "siloflow/rng.h"
#include "siloflow/status.h"

typedef struct sf_silo_params {
  sf_geometry geometry; /* the silo (geometry.h): width L, orifice [y0, y0 + D] on the
                         * wall x = L, m */
  double d, dispersion; /* mean diameter (m); diameters uniform in d [1 -/+ dispersion/2] */
  double rho_p;         /* kg/m^3 */
  double friction_particle, friction_wall, restitution;
  double g; /* m/s^2 */
  double dt, theta, nlgs_tolerance;
  int nlgs_max_iterations, threads;
  double nlgs_relaxation;     /* projected over-relaxation omega in (0, 2) (contact.h); default 1:
                               * plain NLGS; 0 is read as 1 */
  double nlgs_residual;       /* true-residual stopping rule (contact.h), 0: the impulse change */
  int nlgs_residual_interval; /* sweeps between its checks */
  bool nlgs_skip_zero;        /* skip contacts whose impulse stays 0 (residual rule only) */
  int particles;
  uint64_t seed;
  double settle_energy; /* settled when KE per disk < settle_energy * m g d (default 1e-4) */
  int settle_max_steps; /* deposition cap (default 60000) */
  sf_contact_order order;
} sf_silo_params;

/* From a discrete case (threads: numerics.threads, 0 -> omp_get_max_threads()). */
sf_silo_params sf_silo_params_from_case(const sf_case *c);

/* What the disks' silo derives from its geometry (the walls are d_M thick). */
typedef struct sf_silo_layout {
  const sf_geometry *silo; /* the silo's geometry (its params'), m */
  double d_M;              /* largest diameter, m */
  double x_out;            /* the outlet line, m */
  double wall_top;         /* height of the side walls, m */
  double r_min, r_max;
} sf_silo_layout;

typedef struct sf_silo sf_silo;

/* A closed silo with its walls and no disks. */
sf_status sf_silo_create(const sf_silo_params *p, sf_silo **out, sf_error *err);
void sf_silo_destroy(sf_silo **silo);
sf_dem *sf_silo_world(sf_silo *silo);
sf_rng *sf_silo_rng(sf_silo *silo);
const sf_silo_layout *sf_silo_get_layout(const sf_silo *silo);
const sf_silo_params *sf_silo_get_params(const sf_silo *silo);

typedef struct sf_deposit_info {
  int steps;     /* steps of settling */
  double energy; /* final KE per disk / (m g d) */
  bool settled;  /* below the threshold before the cap */
  bool from_cache;
  double phi_b;         /* bulk packing fraction in the central part of the column */
  double column_height; /* top of the packing, m */
} sf_deposit_info;

/* Random deposition: disks with random diameters on a loose lattice (pitch 1.05 d_M,
 * jitter 0.02 d), rained into the closed silo and settled until the kinetic energy per
 * disk is below settle_energy m g d (and at least the free-fall time of the lattice has
 * passed). With cache_dir non-NULL the packing (the full world state and the RNG state)
 * is read from cache_dir/packing-<key>.h5 when present and written there otherwise; the
 * key hashes geometry, N, seed, dispersion, frictions, density and numerics. */
sf_status sf_silo_deposit(sf_silo *silo, const char *cache_dir, sf_logger *log,
                          sf_deposit_info *info, sf_error *err);
/* The same, polling *stop (may be NULL) between steps: when it is set the deposition stops
 * with SF_ERR_INTERRUPTED (nothing is cached; a later run deposits again). */
sf_status sf_silo_deposit_until(sf_silo *silo, const char *cache_dir, sf_logger *log,
                                volatile sig_atomic_t *stop, sf_deposit_info *info, sf_error *err);
/* phi_b: disk area with centres in the central window x in [2 d_M, L - 2 d_M],
 * y in [h/4, 3h/4] (h: top of the packing) over the window's area. */
double sf_silo_phi_b(sf_silo *silo, double *column_height);

/* Removes the door: the outlet opens. */
void sf_silo_open(sf_silo *silo);
bool sf_silo_is_open(const sf_silo *silo);

typedef struct sf_silo_step_info {
  sf_dem_step_stats dem;
  double mass_crossed; /* net mass that crossed the outlet line this step, kg/m */
  int disks_crossed;   /* net number */
  int reinserted;      /* disks put back on top this step */
} sf_silo_step_info;

/* One step: world step, crossings of the outlet line (x^n < x_out <= x^{n+1} counts +m,
 * the reverse -m), re-insertion, the count and mass check (a lost disk or a changed
 * total mass is SF_ERR_NUMERIC) and the state check of the next world step
 * (sf_dem_check_state), so that the step that damages the state is the one that fails. A
 * failed step leaves the silo as it was before it (disks, warm-start list, RNG, counters,
 * time): the last good state, ready for a checkpoint. */
sf_status sf_silo_step(sf_silo *silo, sf_silo_step_info *info, sf_error *err);

/* Mass (kg/m) of the disks inside the silo (x < x_out), their count, and the height of the
 * column (area inside / (phi_b L)), m. */
double sf_silo_mass_inside(sf_silo *silo, int *count, double phi_b, double *column_height);
double sf_silo_total_mass(const sf_silo *silo);

/* ---- State beyond the world's, for checkpoints ---- */
typedef struct sf_silo_counters {
  double mass_out;    /* cumulative net mass through the outlet line since opening */
  int64_t disks_out;  /* cumulative net count */
  int64_t reinserted; /* cumulative */
  int open;           /* 0 or 1 */
} sf_silo_counters;
sf_silo_counters *sf_silo_get_counters(sf_silo *silo);
/* The world and RNG state (datasets disks/{x,y,vx,vy,w,r}, contacts/{i,j,rn,rt}, rng;
 * attributes t, step) into an open checkpoint, and back (the packing cache and the run's
 * checkpoint share it; the counters are the caller's to store). */
sf_status sf_silo_write_state(sf_silo *silo, sf_checkpoint_writer *cw, sf_error *err);
sf_status sf_silo_read_state(sf_silo *silo, sf_checkpoint_reader *r, sf_error *err);

/* ---- Outlet profile sample: on the outlet line, bins of y in [y0, y0 + D] ---- */

/* For each of nbins bins writes the covered length fraction (the solid fraction on the line)
 * and the coverage-weighted sums of u, v, |u|: out[4 k + 0..3] = (cov, cov u, cov v, cov |u|)
 * with cov in [0, 1] the fraction of the bin covered by disk chords. */
void sf_silo_outlet_sample(sf_silo *silo, int nbins, double *out);

/* Coarse-grained fields of the disks (solid fraction, velocity, stress): coarse_grain.h. */

#endif
