/* siloflow.h — the whole public interface of libsiloflow in one include.
 *
 * siloflow simulates and analyses the discharge of granular material from a silo through a
 * lateral orifice (docs/model.md): a continuum mu(I) solver with a VOF free surface, a contact
 * dynamics solver of rigid disks (and of spheres in 3D), and the analysis of their results. The
 * headers, by layer (each uses only the ones above it; docs/architecture.md):
 *
 *   core       status, assert, log, arena, rng, hash, types, table, case, init
 *   io         csv (and the CSV table reader), vtk, checkpoint, figure
 *   grid       multigrid (the generic driver and the variable-coefficient diffusion operator),
 *              stag (the staggered grid on PETSc's DMStag, its Poisson and viscous solves)
 *   geometry   geometry (the silo, its orifice, the flow-rate scalings), shapes3d (3D walls)
 *   continuum  continuum, vof, stag_step (the Navier–Stokes time step on the staggered grid),
 *              stag_flow (the mu(I) granular flow with VOF on the staggered grid)
 *   discrete   contact, discrete, silo_discrete (disks); contact3d, spheres, sphere_silo (spheres)
 *   analysis   steady, diagnostics, coarse_grain (disks), coarse_grain3d (spheres), streamline,
 *              fit, predict
 *
 * Ownership: an object made by sf_X_create is destroyed by sf_X_destroy(&p), which sets p to
 * NULL; memory a function hands back is the caller's only where its comment says so
 * ("caller owns it", "destroy with ..."); pointers into an object (fields, bodies, columns)
 * stay valid until it is destroyed or, where said, until its next step. Solvers allocate from
 * the arena given at creation and never after. Every fallible function returns an sf_status
 * and fills an sf_error with a message. Call sf_init() once at start-up. */
#ifndef SILOFLOW_SILOFLOW_H
#define SILOFLOW_SILOFLOW_H

#include "siloflow/arena.h"
#include "siloflow/assert.h"
#include "siloflow/case.h"
#include "siloflow/checkpoint.h"
#include "siloflow/coarse_grain.h"
#include "siloflow/coarse_grain3d.h"
#include "siloflow/contact.h"
#include "siloflow/contact3d.h"
#include "siloflow/continuum.h"
#include "siloflow/csv.h"
#include "siloflow/diagnostics.h"
#include "siloflow/discrete.h"
#include "siloflow/figure.h"
#include "siloflow/fit.h"
#include "siloflow/geometry.h"
#include "siloflow/hash.h"
#include "siloflow/init.h"
#include "siloflow/log.h"
#include "siloflow/multigrid.h"
#include "siloflow/predict.h"
#include "siloflow/rng.h"
#include "siloflow/shapes3d.h"
#include "siloflow/silo_discrete.h"
#include "siloflow/sphere_silo.h"
#include "siloflow/spheres.h"
#include "siloflow/stag.h"
#include "siloflow/stag_flow.h"
#include "siloflow/stag_step.h"
#include "siloflow/status.h"
#include "siloflow/steady.h"
#include "siloflow/streamline.h"
#include "siloflow/table.h"
#include "siloflow/types.h"
#include "siloflow/vof.h"
#include "siloflow/vtk.h"

#endif
