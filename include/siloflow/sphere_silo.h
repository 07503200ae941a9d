/* sphere_silo.h — the thin rectangular silo and the cylindrical silo of rigid spheres (3D
 * contact dynamics, spheres.h): their walls, random deposition into the closed silo, the opening of
 * the window, the count of the spheres that leave and their re-insertion on top of the column, and
 * the discharge counter from which the flow rate Q_i(t) follows (docs/discrete-3d.md, "The silo";
 * the experiment is Zhou, Lagrée, Popinet, Ruyer & Aussillous, J. Fluid Mech. 829 (2017) 459–485).
 *
 * Frame of geometry.h: x across the silo (inner faces x = 0 and x = L), y up (floor y = 0),
 * z across the thickness (front z = 0, back z = W). The walls are those of
 * sf_shape3_thin_silo with rho = d_M / 2 (d_M = d (1 + dispersion/2), the largest diameter):
 * the right wall's window [y0, y0 + D] spans the whole thickness. During deposition a *door*
 * (a plate on the face x = L over the window's heights) closes it; sf_sphere_silo_open
 * switches it off at t = 0 of the discharge.
 *
 * Deposition: a loose lattice (pitch 1.1 d_M in x, z and y, centres jittered by +-0.05 d in x
 * and z, radii drawn uniform in d/2 (1 +- dispersion/2)) at rest in the closed silo, released
 * and settled until the kinetic energy per sphere is below settle_energy m g d (m the mass of
 * a sphere of diameter d), after at least the free-fall time from the lattice's top. Seeded:
 * the same parameters give the same deposit bit for bit.
 *
 * Outlet: the plane x_out = L + 2 rho, the outer face of the right wall. A sphere whose
 * centre is beyond it has passed the window's rounded edges (their axes are at x = L + rho)
 * and left the silo; after each step it is counted (number and mass) and re-inserted on
 * top of the column: (x, z) uniform in [r, L - r] x [r, W - r] from the silo's RNG, y the
 * lowest height at which it, lowered from above, touches no sphere inside the silo (the
 * maximum over spheres k with horizontal distance h < r + r_k of y_k + sqrt((r + r_k)^2 -
 * h^2), or r on an empty floor) plus a clearance of 0.05 d; at rest. It never overlaps a
 * sphere; a height above the walls (y + r > H) is a numerical failure. So N is constant and
 * spheres out = spheres re-inserted at every step.
 *
 * Cylindrical silo (geometry SF_SILO_CYL, SF_DIM_3D: L the diameter, W the window's arc
 * length on the inner face): the walls of sf_shape3_cylinder_silo with rho = d_M / 2 (the
 * tube about the axis (x, z) = (L/2, L/2) with the window [y0, y0 + D] of arc W centred on
 * the direction +x, rounded edges; a floor disk y = 0 whose rounded edge lies under the
 * tube's shell). The door is a tube without a window over the window's heights widened by
 * rho. The lattice is the thin silo's square one over [0, L] x [0, L] in (x, z), restricted
 * to the sites at most R - rho - sqrt(2) 0.05 d from the axis (R = L/2), so no sphere
 * overlaps the tube. The outlet is the tube's outer face: a sphere has left when its centre
 * is more than R + 2 rho from the axis (it can only get there through the window; beyond it
 * no wall of the silo can touch it). Re-insertion: (x, z) uniform in the disk of radius
 * R - r about the axis, y as above. sf_sphere_silo_x_out is then L + 2 rho, the outlet
 * radius along the window's centre line.
 *
 * Flow rate: the cumulative mass out M(t) (kg) since the opening; Q_i over [t1, t2] is
 * (M(t2) - M(t1)) / (t2 - t1) (sf_sphere_silo_flow_rate). */
#ifndef SILOFLOW_SPHERE_SILO_H
#define SILOFLOW_SPHERE_SILO_H

#include <signal.h>
#include <stdbool.h>
#include <stdint.h>

#include "siloflow/checkpoint.h"
#include "siloflow/geometry.h"
#include "siloflow/log.h"
#include "siloflow/rng.h"
#include "siloflow/spheres.h"
#include "siloflow/status.h"

typedef struct sf_sphere_silo_params {
  sf_geometry geometry; /* SF_DIM_3D; SF_SILO_RECT: L, W, H, orifice [y0, y0 + D] on x = L;
                         * SF_SILO_CYL: diameter L, window arc W, H, orifice heights; g */
  double d, dispersion; /* mean diameter (m); radii uniform in d/2 (1 +- dispersion/2) */
  double rho_p;         /* kg/m^3 */
  double friction_particle, friction_wall;
  double dt, theta, tolerance; /* Moreau–Jean step (s), theta, true-residual tolerance */
  int max_iterations, threads;
  int parallel_min_contacts; /* serial sweeps below this many contacts (default 4000); the
                              * results are the same bits for any thread count either way */
  int particles;
  uint64_t seed;
  double settle_energy; /* settled when KE per sphere < settle_energy m g d (default 1e-4) */
  int settle_max_steps; /* deposition cap (default 20000) */
} sf_sphere_silo_params;

/* Defaults: the experiment's beads in a small thin silo (d = 1.129 mm, dispersion 0.2,
 * rho_p 2500, mu = 0.4, mu_w = 0.5, dt = 0.2 ms, theta 1, tolerance 1e-3, cap 200,
 * L = 40 mm, W = 3.5 mm, H = 60 mm, y0 = 5 mm, D = 6 mm, 600 spheres, seed 1). */
sf_sphere_silo_params sf_sphere_silo_default_params(void);
/* The same beads and solver in a small cylindrical silo: diameter L = 20 mm, window of arc
 * W = 8 mm and heights [3, 9] mm (y0 = 3 mm, D = 6 mm), H = 40 mm, 600 spheres. */
sf_sphere_silo_params sf_sphere_silo_cylinder_default_params(void);

typedef struct sf_sphere_silo sf_sphere_silo;

/* A closed silo (door on) with its walls and no spheres. SF_ERR_INPUT (message: the
 * parameter and its accepted range) on a geometry that is not a 3D thin rectangular or
 * cylindrical silo, a window that does not fit in the wall (cylinder: an arc W of at least
 * the circumference pi L, heights widened by rho outside [-2 rho, H]), d <= 0, dispersion
 * outside [0, 1], or more spheres than the lattice holds below H; SF_ERR_NOMEM. */
sf_status sf_sphere_silo_create(const sf_sphere_silo_params *p, sf_sphere_silo **out,
                                sf_error *err);
void sf_sphere_silo_destroy(sf_sphere_silo **silo);
sf_spheres *sf_sphere_silo_world(sf_sphere_silo *silo);
const sf_sphere_silo_params *sf_sphere_silo_get_params(const sf_sphere_silo *silo);
/* rho = d_M / 2, the walls' edge radius, m; the outlet plane x_out (cylinder: L + 2 rho, the
 * outlet radius R + 2 rho along the window's centre line), m. */
double sf_sphere_silo_rho(const sf_sphere_silo *silo);
double sf_sphere_silo_x_out(const sf_sphere_silo *silo);

typedef struct sf_sphere_deposit_info {
  int steps;            /* steps of settling */
  double energy;        /* final KE per sphere / (m g d) */
  bool settled;         /* below settle_energy before the cap */
  double column_height; /* highest sphere top, m */
} sf_sphere_deposit_info;

/* The deposition above (the silo must be empty). SF_ERR_NUMERIC from a failed step. */
sf_status sf_sphere_silo_deposit(sf_sphere_silo *silo, sf_sphere_deposit_info *info, sf_error *err);
/* The same, polling *stop (may be NULL) between steps: when it is set the deposition stops
 * with SF_ERR_INTERRUPTED (the silo is left part-deposited: destroy it). */
sf_status sf_sphere_silo_deposit_until(sf_sphere_silo *silo, volatile sig_atomic_t *stop,
                                       sf_sphere_deposit_info *info, sf_error *err);

/* Removes the door: the window opens (the discharge's t = 0 is the world's time now). */
void sf_sphere_silo_open(sf_sphere_silo *silo);
bool sf_sphere_silo_is_open(const sf_sphere_silo *silo);

/* A sphere that left in a step: its index, mass (kg), and centre (m) and velocity (m/s) after
 * the world step, before its re-insertion (the centre is beyond x_out). */
typedef struct sf_sphere_silo_exit {
  int index;
  double m, x[3], v[3];
} sf_sphere_silo_exit;

typedef struct sf_sphere_silo_step_info {
  sf_spheres_step_stats world;
  int spheres_out; /* spheres beyond the outlet after the step (each re-inserted) */
  const sf_sphere_silo_exit *exits; /* spheres_out of them, owned by the silo (valid until the
                                     * next step) */
  double mass_out;                  /* their mass, kg */
  double max_overlap; /* largest overlap of a re-inserted sphere with any sphere (<= 0), m */
} sf_sphere_silo_step_info;

/* One world step, then the spheres beyond the outlet plane counted and re-inserted (top of
 * this file). SF_ERR_NUMERIC from the world step or when a sphere cannot be re-inserted below
 * the walls' top. */
sf_status sf_sphere_silo_step(sf_sphere_silo *silo, sf_sphere_silo_step_info *info, sf_error *err);

typedef struct sf_sphere_silo_counters {
  double t_open;       /* world time of the opening, s (0 before) */
  double mass_out;     /* cumulative mass out since the opening, kg */
  int64_t spheres_out; /* cumulative count */
  int64_t reinserted;  /* cumulative; equal to spheres_out */
  double t_last_out;   /* world time of the last step that let a sphere out (t_open before), s */
} sf_sphere_silo_counters;
const sf_sphere_silo_counters *sf_sphere_silo_get_counters(const sf_sphere_silo *silo);

/* Clogged: open, and no sphere out for more than `window` seconds of world time (the last
 * one out, or the opening, is more than window ago). */
bool sf_sphere_silo_clogged(const sf_sphere_silo *silo, double window);

/* ---- State for checkpoints and the packing cache (sphere_silo_state.c) ------------------ */

/* The silo's RNG (re-insertion draws); its state belongs to a bit-identical restart. */
sf_rng *sf_sphere_silo_rng(sf_sphere_silo *silo);
/* Puts back counters read from a checkpoint; open: the window is open (door off). */
void sf_sphere_silo_set_counters(sf_sphere_silo *silo, const sf_sphere_silo_counters *counters,
                                 bool open);

/* Writes into / reads from a checkpoint (checkpoint.h) everything a bit-identical restart
 * needs: the spheres (spheres/x, v, w: 3 per sphere; spheres/r), the warm-start contacts
 * (contacts/i, j, rn, rt: 3 per contact), the RNG state (rng), the world's t, step and capped
 * steps, and the counters with the open flag (silo/...). Reading checks the counts against
 * the silo (the case's particles), the values for finiteness and ranges: a bad state is
 * SF_ERR_IO naming the file. */
sf_status sf_sphere_silo_write_state(sf_sphere_silo *silo, sf_checkpoint_writer *w, sf_error *err);
sf_status sf_sphere_silo_read_state(sf_sphere_silo *silo, sf_checkpoint_reader *r, sf_error *err);

/* The packing cache's name of this silo's deposit: an FNV-1a hash of every parameter the
 * deposit depends on (geometry, grains, friction, numerics, particles, seed, settling rule),
 * the entry is <cache_dir>/sphere-packing-<the hash in 16 hex digits>.h5. */
uint64_t sf_sphere_silo_packing_key(const sf_sphere_silo *silo);
/* The deposition through the cache: with cache_dir non-NULL, a usable entry of this silo's
 * key is read instead of depositing (*from_cache true; the state is then bit for bit the
 * one the deposition left, RNG included), otherwise the silo deposits and the result is
 * stored there (a failure to store is logged, not an error). An unusable entry is logged
 * and deposited again. *stop (may be NULL) is polled as by sf_sphere_silo_deposit_until
 * (nothing is cached then). */
sf_status sf_sphere_silo_deposit_cached(sf_sphere_silo *silo, const char *cache_dir, sf_logger *log,
                                        volatile sig_atomic_t *stop, sf_sphere_deposit_info *info,
                                        bool *from_cache, sf_error *err);

/* The mean flow rate (M(t2) - M(t1)) / (t2 - t1), kg/s, of two readings of the cumulative
 * mass out at times t1 < t2 (NaN when t2 <= t1). */
double sf_sphere_silo_flow_rate(double mass1, double t1, double mass2, double t2);

/* Total mass of the spheres, kg. */
double sf_sphere_silo_total_mass(sf_sphere_silo *silo);

#endif
