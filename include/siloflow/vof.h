/* vof.h — volume-of-fluid tracking of the grains' free surface on a uniform Cartesian grid.
 *
 * The field is the grain volume fraction f in [0, 1] (1 = grains, 0 = light fluid), one value
 * per square cell of side h. Each time step advects f with the face velocities of the flow:
 *
 *   * PLIC reconstruction: in every mixed cell the interface is the straight line
 *     mx X + my Y = alpha  (X, Y in [0, 1]: coordinates in the cell scaled by h, origin at the
 *     cell's lower-left corner), the grains on the side mx X + my Y <= alpha, |mx| + |my| = 1.
 *     The normal (mx, my) points from the grains into the light fluid; it comes from the
 *     mixed Youngs-centred scheme (MYC) of Aulisa, Manservisi, Scardovelli & Zaleski (2007),
 *     as in Basilisk's `mycs`; alpha is the exact inverse of the cut area (Scardovelli &
 *     Zaleski 2000), so the line cuts off exactly the area f h^2.
 *   * Conservative direction-split advection of Weymouth & Yue (2010, J. Comput. Phys. 229,
 *     2853): two sweeps (x then y on even steps, y then x on odd steps), each
 *         f <- f - (F_out - F_in) / h^2 + c (u_out - u_in) dt / h
 *     with geometric PLIC fluxes F (areas, i.e. volumes per unit thickness) and the
 *     indicator c = 1 if f > 1/2 else 0, frozen at the start of the step for both sweeps.
 *     This conserves sum f h^2 to round-off for a discretely divergence-free velocity. With
 *     |u| dt / h <= 1/2 on every face it keeps 0 <= f <= 1 except where both faces of a cell
 *     carry inflow in one sweep with CFL numbers summing to more than 1/2 (a compression of
 *     more than half a cell per step, far beyond any accurate time step); docs/vof.md.
 *
 * Storage (all arrays row-major, x fastest):
 *   f   : (nx + 4) (ny + 4) values with SF_VOF_GHOSTS = 2 ghost layers on each side; cell (i, j),
 *         0 <= i < nx, 0 <= j < ny, is f[(j + 2) (nx + 4) + (i + 2)] = f[sf_vof_index(nx, i, j)].
 *         Cell (i, j) covers [i h, (i + 1) h] x [j h, (j + 1) h] (the domain's origin is (0, 0)).
 *   uf  : (nx + 1) ny x-velocities, uf[j (nx + 1) + i] on the x-face x = i h between cells
 *         i - 1 and i, i = 0..nx, j = 0..ny-1 (no ghosts).
 *   vf  : nx (ny + 1) y-velocities, vf[j nx + i] on the y-face y = j h between cells j - 1 and j,
 *         i = 0..nx-1, j = 0..ny.
 * Units: any consistent set (the continuum solver is dimensionless); lengths in the unit of h,
 * velocities in length per time unit of dt; the boundary fluxes are areas (volume per unit
 * thickness of the 2D domain), in h's unit squared.
 *
 * Ghost cells of f follow one boundary condition per side (sf_vof_bc). They matter for the
 * interface normals next to the boundary and, on a side whose face velocity points into the
 * domain, for what enters. Nothing allocates after sf_vof_create.
 *
 * The context is not thread-safe: one context per concurrent field. The sweeps use OpenMP
 * over rows and are deterministic (independent of the thread count: every sum is formed
 * row by row in a fixed order). */
#ifndef SILOFLOW_VOF_H
#define SILOFLOW_VOF_H

#include <stdbool.h>
#include <stddef.h>

#include "siloflow/arena.h"
#include "siloflow/status.h"
#include "siloflow/types.h"

/* Number of ghost layers of f on every side. */
#define SF_VOF_GHOSTS 2

/* The sides of the rectangular domain, in the order of sf_vof_def.bc[]. */
typedef enum { SF_VOF_LEFT, SF_VOF_RIGHT, SF_VOF_BOTTOM, SF_VOF_TOP, SF_VOF_SIDES } sf_vof_side;

typedef enum {
  /* Solid wall: ghosts mirror the interior (ghost -1 = cell 0, ghost -2 = cell 1), a 90 degree
   * contact angle for the normals. Any inflow through it carries the ghost's f. */
  SF_VOF_BC_SYMMETRIC,
  /* Open boundary (orifice, top of the domain): ghosts copy the nearest interior cell
   * (zero normal gradient); material leaves with its PLIC flux; whatever flows IN through this
   * side carries the fraction `value` (e.g. 0: light fluid enters, grains never re-enter). */
  SF_VOF_BC_OUTFLOW,
  /* Ghosts hold the fixed fraction `value`; inflow carries `value`. */
  SF_VOF_BC_VALUE,
  /* Periodic: both opposite sides must be periodic, and the caller's face velocities on the two
   * sides must be equal (uf[j (nx+1) + 0] == uf[j (nx+1) + nx]). The flux through the first
   * face is then the flux through the last, so nothing is gained or lost. */
  SF_VOF_BC_PERIODIC
} sf_vof_bc_kind;

typedef struct sf_vof_bc {
  sf_vof_bc_kind kind;
  sf_real value; /* fraction for SF_VOF_BC_VALUE and for inflow through SF_VOF_BC_OUTFLOW, [0,1] */
} sf_vof_bc;

/* The definition of a VOF field. Start from sf_vof_default_def() and change what differs. */
typedef struct sf_vof_def {
  int nx, ny;                 /* cells in x and y, >= 2 each */
  sf_real h;                  /* cell side, length unit, > 0 */
  sf_vof_bc bc[SF_VOF_SIDES]; /* per side, indexed by sf_vof_side */
  sf_real max_cfl;            /* largest |u| dt / h accepted by sf_vof_advect; default 0.5:
                               * beyond it a cell's two outgoing strips overlap and f can
                               * leave [0, 1] */
  int threads;                /* OpenMP threads of the sweeps (num_threads clauses; the
                               * process-wide setting is never changed); 0 = the OpenMP
                               * default at creation (default 0) */
} sf_vof_def;

/* Volumes (areas in 2D, h's unit squared) that left through each boundary face during one
 * step, positive outward (negative where material entered). The arrays are owned by the
 * context and overwritten by the next sf_vof_advect. */
typedef struct sf_vof_fluxes {
  const sf_real *left;   /* [ny]: through x = 0, face j */
  const sf_real *right;  /* [ny]: through x = nx h, face j */
  const sf_real *bottom; /* [nx]: through y = 0, face i */
  const sf_real *top;    /* [nx]: through y = ny h, face i */
  sf_real outflow;       /* sum of the four arrays, area */
  sf_real dilation;      /* sum over cells of c div(u) dt h^2 (both sweeps), area: the volume
                          * the c term adds; round-off for a divergence-free field */
  /* Exactly (to round-off): volume_after = volume_before - outflow + dilation. */
} sf_vof_fluxes;

typedef struct sf_vof sf_vof;

/* nx x ny cells of side h, symmetric (wall) conditions on all four sides, max_cfl 0.5. */
sf_vof_def sf_vof_default_def(int nx, int ny, sf_real h);

/* Creates the context: checks def, allocates every scratch array once. With arena != NULL the
 * memory comes from the arena (freed with it; sf_vof_destroy then only forgets the context),
 * otherwise from malloc. Errors: SF_ERR_INPUT (bad sizes, h, bc), SF_ERR_NOMEM. */
sf_status sf_vof_create(const sf_vof_def *def, sf_arena *arena, sf_vof **out, sf_error *err);
/* Frees what the context allocated (nothing if it lives in an arena) and sets *vof to NULL. */
void sf_vof_destroy(sf_vof **vof);

/* The definition the context was created with. */
const sf_vof_def *sf_vof_get_def(const sf_vof *vof);

/* Index of cell (i, j) in a ghosted field of nx cells per row; i, j may be -2..n+1. */
static inline size_t sf_vof_index(int nx, int i, int j) {
  return (size_t)(j + SF_VOF_GHOSTS) * (size_t)(nx + 2 * SF_VOF_GHOSTS) +
         (size_t)(i + SF_VOF_GHOSTS);
}
/* Number of values in a ghosted field: (nx + 4) (ny + 4). */
size_t sf_vof_field_size(const sf_vof *vof);

/* Fills the two ghost layers (corners included) of f from its interior by the boundary
 * conditions. sf_vof_advect does this itself, before each sweep and at the end. */
void sf_vof_fill_ghosts(const sf_vof *vof, sf_real *f);

/* The largest dt that keeps |u| dt / h <= max_cfl on every face (time unit); +inf for u = 0. */
sf_real sf_vof_max_dt(const sf_vof *vof, const sf_real *uf, const sf_real *vf);

/* One time step of length dt (time unit): two sweeps whose order alternates with the parity of
 * step_index (even: x then y; odd: y then x). f (ghosted) is updated in place, its ghosts filled
 * on return. fluxes (may be NULL) receives the boundary outflow and dilation of the step.
 * Errors: SF_ERR_NUMERIC when |u| dt / h > max_cfl on some face (f is then unchanged; the
 * message gives the largest acceptable dt). Allocates nothing. */
sf_status sf_vof_advect(sf_vof *vof, sf_real *f, const sf_real *uf, const sf_real *vf, sf_real dt,
                        long step_index, sf_vof_fluxes *fluxes, sf_error *err);

/* Sum of f h^2 over the interior cells: the grain area (h's unit squared). Summed row by row
 * in a fixed order (deterministic). */
sf_real sf_vof_volume(const sf_vof *vof, const sf_real *f);
/* Smallest and largest interior f (for checks of boundedness). */
void sf_vof_range(const sf_vof *vof, const sf_real *f, sf_real *f_min, sf_real *f_max);

/* ---- Reconstruction, for drawing the interface and for diagnostics ---- */

/* PLIC line of every interior cell, arrays of nx ny values (no ghosts, index j nx + i): the cell
 * holds the grains where mx X + my Y <= alpha, X = x/h - i, Y = y/h - j in [0, 1],
 * |mx| + |my| = 1. Full and empty cells (f >= 1 - 1e-12, f <= 1e-12) get (mx, my) = (0, 0)
 * and alpha = +1 (full: every point satisfies the inequality) or -1 (empty).
 * Fills the ghosts of f first (f is modified only there). */
void sf_vof_reconstruct(const sf_vof *vof, sf_real *f, sf_real *mx, sf_real *my, sf_real *alpha);

/* The segment of the PLIC line (mx, my, alpha) inside the cell whose lower-left corner is
 * (x0, y0) and side h (lengths): writes its end points (xa, ya, xb, yb) to seg[4] and returns
 * true, or returns false when the line misses the cell's interior (full or empty cell). */
bool sf_vof_cell_segment(sf_real mx, sf_real my, sf_real alpha, sf_real x0, sf_real y0, sf_real h,
                         sf_real seg[4]);

/* Exact PLIC geometry in the unit square (exposed for tests and for other modules):
 * the area of {mx X + my Y <= alpha} within [0,1]^2 (any signs of mx, my, any alpha), and its
 * inverse: the alpha whose area is `area` in [0, 1] for the normal (mx, my) (not both 0). */
sf_real sf_vof_plic_area(sf_real mx, sf_real my, sf_real alpha);
sf_real sf_vof_plic_alpha(sf_real mx, sf_real my, sf_real area);

/* Free-surface height of every column (lengths, from y = 0), height[nx]. Height-function
 * method: in column i take the topmost full cell (f >= 1 - 1e-12) and the run of non-empty
 * cells (f > 1e-12) stacked directly on it; the height is the top of the full cell plus h times
 * the sum of f over that run. For a surface that is a straight line y = a + b x with |b| <= 1
 * over the column (grains below, light fluid above) this is exactly a + b x_i,
 * x_i = (i + 1/2) h, to round-off. Grains with no full cell, separated from the column by an
 * empty cell (droplets, splashes), and bubbles below the top full cell are ignored. A column with
 * no full cell gets h times its sum of f (a film thinner than a cell, or 0). */
void sf_vof_surface_height(const sf_vof *vof, const sf_real *f, sf_real *height);

/* ---- Initialisation (interior cells; ghosts filled on return) ---- */

/* Exact fraction of the half plane a x + b y <= c (a, b not both 0; lengths): a flat fill to
 * height h_p is (a, b, c) = (0, 1, h_p); a tilted surface y = y0 + s x is (-s, 1, y0). */
void sf_vof_init_half_plane(const sf_vof *vof, sf_real *f, sf_real a, sf_real b, sf_real c);

/* The implicit function phi(x, y, user) of the grain region {phi < 0} (lengths), sampled at
 * samples x samples midpoints per cell (error of f per cut cell at most ~1/samples, typically
 * ~samples^(-3/2) for a smooth interface as the row errors partly cancel). When phi is Lipschitz
 * with constant `lipschitz` > 0 (1 for a signed distance), cells whose centre value exceeds the
 * bound in magnitude are set to 0 or 1 without sampling; pass 0 to sample every cell. */
void sf_vof_init_implicit(const sf_vof *vof, sf_real *f,
                          sf_real (*phi)(sf_real x, sf_real y, void *user), void *user, int samples,
                          sf_real lipschitz);

#endif
