/* run_spheres_diag.h — the diagnostics of the 3D sphere run (run_spheres.c; docs/discrete-3d.md,
 * "The run"): coarse-grained slab fields, outlet profiles over the steady window, free-surface
 * profiles and the stagnant zone, with the analysis of coarse_grain3d.h.
 *
 * Field grid: cells of about d on (x, y): nx = round(L / d) cells of L / nx over [0, L], as
 * many rows of the same height as cover 1.05 times the deposited column's top (the 2D
 * driver's grid). Three slabs along z: the mid-plane [W/2 - d/2, W/2 + d/2] (suffix _mid), the
 * front wall [0, d/2] (_front) and the whole thickness [0, W] (_avg).
 *
 * Window sums (diagnostics.h, SF_SPHERE_INTERVALS intervals of [0, T]): the mid-plane and
 * whole-thickness sums (coarse_grain3d.h) every SF_SPHERE_FIELD_EVERY steps, and after every
 * step the crossings of the spheres out: each at its centre on the outlet plane x_out, traced
 * back along its velocity from its position after the step, binned over the window (y in
 * [y0, y0 + D], output.outlet_bins bins; the thickness-averaged profile and the (y, z) map
 * with round(W / d) bins across the thickness), as rates (the step's sums over dt); crossings
 * outside [y0, y0 + D] are summed apart. All of it is in the checkpoint. */
#ifndef SF_RUN_RUN_SPHERES_DIAG_H
#define SF_RUN_RUN_SPHERES_DIAG_H

#include <stdbool.h>
#include <stdint.h>

#include "io/summary.h"
#include "siloflow/case.h"
#include "siloflow/checkpoint.h"
#include "siloflow/log.h"
#include "siloflow/sphere_silo.h"

enum { SF_SPHERE_FIELD_EVERY = 10, SF_SPHERE_INTERVALS = 40 };

typedef struct sf_sphere_diag sf_sphere_diag;

/* The solid fraction of the box x in [x0, x1], y in [y0, y1], z in [0, W]: the spheres' volume
 * inside it (exact sphere–box volumes) over its volume. */
double sf_sphere_diag_box_fraction(sf_sphere_silo *silo, double x0, double x1, double y0,
                                   double y1);

/* The diagnostics of a run of `steps` steps ending at T (s) in dir, the grid sized on
 * column_top (m); phi_b the bulk fraction (surface fill heights, the grain cells). On
 * resume the window sums, indices and surface rows are read from checkpoint (path) and the
 * outputs (fields.pvd, surface.csv) continued, else started. */
sf_status sf_sphere_diag_create(sf_sphere_diag **out, const sf_case *c, sf_sphere_silo *silo,
                                const char *dir, double column_top, double phi_b, int64_t steps,
                                double T, const char *checkpoint, sf_error *err);
void sf_sphere_diag_destroy(sf_sphere_diag **d);

/* After step number `step` (done), covering [t0, t1]: crossings every step, field sums every
 * SF_SPHERE_FIELD_EVERY steps. */
void sf_sphere_diag_after_step(sf_sphere_diag *d, const sf_sphere_silo_step_info *si, double t0,
                               double t1, int64_t step);
/* The snapshot (output.field_interval) and the surface profile (output.surface_interval) due
 * at time t, if any. */
sf_status sf_sphere_diag_outputs_due(sf_sphere_diag *d, double t, double dt, sf_error *err);

/* Into a checkpoint being written: the window sums, indices and surface rows (flushes
 * surface.csv). */
sf_status sf_sphere_diag_write_state(sf_sphere_diag *d, sf_checkpoint_writer *w, sf_error *err);

/* At the end, over [w0, w1] (the steady window, or the whole run when found is false):
 * outlet_profile.csv, outlet_map.csv, fields/fields_steady.vti, stagnant.csv (found only) and
 * the summary's outlet and stagnant-zone keys into j. Closes surface.csv. */
sf_status sf_sphere_diag_results(sf_sphere_diag *d, bool found, double w0, double w1, cJSON *j,
                                 sf_error *err);

#endif
