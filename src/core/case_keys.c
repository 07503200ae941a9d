/* case_keys.c — the key table of the case file: one entry per key.
 *
 * Every key has a type, a default (as text, as a case file writes it), a unit, an accepted
 * closed range, a one-line doc and its offset inside sf_case. The parser, `--set`, the
 * writer, `siloflow cases --keys`, docs/cases.md and the man page are all driven by it.
 *
 * The defaults are the continuum reference case of docs/model.md section 2 in SI units with
 * L = 1 m and g = 9.81 m/s^2: a pure 2D mu(I) silo of width L filled to h_p = 3.9 L in a
 * domain of height 4 L, orifice D = 0.5 L with its lower edge at y0 = 0.1 L, grains
 * d = L/90, mu_s = 0.4, dmu = 0.28, I0 = 0.4, viscosity cap eta_max = 100 rho sqrt(g) L^1.5,
 * 64 cells across L, run to t_end = 2.5543 s (just over 8 sqrt(L/g) = 2.5542 s).
 *
 * Choices that docs/model.md leaves open, documented here and in docs/cases.md:
 *  - eta_min = 1 in units of rho sqrt(g) d^1.5: docs/model.md's "customary" floor rho d^1.5
 * sqrt(g), the mu(I) viscosity mu p / (sqrt(2) D2) at I ~ mu and a pressure of one grain layer (p =
 * rho g d). With d = L/90 it is 1.2e-3 rho sqrt(g) L^1.5, 1e5 times below eta_max and about 50
 * times below the viscosity of the flowing bulk (~0.05).
 *  - Light fluid 1e-3 rho and 1e-4 rho sqrt(g) L^1.5: the denser values that docs/model.md allows
 *    for robustness (the reference implementation used 1e-4 and 1e-5).
 *  - Ranges are physical, not numerical limits: lengths strictly positive (1 nm or 1 um
 *    lower bound, because a closed range is stored) except W and y0, which may be 0;
 *    friction coefficients in [0, 2]; grid cells in [8, 4096]. */
#include <stddef.h>

#include "core/case_internal.h"

#define K(sec, member) offsetof(sf_case, sec.member)

/* Bounds used several times. */
#define SF_LEN_MAX 1e4 /* 10 km: far above any silo */
#define SF_TIME_MAX 1e9

static const sf_key keys[] = {
    /* [case] */
    {"case", "name", SF_KEY_STRING, SF_UNIT_NONE, "case", 0, 0, "63",
     "short name (letters, digits, '.', '_', '+', '-'), used in the default run directory; a case "
     "file without it is named after the file (both)",
     K(info, name)},
    {"case", "description", SF_KEY_STRING, SF_UNIT_NONE, "siloflow case", 0, 0, "180",
     "one-line description shown by `siloflow cases` (both)", K(info, description)},

    /* [model] */
    {"model", "type", SF_KEY_ENUM, SF_UNIT_NONE, "continuum", 0, 0, "continuum|discrete",
     "model: continuum (mu(I) Navier-Stokes with VOF) or discrete (contact dynamics: disks in 2D, "
     "spheres in 3D)",
     K(model, kind)},
    {"model", "dimension", SF_KEY_ENUM, SF_UNIT_NONE, "2", 0, 0, "2|pseudo-3d|3",
     "2 = pure 2D, pseudo-3d = thickness-averaged with side-wall friction (continuum), 3 = 3D "
     "(discrete: spheres in the thin rectangular or the cylindrical silo; refused for the "
     "continuum)",
     K(model, dimension)},

    /* [geometry] */
    {"geometry", "shape", SF_KEY_ENUM, SF_UNIT_NONE, "rect", 0, 0, "rect|cyl",
     "silo cross-section: rect = rectangular L x W, cyl = vertical tube of diameter L with a "
     "lateral window of arc length W (cyl: discrete 3D only)",
     K(geometry, shape)},
    {"geometry", "L", SF_KEY_REAL, SF_UNIT_LENGTH, "1", 1e-6, SF_LEN_MAX, NULL,
     "silo width L along x, normal to the orifice wall; the diameter of the cylinder (both; "
     "discrete: 3 D by convention)",
     K(geometry, L)},
    {"geometry", "H", SF_KEY_REAL, SF_UNIT_LENGTH, "4", 1e-6, SF_LEN_MAX, NULL,
     "height of the computational domain (continuum) or of the silo's walls (discrete 3D: the "
     "deposition lattice and re-insertion stay below it; the 2D disks' walls follow from "
     "particles)",
     K(geometry, H)},
    {"geometry", "W", SF_KEY_REAL, SF_UNIT_LENGTH, "0", 0, SF_LEN_MAX, NULL,
     "silo thickness W between front and back walls, or the window's arc length on the "
     "cylinder's inner face; 0 in pure 2D (continuum pseudo-3d and discrete 3D need W > 0)",
     K(geometry, W)},
    {"geometry", "fill_height", SF_KEY_REAL, SF_UNIT_LENGTH, "3.9", 1e-6, SF_LEN_MAX, NULL,
     "initial height h_p of the granular column, at rest (continuum)", K(geometry, fill_height)},
    {"geometry", "g", SF_KEY_REAL, SF_UNIT_ACCEL, "9.81", 1e-3, 1e3, NULL,
     "gravitational acceleration (both)", K(geometry, g)},

    /* [orifice] */
    {"orifice", "D", SF_KEY_REAL, SF_UNIT_LENGTH, "0.5", 1e-6, SF_LEN_MAX, NULL,
     "orifice height D along y, in the wall x = L, spanning the whole thickness (both)",
     K(orifice, D)},
    {"orifice", "y0", SF_KEY_REAL, SF_UNIT_LENGTH, "0.1", 0, SF_LEN_MAX, NULL,
     "height of the orifice's lower edge above the floor (both; discrete: 3.5 d_M)",
     K(orifice, y0)},

    /* [material] */
    {"material", "d", SF_KEY_REAL, SF_UNIT_LENGTH, "0.011111111111111112", 1e-9, 1e2, NULL,
     "mean grain diameter (continuum: enters I = d sqrt(2) D2 / sqrt(p/rho); discrete: mean disk "
     "diameter)",
     K(material, d)},
    {"material", "rho_p", SF_KEY_REAL, SF_UNIT_DENSITY, "1500", 1e-6, 1e5, NULL,
     "grain density; the continuum's fluid has the bulk density rho_p phi_b (both)",
     K(material, rho_p)},
    {"material", "phi_b", SF_KEY_REAL, SF_UNIT_NONE, "1", 0.01, 1, NULL,
     "bulk packing fraction: the continuum's bulk density is rho_p phi_b, and results are "
     "scaled by rho_p phi_b (discrete: a placeholder, measured by the solver)",
     K(material, phi_b)},
    {"material", "mu_s", SF_KEY_REAL, SF_UNIT_NONE, "0.4", 0, 2, NULL,
     "static friction coefficient of mu(I) = mu_s + dmu / (I0/I + 1) (continuum)",
     K(material, mu_s)},
    {"material", "dmu", SF_KEY_REAL, SF_UNIT_NONE, "0.28", 0, 2, NULL,
     "friction increase mu_2 - mu_s of the mu(I) law (continuum)", K(material, dmu)},
    {"material", "I0", SF_KEY_REAL, SF_UNIT_NONE, "0.4", 1e-6, 100, NULL,
     "inertial number scale I0 of the mu(I) law (continuum)", K(material, I0)},
    {"material", "eta_max", SF_KEY_REAL, SF_UNIT_NONE, "100", 1e-6, 1e12, NULL,
     "viscosity cap, in units of rho sqrt(g) L^1.5 (continuum)", K(material, eta_max)},
    {"material", "eta_min", SF_KEY_REAL, SF_UNIT_NONE, "1", 0, 1e6, NULL,
     "viscosity floor where D2 -> 0 or p <= 0, in units of rho sqrt(g) d^1.5 (continuum)",
     K(material, eta_min)},
    {"material", "mu_w", SF_KEY_REAL, SF_UNIT_NONE, "0.1", 0, 2, NULL,
     "side-wall Coulomb friction, body force -2 mu_w p/W u/|u| (continuum pseudo-3d only)",
     K(material, mu_w)},
    {"material", "light_density_ratio", SF_KEY_REAL, SF_UNIT_NONE, "0.001", 1e-8, 1, NULL,
     "density of the light fluid above the grains / rho (continuum)",
     K(material, light_density_ratio)},
    {"material", "light_viscosity", SF_KEY_REAL, SF_UNIT_NONE, "0.0001", 1e-12, 1e3, NULL,
     "viscosity of the light fluid, in units of rho sqrt(g) L^1.5 (continuum)",
     K(material, light_viscosity)},
    {"material", "dispersion", SF_KEY_REAL, SF_UNIT_NONE, "0.2", 0, 1, NULL,
     "diameters uniform in [d (1 - dispersion/2), d (1 + dispersion/2)] (discrete)",
     K(material, dispersion)},
    {"material", "friction_particle", SF_KEY_REAL, SF_UNIT_NONE, "0.4", 0, 2, NULL,
     "disk-disk Coulomb friction coefficient (discrete)", K(material, friction_particle)},
    {"material", "friction_wall", SF_KEY_REAL, SF_UNIT_NONE, "0.5", 0, 2, NULL,
     "disk-wall Coulomb friction coefficient (discrete)", K(material, friction_wall)},
    {"material", "restitution", SF_KEY_REAL, SF_UNIT_NONE, "0", 0, 1, NULL,
     "normal restitution coefficient, 0 = perfectly inelastic as in the reference model (discrete)",
     K(material, restitution)},

    /* [numerics] */
    {"numerics", "cells", SF_KEY_INT, SF_UNIT_NONE, "64", 8, 4096, NULL,
     "grid cells across L; square cells, so H/L times more along y (continuum)",
     K(numerics, cells)},
    {"numerics", "t_end", SF_KEY_REAL, SF_UNIT_TIME, "2.5543", 1e-9, SF_TIME_MAX, NULL,
     "simulated end time (both; discrete uses it when steps = 0)", K(numerics, t_end)},
    {"numerics", "cfl", SF_KEY_REAL, SF_UNIT_NONE, "0.5", 1e-3, 1, NULL,
     "advective CFL number of the adaptive time step (continuum)", K(numerics, cfl)},
    {"numerics", "dt_max", SF_KEY_REAL, SF_UNIT_TIME, "0.01", 1e-12, 1e3, NULL,
     "cap on the adaptive time step (continuum)", K(numerics, dt_max)},
    {"numerics", "mg_tolerance", SF_KEY_REAL, SF_UNIT_NONE, "1e-06", 1e-14, 0.1, NULL,
     "relative residual tolerance of the multigrid Poisson and viscous solves (continuum)",
     K(numerics, mg_tolerance)},
    {"numerics", "mg_max_cycles", SF_KEY_INT, SF_UNIT_NONE, "50", 1, 10000, NULL,
     "multigrid cycle cap per solve (continuum)", K(numerics, mg_max_cycles)},
    {"numerics", "engine", SF_KEY_ENUM, SF_UNIT_NONE, "collocated", 0, 0, "collocated|staggered",
     "continuum discretisation: collocated (docs/continuum.md) or staggered (MAC grid on PETSc, "
     "runs on N MPI ranks under mpirun; docs/continuum-staggered.md) (continuum)",
     K(numerics, engine)},
    {"numerics", "dt", SF_KEY_REAL, SF_UNIT_TIME, "0.0005", 1e-9, 1, NULL,
     "contact-dynamics time step (discrete)", K(numerics, dt)},
    {"numerics", "dt_star", SF_KEY_REAL, SF_UNIT_NONE, "0", 0, 1, NULL,
     "time step in grain units dt / sqrt(d/g); > 0 replaces numerics.dt (discrete; "
     "docs/discrete.md, "
     "Froude scaling)",
     K(numerics, dt_star)},
    {"numerics", "particles", SF_KEY_INT, SF_UNIT_NONE, "10000", 1, 10000000, NULL,
     "number of disks (2D) or spheres (3D), kept constant by re-inserting those that leave on "
     "top (discrete)",
     K(numerics, particles)},
    {"numerics", "steps", SF_KEY_INT, SF_UNIT_NONE, "20000", 0, 1e9, NULL,
     "time steps after the outlet opens; 0 = t_end / dt (discrete)", K(numerics, steps)},
    {"numerics", "nlgs_tolerance", SF_KEY_REAL, SF_UNIT_NONE, "0.0001", 1e-14, 0.1, NULL,
     "relative tolerance on impulses of the non-linear Gauss-Seidel (discrete)",
     K(numerics, nlgs_tolerance)},
    {"numerics", "nlgs_max_iterations", SF_KEY_INT, SF_UNIT_NONE, "500", 1, 1000000, NULL,
     "Gauss-Seidel iteration cap per time step (discrete)", K(numerics, nlgs_max_iterations)},
    {"numerics", "nlgs_residual", SF_KEY_REAL, SF_UNIT_NONE, "0", 0, 1, NULL,
     "true-residual stopping rule of the Gauss-Seidel (quad norm, docs/discrete.md); 0 = stop on "
     "nlgs_tolerance (discrete)",
     K(numerics, nlgs_residual)},
    {"numerics", "nlgs_residual_interval", SF_KEY_INT, SF_UNIT_NONE, "10", 1, 1000000, NULL,
     "Gauss-Seidel sweeps between true-residual checks (discrete)",
     K(numerics, nlgs_residual_interval)},
    {"numerics", "nlgs_skip_zero", SF_KEY_BOOL, SF_UNIT_NONE, "false", 0, 0, NULL,
     "with nlgs_residual > 0: update a contact whose impulse stayed 0 in its last 4 updates only "
     "every 8th sweep (discrete)",
     K(numerics, nlgs_skip_zero)},
    {"numerics", "theta", SF_KEY_REAL, SF_UNIT_NONE, "0.5", 0.5, 1, NULL,
     "theta of the Moreau-Jean time integrator (discrete)", K(numerics, theta)},
    {"numerics", "threads", SF_KEY_INT, SF_UNIT_NONE, "0", 0, 4096, NULL,
     "OpenMP threads; 0 = OMP_NUM_THREADS or all cores (both)", K(numerics, threads)},
    {"numerics", "ranks", SF_KEY_INT, SF_UNIT_NONE, "1", 1, 1048576, NULL,
     "MPI ranks of the run in a batch script: siloflow sweep --emit slurm requests them as "
     "--ntasks and starts the run with srun when more than 1 (both)",
     K(numerics, ranks)},
    {"numerics", "seed", SF_KEY_UINT64, SF_UNIT_NONE, "1", 0, 18446744073709551615.0, NULL,
     "random seed (discrete deposition, diameters) (both)", K(numerics, seed)},
    {"numerics", "max_memory", SF_KEY_REAL, SF_UNIT_MEMORY, "0", 0, 1e18, NULL,
     "memory a run may use, estimated from the grid or the disk count before anything is "
     "allocated; a larger case is refused; 0 = the machine's physical memory (both)",
     K(numerics, max_memory)},

    /* [output] */
    {"output", "field_interval", SF_KEY_REAL, SF_UNIT_TIME, "0.25", 0, SF_TIME_MAX, NULL,
     "simulated time between snapshots (continuum: fields; discrete: particles, force chains, "
     "coarse-grained fields); 0 = none (both)",
     K(output, field_interval)},
    {"output", "surface_interval", SF_KEY_REAL, SF_UNIT_TIME, "0.25", 0, SF_TIME_MAX, NULL,
     "simulated time between free-surface profiles (surface.csv); 0 = none (both)",
     K(output, surface_interval)},
    {"output", "particle_interval", SF_KEY_REAL, SF_UNIT_TIME, "0.1", 0, SF_TIME_MAX, NULL,
     "simulated time between particle dumps particles/*.vtp (discrete 3D; the 2D disks' follow "
     "field_interval); 0 = none",
     K(output, particle_interval)},
    {"output", "checkpoint_interval", SF_KEY_REAL, SF_UNIT_WALLTIME, "60", 0, 1e7, NULL,
     "wall-clock time between checkpoints; 0 = only at the end (both)",
     K(output, checkpoint_interval)},
    {"output", "outlet_bins", SF_KEY_INT, SF_UNIT_NONE, "20", 1, 10000, NULL,
     "bins across the orifice for the outlet profiles phi(y), u(y), v(y) (both)",
     K(output, outlet_bins)},
    {"output", "figures", SF_KEY_BOOL, SF_UNIT_NONE, "true", 0, 0, NULL,
     "render PNG figures with gnuplot at the end of the run (both)", K(output, figures)},
    {"output", "keep_checkpoint", SF_KEY_BOOL, SF_UNIT_NONE, "false", 0, 0, NULL,
     "keep checkpoint.h5 once the run has its result (exit status 0); by default it is removed "
     "then, and the run cannot be resumed; a run that ends without a result keeps it (both)",
     K(output, keep_checkpoint)},

    {NULL, NULL, SF_KEY_REAL, SF_UNIT_NONE, NULL, 0, 0, NULL, NULL, 0},
};

/* The source record of sf_case has one line slot per key. */
_Static_assert(sizeof keys / sizeof keys[0] - 1 <= SF_CASE_MAX_KEYS, "raise SF_CASE_MAX_KEYS");

const sf_key *sf_case_keys(void) {
  return keys;
}

const char *const *sf_case_sections(void) {
  static const char *const sections[] = {"case",     "model",    "geometry", "orifice",
                                         "material", "numerics", "output",   NULL};
  return sections;
}
