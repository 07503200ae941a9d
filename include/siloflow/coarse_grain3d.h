/* coarse_grain3d.h — continuum fields of a 3D packing of spheres on a slab of cells (solid
 * fraction, velocity, kinetic and contact stress), the outlet profiles over the window, the
 * free-surface height map and the stagnant zone (docs/discrete-3d.md, "Coarse-grained fields
 * and outlet profiles").
 *
 * Method: the cell averages of coarse_grain.h (Goldhirsch, Granular Matter 12 (2010) 239–252;
 * Weinhart, Thornton, Luding & Bokhove, Granular Matter 14 (2012) 289–294) in 3D: the mass of
 * each sphere spread uniformly over the sphere itself, the force moment of each contact
 * uniformly along its branch vector. A cell is a box c of volume V_c:
 *
 *   V_kc   = volume(sphere k ∩ box c)                    (exact, sf_cg3_sphere_box_volume)
 *   phi_c  = sum_k V_kc / V_c
 *   u_c    = sum_k V_kc v_k / sum_k V_kc                  (mass-weighted: one grain density)
 *   s_kin  = -(rho_p / V_c) sum_k V_kc (v_k - u_c) (x) (v_k - u_c)
 *   s_con  = -(1 / V_c) sum_q l_qc sym(f_q (x) l_q)
 *
 * with f_q the force of contact q on body i, l_q = x_i - x_j its branch vector (a wall: from
 * the contact point on the wall to the centre of i) and l_qc the fraction of the branch's
 * length inside box c. The stress is the Cauchy stress, tension positive (a column at rest has
 * s_yy < 0; p = -(s_xx + s_yy + s_zz)/3 > 0 in compression). With the branch split by length,
 * the integral of s_yy over a horizontal cut through boxes that span the whole thickness is
 * minus the vertical force the contacts carry across it.
 *
 * The boxes of one grid are the cells of a 2D grid times a slab along the third axis, the
 * grid's normal (the silo's frame of sphere_silo.h: x across the silo, y up, z across the
 * thickness, the window on the face x = L):
 *
 *   normal 2 (z)  cells over (x, y), slab z in [lo, hi]: the mid-plane slab
 *                 [W/2 - a, W/2 + a], the front-wall slab [0, a], the thickness [0, W];
 *   normal 0 (x)  cells over (y, z), slab x in [lo, hi]: a slab behind the window;
 *   normal 1 (y)  cells over (x, z), slab y in [lo, hi]: a horizontal layer.
 *
 * Velocities and tensors are always in (x, y, z) components. Units: m, m/s, kg/m^3, N; volumes
 * m^3, stresses Pa. Nothing here allocates or prints. */
#ifndef SILOFLOW_COARSE_GRAIN3D_H
#define SILOFLOW_COARSE_GRAIN3D_H

#include <stdbool.h>

#include "siloflow/spheres.h"
#include "siloflow/types.h"

/* Volume (m^3) of the sphere of centre c and radius r inside the box [lo, hi] (lo[a] <= hi[a];
 * infinite bounds allowed), exact up to round-off: the closed form of the volume of the sphere
 * beyond three perpendicular planes, combined over the box's eight corners. */
double sf_cg3_sphere_box_volume(const double c[3], double r, const double lo[3],
                                const double hi[3]);

/* Volume (m^3) of the sphere of centre c and radius r inside the vertical cylinder of radius a
 * about the axis x = ax, z = az, between the heights y0 <= y1: the integral over heights of
 * the lens of the sphere's horizontal cut and the cylinder's disk, by Gauss–Legendre cut at
 * the lens' kinks (about 1e-13 r^3; exact to round-off when the sphere's cut lies wholly in
 * the disk); 0 for a <= 0 or an empty slab. For phi_b in the cylindrical silo. */
double sf_cg3_sphere_cylinder_volume(const double c[3], double r, double ax, double az, double a,
                                     double y0, double y1);

/* n1 * n2 cells of the slab [slab_lo, slab_hi] along axis `normal`; the in-plane axes are
 * (x, y) for normal 2, (y, z) for normal 0, (x, z) for normal 1. Cell (i, j) covers
 * [lo1 + i h1, lo1 + (i + 1) h1] x [lo2 + j h2, lo2 + (j + 1) h2] on them, index
 * k = j n1 + i (first axis fastest: vtk.h's order for normal 2). */
typedef struct sf_cg3_grid {
  int normal;              /* 0, 1 or 2 */
  int n1, n2;              /* cells along the first and second in-plane axes */
  double lo1, lo2;         /* lower corner, m */
  double h1, h2;           /* cell size, m */
  double slab_lo, slab_hi; /* the slab along the normal, m */
} sf_cg3_grid;

/* The spheres, vectors interleaved (sphere k's centre x[3k .. 3k+2]); v may be NULL (taken as
 * 0). sf_spheres_bodies provides them. */
typedef struct sf_cg3_spheres {
  int n;
  const sf_real *x; /* centres, m */
  const sf_real *v; /* velocities, m/s */
  const sf_real *r; /* radii, m */
} sf_cg3_spheres;

/* Contacts as forces on branch vectors: contact q's branch runs from end_q - l_q to end_q. */
typedef struct sf_cg3_contacts {
  int n;
  const double *end;    /* 3 per contact: x_i, the centre of body i, m */
  const double *branch; /* 3 per contact: l = x_i - x_j (a wall: x_i - contact point), m */
  const double *force;  /* 3 per contact: the force on body i, N */
} sf_cg3_contacts;

/* The contacts of a world's last step with r_n > 0 as forces on branch vectors: force
 * (r_n n + r_t1 t1 + r_t2 t2) / dt (the mean force over the step, N), branch x_i - x_j, or
 * (r_i + gap) n for a wall. Fills end, branch, force (3 per contact, room for c->n) and
 * returns how many. */
int sf_cg3_contacts_of_step(const sf_spheres_contacts *c, const sf_real *x, const sf_real *r,
                            double dt, double *end, double *branch, double *force);

/* The sums one sample adds per cell, out[SF_CG3_WIDTH k + ...] (tensors in the order xx, xy,
 * xz, yy, yz, zz):
 *   0            sphere volume in the cell (m^3)
 *   1 .. 3       sum V v (m^4/s)            4 .. 9   sum V v (x) v (m^5/s^2)
 *   10 .. 15     sum l_qc sym(f (x) l) (N m)
 * They add linearly: a time mean of the sums (diagnostics.h's sf_window_acc over the steady
 * window, as the 2D driver keeps its sums) gives the time-averaged fields. */
enum { SF_CG3_WIDTH = 16 };

/* The sums of one configuration (contacts may be NULL: no contact stress). Parts of spheres
 * and branches outside the grid's boxes are dropped. out[SF_CG3_WIDTH n1 n2] is overwritten. */
void sf_cg3_sample(const sf_cg3_grid *g, const sf_cg3_spheres *s, const sf_cg3_contacts *c,
                   double *out);

/* The fields of the sums; every array has n1 n2 entries, tensors 6 arrays (xx, xy, xz, yy,
 * yz, zz). A cell without grains has velocity 0 and kinetic stress 0. */
typedef struct sf_cg3_fields {
  double *phi;       /* solid fraction */
  double *u, *v, *w; /* mass-weighted velocity, m/s */
  double *speed;     /* |(u, v, w)|, m/s */
  double *kin[6];    /* kinetic (streaming) stress, Pa */
  double *con[6];    /* contact stress, Pa */
  double *stress[6]; /* kinetic + contact, Pa */
  double *p;         /* pressure -(s_xx + s_yy + s_zz) / 3, Pa */
} sf_cg3_fields;

/* Fills f from the sums; rho_p the grain density (kg/m^3). */
void sf_cg3_fields_from_sums(const sf_cg3_grid *g, double rho_p, const double *sums,
                             const sf_cg3_fields *f);

/* ---- Outlet profiles over the window ---------------------------------------------------- */

/* Bins over the outlet plane: ny bins of [y0, y0 + D] times nz bins of [z0, z0 + W];
 * bin (j, l) has index l ny + j. nz = 1 gives the thickness-averaged profile; bin j's centre
 * is at y/R = -1 + (2 j + 1)/ny, R = D/2, from the window's centre. */
typedef struct sf_cg3_window {
  int ny, nz;
  double y0, D; /* the window's bottom and height, m */
  double z0, W; /* its extent across the thickness, m */
} sf_cg3_window;

/* The sums per bin of the crossings, sums[SF_CG3_OUT_WIDTH b + ...]: 0 crossings, 1 mass
 * (kg), 2 .. 4 sum m v (kg m/s). */
enum { SF_CG3_OUT_WIDTH = 5 };

/* Adds one sphere of mass m (kg) crossing the outlet plane at (y, z) with velocity v (m/s),
 * as the caller detects it (the position at the crossing). Returns false (nothing added) when
 * (y, z) is outside the bins. */
bool sf_cg3_outlet_add(const sf_cg3_window *win, double y, double z, double m, const double v[3],
                       double *sums);

/* The profiles of the crossings counted over a time T (s), per bin (NULL outputs are
 * skipped; for window means of per-step sums divided by the step's length, rates per second,
 * pass T = 1):
 *   flux[b]  mass flux, kg/(m^2 s): sum of the masses crossing / (bin area T) — the mass that
 *            went through, exactly, whatever the spheres' shape or spacing;
 *   vel[3 b] the mass-weighted mean velocity of the crossing spheres (a flux-weighted mean:
 *            a sphere crossing faster is met more often; for a steady flow it is the
 *            velocity carried by the mass flux, m/s). An empty bin gets flux 0 and NaN. */
void sf_cg3_outlet_profiles(const sf_cg3_window *win, const double *sums, double T, double *flux,
                            double *vel);

/* ---- Free surface and stagnant zone -------------------------------------------------------- */

/* The height map of the column over nx x nz column bins [x0 + i dx, ...] x [z0 + l dz, ...],
 * index l nx + i (all heights m):
 *   top[b]  the highest point y + r of the spheres whose centre lies in the bin and that carry
 *           a contact with r_n > 0 (spheres in free flight, e.g. re-inserted ones still
 *           falling, are not part of the surface; coarse_grain.h's rule); 0 when none;
 *   fill[b] the spheres' volume inside the column bin over (phi_b dx dz): the height its
 *           grains would fill at the bulk packing fraction phi_b.
 * nz = 1 with dz = W gives h(x) over the thickness; fill may be NULL. */
void sf_cg3_surface(const sf_cg3_spheres *s, const sf_spheres_contacts *c, int nx, double x0,
                    double dx, int nz, double z0, double dz, double phi_b, double *top,
                    double *fill);

/* The stagnant zone of slab fields over (x, y) cells (normal 2): the cells holding grains
 * (phi >= phi_min, by convention phi_b / 2) whose speed is below `threshold` (m/s; the 2D
 * diagnostics take 1 % of the mean outlet speed; a fraction of sqrt(g D) is the
 * characteristic alternative). stagnant[k] = 1 there, else 0 (may be NULL); height[i] the top
 * of the stagnant layer on the floor per column, as streamline.h's sf_stagnant_height, with
 * the cells without grains counted as moving (so the layer stops at the free surface).
 * work: n1 n2 doubles. */
void sf_cg3_stagnant(const sf_cg3_grid *g, const double *phi, const double *speed, double phi_min,
                     double threshold, unsigned char *stagnant, double *height, double *work);

#endif
