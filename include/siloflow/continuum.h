/* continuum.h — the mu(I) Navier–Stokes solver with a VOF free surface (docs/model.md §2).
 *
 * Equations (dimensionless: rho_grains = g = L = 1; lengths in L, times in sqrt(L/g),
 * velocities in sqrt(g L), pressures and stresses in rho g L, viscosities in rho sqrt(g) L^1.5):
 *
 *   div u = 0
 *   rho (du/dt + u . grad u) = -grad p + div(2 eta D) + rho g - beta u
 *
 * with rho = f + (1 - f) rho_light (f the VOF grain fraction), eta = f eta_grains(I) +
 * (1 - f) eta_light, eta_grains = min(max(mu(I) p+ / (sqrt2 D2), eta_min d^1.5), eta_max),
 * mu(I) = mu_s + dmu / (I0 / I + 1), I = d sqrt2 D2 / sqrt(p+), and the pseudo-3D side-wall
 * friction f_w = -beta u, beta = F / max(|u_pred| - dt F / rho, u_eps), F = f 2 mu_w p+ / W
 * (0 in pure 2D), on the diagonal of the implicit momentum operator; u_pred = u* + dt g is the
 * friction-free prediction, so beta reproduces an exact implicit Coulomb step where viscous
 * coupling is weak and holds material at rest (|u| <= u_eps) where friction can stop it.
 * Where a cell slides (friction at the Coulomb limit) the friction's change with the pressure,
 * k (p^(n+1) - p^n) u_hat (k = f 2 mu_w / W), is carried by the projection, so the sliding
 * velocity feels the friction of the new pressure (friction_implicit_p, friction.c).
 *
 * Discretisation (docs/continuum.md): uniform square cells h = L / nx, collocated cell-centred
 * velocity and pressure plus exactly projected face velocities (approximate projection, as in
 * Basilisk's centered.h); Bell–Colella–Glaz second-order advection of momentum; implicit viscous
 * solve of the coupled (u, v) system with the full stress and the friction on the diagonal;
 * variable-density pressure Poisson; both by the generic multigrid driver (multigrid.h) as the
 * preconditioner of BiCGStab. VOF advection by vof.h.
 *
 * Storage: every cell-centred field has SF_CONTINUUM_GHOSTS = 2 ghost layers (the layout of
 * vof.h): cell (i, j) is field[sf_continuum_index(nx, i, j)]. Face velocities follow vof.h:
 * uf[j (nx + 1) + i] on the x-face x = i h, vf[j nx + i] on the y-face y = j h, no ghosts.
 *
 * Nothing allocates after sf_continuum_create (everything comes from the arena given there).
 * The solver never prints; it logs through an optional sf_logger. Results are deterministic
 * and independent of the number of OpenMP threads (every sum is formed in a fixed order). */
#ifndef SILOFLOW_CONTINUUM_H
#define SILOFLOW_CONTINUUM_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "siloflow/arena.h"
#include "siloflow/case.h"
#include "siloflow/geometry.h"
#include "siloflow/log.h"
#include "siloflow/multigrid.h"
#include "siloflow/status.h"
#include "siloflow/types.h"

#define SF_CONTINUUM_GHOSTS 2

/* The geometry and boundary conditions of the domain [0, L] x [0, H]. */
typedef enum {
  /* Silo: no-slip walls left, bottom and right, except the orifice on the right wall
   * (y0 <= y <= y0 + D: p = 0, zero normal gradient of velocity); top: p = 0, zero normal
   * gradient of velocity (the light fluid flows in and out freely). */
  SF_SETUP_SILO,
  /* Closed box: no-slip on all four sides; the top wall moves with u = lid_velocity
   * (lid-driven cavity when lid_velocity != 0). */
  SF_SETUP_BOX,
  /* Channel periodic in x: no-slip floor; the top is a no-slip wall (plane Poiseuille) or,
   * with top_open, a free surface p = 0 with zero normal velocity gradient (inclined plane,
   * Hele-Shaw sliding layer; tilt the gravity vector for a slope). */
  SF_SETUP_CHANNEL
} sf_continuum_setup;

typedef enum {
  SF_RHEOLOGY_MU_I,     /* mu(I) as docs/model.md §2 */
  SF_RHEOLOGY_NEWTONIAN /* constant viscosity newtonian_viscosity (validation) */
} sf_continuum_rheology;

/* All parameters, dimensionless (units above). Start from sf_continuum_default_params(). */
typedef struct sf_continuum_params {
  sf_continuum_setup setup;
  int nx;         /* cells across L; ny = round(H / h). Multigrid coarsens while both
                   * counts are even: choose nx with a large power-of-2 factor */
  sf_real L, H;   /* domain width and height, length unit (silo: L = 1, H = 4) */
  sf_real gx, gy; /* gravity, acceleration unit (default (0, -1)) */
  /* silo */
  sf_geometry silo;    /* the silo, lengths in the length unit: its orifice decides which
                        * faces of the wall x = L are open (sf_geometry_is_open: a face
                        * whose centre is strictly inside [y0, y0 + D]); D = 0 closes it */
  sf_real fill_height; /* initial column height h_p, length unit (grains below, f = 1) */
  /* box / channel */
  sf_real lid_velocity; /* box: tangential velocity of the top wall, velocity unit */
  bool top_open;        /* channel: free top (p = 0) instead of a no-slip wall */
  /* rheology */
  sf_continuum_rheology rheology;
  sf_real newtonian_viscosity; /* dense-phase viscosity for SF_RHEOLOGY_NEWTONIAN */
  sf_real d;                   /* grain diameter, length unit */
  sf_real mu_s, dmu, I0;       /* mu(I) law, dimensionless */
  sf_real eta_max;             /* viscosity cap, rho sqrt(g) L^1.5 (default 100) */
  sf_real eta_min;             /* viscosity floor, units of rho sqrt(g) d^1.5 (default 1) */
  sf_real light_density;       /* density of the light fluid / rho (default 1e-4) */
  sf_real light_viscosity;     /* viscosity of the light fluid, rho sqrt(g) L^1.5 (default 1e-5) */
  bool two_phase;              /* advect f with VOF (silo); false keeps f as initialised */
  bool advect_momentum;        /* false drops u . grad u (Stokes flow; uniform channel flows) */
  /* pseudo-3D side-wall friction */
  sf_real W;                /* thickness, length unit; 0 = pure 2D (no friction) */
  sf_real mu_w;             /* wall Coulomb friction coefficient */
  sf_real u_eps;            /* regularisation velocity of u/|u|, velocity unit (default 1e-4) */
  bool friction_implicit_p; /* sliding cells' friction implicit in the pressure (friction.c) */
  /* numerics */
  sf_real cfl;               /* advective CFL number (|u| dt / h), <= 0.5 with VOF (default 0.45) */
  sf_real dt_max;            /* time-step cap, time unit */
  sf_real dt_growth;         /* largest ratio dt_n / dt_(n-1) (default 1.1) */
  sf_real mg_tolerance;      /* pressure solve: max|div uf| <= mg_tolerance max|div uf*| (1e-6) */
  sf_real viscous_tolerance; /* viscous solve: max|r / diagonal| (a velocity increment) <=
                              * viscous_tolerance max|b / diagonal| (default 1e-4; from a case:
                              * max(100 mg_tolerance, 1e-4)). Measured effect on the reference
                              * discharge between 1e-6 and 1e-4: 1e-3 relative (docs) */
  int mg_max_cycles;         /* cap on preconditioned iterations per solve (default 50) */
  int threads;               /* OpenMP threads of the hot loops (num_threads clauses: the
                              * process-wide setting is never changed); 0 = the OpenMP default
                              * at creation */
} sf_continuum_params;

/* Defaults: the reference silo continuum-2d (nx 64, L 1, H 4, D 0.5, y0 0.1, h_p 3.9,
 * d 1/90, mu(I) with mu_s 0.4, dmu 0.28, I0 0.4, eta_max 100, pure 2D). */
sf_continuum_params sf_continuum_default_params(void);

/* Converts a case (SI, case.h) into dimensionless parameters: lengths / L, times / sqrt(L/g).
 * Errors: SF_ERR_INPUT (not a continuum case, or a value the solver cannot use). */
sf_status sf_continuum_params_from_case(const sf_case *c, sf_continuum_params *p, sf_error *err);

typedef struct sf_continuum sf_continuum;

/* Creates the solver, all memory from arena (freed with it). Fields start at rest, f = 1
 * below fill_height (silo) or everywhere (box, channel), p hydrostatic for that fill
 * (sf_continuum_init_rest). log may be NULL. Errors: SF_ERR_INPUT, SF_ERR_NOMEM. */
sf_status sf_continuum_create(const sf_continuum_params *p, sf_arena *arena, sf_logger *log,
                              sf_continuum **out, sf_error *err);
/* Forgets the solver (the arena owns the memory) and sets *s to NULL. */
void sf_continuum_destroy(sf_continuum **s);

/* Resets to rest: u = v = 0 on cells and faces, f = 1 below height (the half plane
 * y <= height, exact cut fractions), the discrete hydrostatic pressure of that density
 * (balances gravity face by face, so a closed column stays at rest), t = 0, step 0. */
void sf_continuum_init_rest(sf_continuum *s, sf_real height);

/* Statistics of one step. */
typedef struct sf_continuum_stats {
  long step;                /* index of the step just taken (1 for the first) */
  sf_real t;                /* time after the step, time unit */
  sf_real dt;               /* the step, time unit */
  sf_mg_stats viscous;      /* implicit momentum solve */
  sf_mg_stats pressure;     /* projection */
  sf_real u_max;            /* largest cell speed after the step, velocity unit */
  sf_real div_max;          /* largest |div uf| h^0 after the projection, 1/time unit */
  sf_real outflow;          /* grain area that left through the orifice in this step, length^2 */
  sf_real outflow_boundary; /* grain area that left through every boundary in this step */
  sf_real dilation;         /* VOF's dilation term of the step, length^2: to round-off,
                             * volume_after = volume_before - outflow_boundary + dilation */
} sf_continuum_stats;

/* One adaptive step: dt = min(cfl h / max|u|, VOF limit, dt_growth dt_prev, dt_max, t_stop - t).
 * Errors: SF_ERR_NUMERIC (NaN or velocity blow-up; the state is left as it was before the
 * step; the message gives time and step), SF_ERR_NOT_CONVERGED (the pressure solve ended
 * more than 1e3 times above its tolerance; milder misses, and any miss of the viscous solve,
 * are logged as warnings and visible in stats). The state is restored on every error. */
sf_status sf_continuum_step(sf_continuum *s, sf_continuum_stats *stats, sf_error *err);
/* Upper bound for the time after the next steps (the step is shortened to land on it);
 * +INFINITY (the default) for none. */
void sf_continuum_set_stop_time(sf_continuum *s, sf_real t_stop);

/* ---- Accessors ---- */
const sf_continuum_params *sf_continuum_get_params(const sf_continuum *s);
sf_real sf_continuum_time(const sf_continuum *s); /* time unit */
long sf_continuum_steps(const sf_continuum *s);   /* steps taken */
int sf_continuum_nx(const sf_continuum *s);
int sf_continuum_ny(const sf_continuum *s);
sf_real sf_continuum_h(const sf_continuum *s); /* cell side, length unit */

/* Index of cell (i, j) in a ghosted cell field, -2 <= i <= nx + 1, -2 <= j <= ny + 1. */
static inline size_t sf_continuum_index(int nx, int i, int j) {
  return (size_t)(j + SF_CONTINUUM_GHOSTS) * (size_t)(nx + 2 * SF_CONTINUUM_GHOSTS) +
         (size_t)(i + SF_CONTINUUM_GHOSTS);
}
/* (nx + 4) (ny + 4): values in a ghosted cell field. */
size_t sf_continuum_field_size(const sf_continuum *s);

typedef enum {
  SF_FIELD_U,   /* x-velocity, velocity unit */
  SF_FIELD_V,   /* y-velocity, velocity unit */
  SF_FIELD_P,   /* pressure, rho g L */
  SF_FIELD_F,   /* grain fraction in [0, 1] */
  SF_FIELD_ETA, /* viscosity of the last step, rho sqrt(g) L^1.5 */
  SF_FIELD_I,   /* inertial number of the last step (0 where f = 0) */
  SF_FIELD_RHO, /* density of the last step, rho */
  SF_FIELD_COUNT
} sf_continuum_field_id;

/* Read-only ghosted cell field (valid until the next step). */
const sf_real *sf_continuum_field(const sf_continuum *s, sf_continuum_field_id which);
/* Writable ghosted cell field for set-ups and tests (u, v, p, f). After changing f call
 * sf_continuum_fields_changed. */
sf_real *sf_continuum_field_mut(sf_continuum *s, sf_continuum_field_id which);
/* Recomputes what depends on the fields (ghosts, face velocities from cells when
 * faces_from_cells, density and viscosity) after a caller changed them. */
void sf_continuum_fields_changed(sf_continuum *s, bool faces_from_cells);
/* Face velocities (layout above), velocity unit. */
const sf_real *sf_continuum_uf(const sf_continuum *s);
const sf_real *sf_continuum_vf(const sf_continuum *s);

/* Grain area sum f h^2, length^2 (times W, or times the thickness, for a volume). */
sf_real sf_continuum_grain_volume(const sf_continuum *s);
/* Grain area that left through the orifice in the last step (VOF face fluxes), length^2. */
sf_real sf_continuum_last_outflow(const sf_continuum *s);
/* Per-face grain areas that left through the right wall in the last step, ny values
 * (face j); non-zero only on orifice faces. NULL before the first step or without VOF. */
const sf_real *sf_continuum_last_right_fluxes(const sf_continuum *s);
/* True for the right-wall faces j that are open (orifice); false elsewhere. */
bool sf_continuum_is_orifice_face(const sf_continuum *s, int j);

/* ---- Checkpoint: the complete state (all evolving arrays, t, step, dt) as bytes ---- */
size_t sf_continuum_state_size(const sf_continuum *s);
/* Writes state_size bytes into buf. */
void sf_continuum_state_save(const sf_continuum *s, void *buf);
/* Restores a state saved by a solver with the same parameters (bit-identical continuation).
 * Errors: SF_ERR_INPUT when size or grid do not match. */
sf_status sf_continuum_state_load(sf_continuum *s, const void *buf, size_t size, sf_error *err);
/* FNV-1a hash (hash.h) of the step count, the time and every evolving array of the state:
 * equal for bit-identical states (summary.json `state_hash`, the answer files). */
uint64_t sf_continuum_state_hash(const sf_continuum *s);

#endif
