/* vof.h — volume-of-fluid tracking of the grains' free surface on a uniform Cartesian grid, in
 * 2D and in 3D with the same code.
 *
 * The field is the grain volume fraction f in [0, 1] (1 = grains, 0 = light fluid), one value
 * per square (2D) or cubic (3D) cell of side h. The dimension is a parameter of the definition:
 * nz = 1 is a 2D field in (x, y), nz >= 2 a 3D field in (x, y, z). Each time step advects f
 * with the face velocities of the flow:
 *
 *   * PLIC reconstruction: in every mixed cell the interface is the line (2D) or plane (3D)
 *     m . X = alpha (X in [0, 1]^dim: coordinates in the cell scaled by h, origin at the cell's
 *     lower corner), the grains on the side m . X <= alpha, |m|_1 = 1. The normal m points from
 *     the grains into the light fluid; it comes from the mixed Youngs-centred scheme (MYC) of
 *     Aulisa, Manservisi, Scardovelli & Zaleski (2007), as in Basilisk's `mycs` (3x3 block in
 *     2D, 3x3x3 in 3D); alpha is the exact inverse of the cut area or volume (Scardovelli &
 *     Zaleski 2000: closed form in 2D, closed form or a bracketed Newton iteration to round-off
 *     in 3D), so the line or plane cuts off exactly the volume f h^dim.
 *   * Conservative direction-split advection of Weymouth & Yue (2010, J. Comput. Phys. 229,
 *     2853): one sweep per direction (2D: x y on even steps, y x on odd steps; 3D: x y z, y z x,
 *     z x y in rotation with step_index mod 3), each
 *         f <- f - (F_out - F_in) / h^dim + c (u_out - u_in) dt / h
 *     with geometric PLIC fluxes F (the volume of the donor's plane-cut box of length |u| dt)
 *     and the indicator c = 1 if f > 1/2 else 0, frozen at the start of the step for all
 *     sweeps. This conserves sum f h^dim to round-off for a discretely divergence-free velocity.
 *     With |u| dt / h <= 1/2 on every face it keeps 0 <= f <= 1 except where both faces of a
 *     cell along one direction carry inflow with CFL numbers summing to more than 1/2 (a
 *     compression of more than half a cell per step, far beyond any accurate time step);
 *     docs/vof.md.
 *
 * Storage (all arrays x fastest, then y, then z):
 *   f   : 2D: (nx + 4) (ny + 4) values with SF_VOF_GHOSTS = 2 ghost layers on each side; cell
 *         (i, j), 0 <= i < nx, 0 <= j < ny, is f[(j + 2) (nx + 4) + (i + 2)] =
 *         f[sf_vof_index(nx, i, j)]. 3D: (nx + 4) (ny + 4) (nz + 4) values, cell (i, j, k) at
 *         f[sf_vof_index_3d(nx, ny, i, j, k)]. Cell (i, j[, k]) covers [i h, (i + 1) h] x
 *         [j h, (j + 1) h] [x [k h, (k + 1) h]] (the domain's origin is 0).
 *   face velocities, one array per direction d (no ghosts), the normal velocity on the faces
 *   normal to d, (n_d + 1) times the cells of the other directions:
 *     uf (d = 0): uf[(k ny + j) (nx + 1) + i] on the x-face x = i h, i = 0..nx;
 *     vf (d = 1): vf[(k (ny + 1) + j) nx + i] on the y-face y = j h, j = 0..ny;
 *     wf (d = 2, 3D only): wf[(k ny + j) nx + i] on the z-face z = k h, k = 0..nz.
 *   In 2D (k = 0) these are uf[j (nx + 1) + i] and vf[j nx + i].
 * Units: any consistent set (the continuum solver is dimensionless); lengths in the unit of h,
 * velocities in length per time unit of dt; the boundary fluxes are volumes (areas, i.e.
 * volume per unit thickness, in 2D), in h's unit to the power dim.
 *
 * Ghost cells of f follow one boundary condition per side (sf_vof_bc; 4 sides in 2D, 6 in 3D).
 * They matter for the interface normals next to the boundary and, on a side whose face
 * velocity points into the domain, for what enters. Nothing allocates after sf_vof_create.
 *
 * Each sweep reads the ghosts of f and changes only the interior, so the sweeps and the ghost
 * fills alternate: sf_vof_advect_nd runs that sequence with sf_vof_fill_ghosts, and a caller
 * that owns the ghost layers (for example one rank's box of a distributed grid, whose halo is
 * exchanged between the sweeps: sides of kind SF_VOF_BC_HALO) runs it itself with
 * sf_vof_step_begin, sf_vof_sweep and sf_vof_step_end (see there).
 *
 * The context is not thread-safe: one context per concurrent field. The sweeps use OpenMP
 * over grid lines and are deterministic (independent of the thread count: every sum is formed
 * line by line in a fixed order). */
#ifndef SILOFLOW_VOF_H
#define SILOFLOW_VOF_H

#include <stdbool.h>
#include <stddef.h>

#include "siloflow/arena.h"
#include "siloflow/status.h"
#include "siloflow/types.h"

/* Number of ghost layers of f on every side (in 2D none in z). */
#define SF_VOF_GHOSTS 2
/* The largest dimension: arrays indexed by direction have this many entries. */
#define SF_VOF_MAX_DIM 3

/* The sides of the box, in the order of sf_vof_def.bc[]: side 2 d is the low end of direction d,
 * side 2 d + 1 its high end. FRONT (z = 0) and BACK (z = nz h) exist only in 3D (the silo's
 * front and back walls, geometry.h). */
typedef enum {
  SF_VOF_LEFT,
  SF_VOF_RIGHT,
  SF_VOF_BOTTOM,
  SF_VOF_TOP,
  SF_VOF_FRONT,
  SF_VOF_BACK,
  SF_VOF_SIDES
} sf_vof_side;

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
  SF_VOF_BC_PERIODIC,
  /* A side shared with a neighbouring box (one rank's box of a distributed grid): its two ghost
   * layers, with the edges and corners they share with other halo sides, hold the neighbour's
   * cells and are filled by the caller before every sweep (sf_vof_fill_ghosts leaves them and
   * fills the other sides after them, over the halo's extent). The flux through a face of
   * this side is computed from its donor like an interior face, the ghost donor reconstructed
   * from its own block; both boxes then compute the same number for their common face, so the
   * boxes together conserve volume exactly and reproduce the undivided field bit for bit. */
  SF_VOF_BC_HALO
} sf_vof_bc_kind;

typedef struct sf_vof_bc {
  sf_vof_bc_kind kind;
  sf_real value; /* fraction for SF_VOF_BC_VALUE and for inflow through SF_VOF_BC_OUTFLOW, [0,1] */
} sf_vof_bc;

/* The definition of a VOF field. Start from sf_vof_default_def() (2D) or
 * sf_vof_default_def_3d() and change what differs. */
typedef struct sf_vof_def {
  int nx, ny;                 /* cells in x and y, >= 2 each */
  int nz;                     /* cells in z: 1 = a 2D field (the default), >= 2 = 3D */
  sf_real h;                  /* cell side, length unit, > 0 */
  sf_vof_bc bc[SF_VOF_SIDES]; /* per side, indexed by sf_vof_side (FRONT, BACK unused in 2D) */
  sf_real max_cfl;            /* largest |u| dt / h accepted by sf_vof_advect; default 0.5:
                               * beyond it a cell's two outgoing strips overlap and f can
                               * leave [0, 1] */
  int threads;                /* OpenMP threads of the sweeps (num_threads clauses; the
                               * process-wide setting is never changed); 0 = the OpenMP
                               * default at creation (default 0) */
} sf_vof_def;

/* Volumes (areas in 2D, h's unit to the power dim) that left through each boundary face during
 * one step, positive outward (negative where material entered). The arrays are owned by the
 * context and overwritten by the next step. Index of a face: 2D left/right [j], bottom/top [i];
 * 3D left/right [k ny + j], bottom/top [k nx + i], front/back [j nx + i]. */
typedef struct sf_vof_fluxes {
  const sf_real *left;   /* [ny nz]: through x = 0 */
  const sf_real *right;  /* [ny nz]: through x = nx h */
  const sf_real *bottom; /* [nx nz]: through y = 0 */
  const sf_real *top;    /* [nx nz]: through y = ny h */
  const sf_real *front;  /* [nx ny]: through z = 0 (3D; NULL in 2D) */
  const sf_real *back;   /* [nx ny]: through z = nz h (3D; NULL in 2D) */
  sf_real outflow;       /* sum of the arrays, volume */
  sf_real dilation;      /* sum over cells of c div(u) dt h^dim (all sweeps), volume: what the
                          * c term adds; round-off for a divergence-free field */
  /* Exactly (to round-off): volume_after = volume_before - outflow + dilation. */
} sf_vof_fluxes;

typedef struct sf_vof sf_vof;

/* nx x ny cells of side h (2D, nz = 1), symmetric (wall) conditions on all sides, max_cfl 0.5. */
sf_vof_def sf_vof_default_def(int nx, int ny, sf_real h);
/* nx x ny x nz cells of side h (3D), symmetric conditions on all six sides, max_cfl 0.5. */
sf_vof_def sf_vof_default_def_3d(int nx, int ny, int nz, sf_real h);

/* Creates the context: checks def, allocates every scratch array once. With arena != NULL the
 * memory comes from the arena (freed with it; sf_vof_destroy then only forgets the context),
 * otherwise from malloc. Errors: SF_ERR_INPUT (bad sizes, h, bc), SF_ERR_NOMEM. */
sf_status sf_vof_create(const sf_vof_def *def, sf_arena *arena, sf_vof **out, sf_error *err);
/* Frees what the context allocated (nothing if it lives in an arena) and sets *vof to NULL. */
void sf_vof_destroy(sf_vof **vof);

/* The definition the context was created with. */
const sf_vof_def *sf_vof_get_def(const sf_vof *vof);
/* The dimension: 2 (nz = 1) or 3. */
int sf_vof_dim(const sf_vof *vof);

/* Index of cell (i, j) in a ghosted 2D field of nx cells per row; i, j may be -2..n+1. */
static inline size_t sf_vof_index(int nx, int i, int j) {
  return (size_t)(j + SF_VOF_GHOSTS) * (size_t)(nx + 2 * SF_VOF_GHOSTS) +
         (size_t)(i + SF_VOF_GHOSTS);
}
/* Index of cell (i, j, k) in a ghosted 3D field of nx x ny cells per z-plane; i, j, k may be
 * -2..n+1. */
static inline size_t sf_vof_index_3d(int nx, int ny, int i, int j, int k) {
  return ((size_t)(k + SF_VOF_GHOSTS) * (size_t)(ny + 2 * SF_VOF_GHOSTS) +
          (size_t)(j + SF_VOF_GHOSTS)) *
             (size_t)(nx + 2 * SF_VOF_GHOSTS) +
         (size_t)(i + SF_VOF_GHOSTS);
}
/* Number of values in a ghosted field: (nx + 4) (ny + 4) in 2D, (nx + 4) (ny + 4) (nz + 4) in
 * 3D. */
size_t sf_vof_field_size(const sf_vof *vof);
/* Number of faces normal to direction d (0 <= d < dim): the length of the velocity array vel[d]. */
size_t sf_vof_face_count(const sf_vof *vof, int d);

/* Fills the two ghost layers (edges and corners included) of f from its interior by the
 * boundary conditions: the x ghosts of the interior lines, then the y ghosts of whole rows,
 * then (3D) the z ghosts of whole planes. The ghosts of SF_VOF_BC_HALO sides are left as they
 * are (the caller's), and the other sides' lines extend over them. sf_vof_advect does this
 * itself, before each sweep and at the end. */
void sf_vof_fill_ghosts(const sf_vof *vof, sf_real *f);

/* The largest dt that keeps |u| dt / h <= max_cfl on every face (time unit); +inf for u = 0.
 * vel[d], d < dim: the face velocities normal to d. The 2D form takes (uf, vf). */
sf_real sf_vof_max_dt_nd(const sf_vof *vof, const sf_real *const vel[]);
sf_real sf_vof_max_dt(const sf_vof *vof, const sf_real *uf, const sf_real *vf);

/* One time step of length dt (time unit): one sweep per direction, in the order of
 * sf_vof_sweep_direction(vof, step_index, s), s = 0..dim-1. f (ghosted) is updated in place,
 * its ghosts filled on return. vel[d], d < dim: the face velocities normal to d. fluxes (may
 * be NULL) receives the boundary outflow and dilation of the step. Errors: SF_ERR_NUMERIC when
 * |u| dt / h > max_cfl on some face or a velocity is not finite (f is then unchanged; the
 * message gives the largest acceptable dt). Allocates nothing. The 2D form takes (uf, vf). */
sf_status sf_vof_advect_nd(sf_vof *vof, sf_real *f, const sf_real *const vel[], sf_real dt,
                           long step_index, sf_vof_fluxes *fluxes, sf_error *err);
sf_status sf_vof_advect(sf_vof *vof, sf_real *f, const sf_real *uf, const sf_real *vf, sf_real dt,
                        long step_index, sf_vof_fluxes *fluxes, sf_error *err);

/* ---- The step as a call sequence, for a caller that fills the ghosts itself ----
 *
 *   sf_vof_step_begin(vof, f, vel, dt, step_index, err);  // checks, freezes the indicator
 *   for (int s = 0; s < sf_vof_dim(vof); s++) {
 *     fill the ghosts of f (the halo exchange of SF_VOF_BC_HALO sides, then sf_vof_fill_ghosts);
 *     sf_vof_sweep(vof, f, s);                              // one direction
 *   }
 *   fill the ghosts of f;
 *   sf_vof_step_end(vof, fluxes);
 *
 * is exactly sf_vof_advect_nd (bit for bit). A sweep reads f's two ghost layers (the normals of
 * the cells next to a side use the 3x3(x3) block) and writes only interior cells. */

/* Direction (0 = x, 1 = y, 2 = z) of sweep s (0 <= s < dim) of step step_index: 2D x y on even
 * steps, y x on odd steps; 3D x y z, y z x, z x y for step_index mod 3 = 0, 1, 2. */
int sf_vof_sweep_direction(const sf_vof *vof, long step_index, int s);
/* Checks the velocities (finite, CFL <= max_cfl; errors as sf_vof_advect_nd, then no step has
 * begun) and freezes the indicator c = [f > 1/2] of the interior of f. vel is borrowed until
 * sf_vof_step_end. */
sf_status sf_vof_step_begin(sf_vof *vof, const sf_real *f, const sf_real *const vel[], sf_real dt,
                            long step_index, sf_error *err);
/* Sweep s of the step begun (s = 0, 1, .. in order): reconstructs the interface from f (ghosts
 * must be current), then applies the fluxes and the c term in direction
 * sf_vof_sweep_direction(vof, step_index, s) to the interior of f. */
void sf_vof_sweep(sf_vof *vof, sf_real *f, int s);
/* Ends the step after its dim sweeps; fluxes (may be NULL) receives its boundary outflow and
 * dilation. */
void sf_vof_step_end(sf_vof *vof, sf_vof_fluxes *fluxes);

/* Sum of f h^dim over the interior cells: the grain volume (area in 2D; h's unit to the power
 * dim). Summed line by line in a fixed order (deterministic). */
sf_real sf_vof_volume(const sf_vof *vof, const sf_real *f);
/* Smallest and largest interior f (for checks of boundedness). */
void sf_vof_range(const sf_vof *vof, const sf_real *f, sf_real *f_min, sf_real *f_max);

/* ---- Reconstruction, for drawing the interface and for diagnostics ---- */

/* PLIC line or plane of every interior cell, arrays of nx ny nz values (no ghosts, index
 * (k ny + j) nx + i): the cell holds the grains where m . X <= alpha, X = x/h - (i, j, k) in
 * [0, 1]^dim, |m|_1 = 1; m[d] for d < dim. Full and empty cells (f >= 1 - 1e-12, f <= 1e-12) get
 * m = 0 and alpha = +1 (full: every point satisfies the inequality) or -1 (empty).
 * Fills the ghosts of f first (f is modified only there). The 2D form takes (mx, my). */
void sf_vof_reconstruct_nd(const sf_vof *vof, sf_real *f, sf_real *const m[], sf_real *alpha);
void sf_vof_reconstruct(const sf_vof *vof, sf_real *f, sf_real *mx, sf_real *my, sf_real *alpha);

/* The segment of the PLIC line (mx, my, alpha) inside the cell whose lower-left corner is
 * (x0, y0) and side h (lengths): writes its end points (xa, ya, xb, yb) to seg[4] and returns
 * true, or returns false when the line misses the cell's interior (full or empty cell). 2D. */
bool sf_vof_cell_segment(sf_real mx, sf_real my, sf_real alpha, sf_real x0, sf_real y0, sf_real h,
                         sf_real seg[4]);

/* Exact PLIC geometry in the unit square (exposed for tests and for other modules):
 * the area of {mx X + my Y <= alpha} within [0,1]^2 (any signs of mx, my, any alpha), and its
 * inverse: the alpha whose area is `area` in [0, 1] for the normal (mx, my) (not both 0). */
sf_real sf_vof_plic_area(sf_real mx, sf_real my, sf_real alpha);
sf_real sf_vof_plic_alpha(sf_real mx, sf_real my, sf_real area);
/* The same in the unit cube (Scardovelli & Zaleski 2000): the volume of {m . X <= alpha} within
 * [0,1]^3 (any signs of m, any alpha), exact piecewise cubic; and its inverse for m != 0, the
 * alpha whose volume is `volume` in [0, 1]: closed form where the volume is a power or a
 * quadratic of alpha, a bracketed Newton iteration to round-off where it is a full cubic. */
sf_real sf_vof_plane_volume(const sf_real m[3], sf_real alpha);
sf_real sf_vof_plane_alpha(const sf_real m[3], sf_real volume);

/* Free-surface height of every column (lengths, from y = 0; y is the vertical), height[nx nz]
 * (index k nx + i; nx values in 2D). Height-function method: in the column (i, k) take the
 * topmost full cell (f >= 1 - 1e-12) and the run of non-empty cells (f > 1e-12) stacked directly
 * on it; the height is the top of the full cell plus h times the sum of f over that run. For a
 * surface that is a straight line y = a + b x (2D), or a plane y = a + b x + c z (3D), over the
 * column (grains below, light fluid above) this is exactly its value at the column's centre
 * x_i = (i + 1/2) h, z_k = (k + 1/2) h, to round-off (the sum of f is the mean height over the
 * column's cross-section, and a linear function's mean is its centre value). Grains with no
 * full cell, separated from the column by an empty cell (droplets, splashes), and bubbles below
 * the top full cell are ignored. A column with no full cell gets h times its sum of f (a film
 * thinner than a cell, or 0). */
void sf_vof_surface_height(const sf_vof *vof, const sf_real *f, sf_real *height);

/* ---- Initialisation (interior cells; ghosts filled on return) ---- */

/* Exact fraction of the half space n . x <= c (n[d], d < dim, not all 0; lengths): in 2D a
 * flat fill to height h_p is n = (0, 1), c = h_p; a tilted surface y = y0 + s x is n = (-s, 1),
 * c = y0. The 2D form takes (a, b) = (n[0], n[1]). */
void sf_vof_init_plane(const sf_vof *vof, sf_real *f, const sf_real n[], sf_real c);
void sf_vof_init_half_plane(const sf_vof *vof, sf_real *f, sf_real a, sf_real b, sf_real c);

/* The implicit function phi(x, y, user) of the grain region {phi < 0} (lengths), sampled at
 * samples x samples midpoints per cell (error of f per cut cell at most ~1/samples, typically
 * ~samples^(-3/2) for a smooth interface as the row errors partly cancel). When phi is Lipschitz
 * with constant `lipschitz` > 0 (1 for a signed distance), cells whose centre value exceeds the
 * bound in magnitude are set to 0 or 1 without sampling; pass 0 to sample every cell. 2D. */
void sf_vof_init_implicit(const sf_vof *vof, sf_real *f,
                          sf_real (*phi)(sf_real x, sf_real y, void *user), void *user, int samples,
                          sf_real lipschitz);

#endif
