/* coarse_grain.h — continuum fields of a 2D packing of disks on a grid of cells: solid
 * fraction, velocity, and the Cauchy stress (kinetic and contact parts), and the free surface
 * of the column (docs/discrete.md, "Coarse-grained fields").
 *
 * Method: cell averages of the microscopic fields (Goldhirsch, Granular Matter 12 (2010)
 * 239–252; Weinhart, Thornton, Luding & Bokhove, Granular Matter 14 (2012) 289–294) in which
 * the mass of each disk is spread uniformly over the disk itself and the force-moment of each
 * contact uniformly along its branch vector. For a cell c of area A:
 *
 *   w_kc   = area(disk k ∩ cell c) / (pi r_k^2)         (exact intersection area, below)
 *   phi_c  = sum_k w_kc pi r_k^2 / A                   (so phi <= 1 for disks that do not
 *                                                       overlap, and sum_c phi_c A = the
 *                                                       disks' area inside the grid)
 *   u_c    = sum_k w_kc m_k v_k / sum_k w_kc m_k         (mass-weighted velocity)
 *   s_kin  = -(1/A) sum_k w_kc m_k (v_k - u_c) (x) (v_k - u_c)
 *   s_con  = -(1/A) sum_q l_qc  f_q (x) (x_i - x_j)      (symmetrised)
 *
 * with f_q = (r_n n + r_t t) / dt the mean force of contact q over the step on body i (the
 * normal n points from j to i), x_i - x_j the branch vector (a wall contact: from the contact
 * point on the wall, x_i - (r_i + g) n, to the centre) and l_qc the fraction of the branch
 * vector's length inside cell c. The stress is the Cauchy stress, tension positive: a packing
 * at rest under gravity has s_yy < 0, and p = -(s_xx + s_yy)/2 > 0. With the branch split by
 * length the integral of s_yy along a horizontal cut y = Y is minus the force the contacts
 * carry across it (for grains at rest, the weight of the grains whose centres lie above Y
 * less what the side walls carry), and a contact whose branch lies in one cell gives
 * s = F (x) l / A there (l = x_j - x_i).
 *
 * Units: lengths m, masses kg/m (per metre of thickness), velocities m/s, impulses kg m/s per
 * metre, dt s, forces N/m; stresses Pa (the force per metre of thickness carried across a
 * metre of cut: the stress of a slab of unit thickness). Nothing here allocates or prints. */
#ifndef SILOFLOW_COARSE_GRAIN_H
#define SILOFLOW_COARSE_GRAIN_H

#include <stddef.h>

#include "siloflow/discrete.h"

/* nx * ny cells, cell (i, j) = [x0 + i dx, x0 + (i + 1) dx] x [y0 + j dy, y0 + (j + 1) dy],
 * index k = j nx + i (x fastest, bottom row first: vtk.h's order). */
typedef struct sf_cg_grid {
  int nx, ny;
  double x0, y0; /* lower-left corner, m */
  double dx, dy; /* cell size, m */
} sf_cg_grid;

/* Area (m^2) of the disk of centre (xc, yc) and radius r inside the rectangle
 * [xa, xb] x [ya, yb] (xa <= xb, ya <= yb; infinite bounds allowed), exact up to round-off. */
double sf_cg_disk_rect_area(double xc, double yc, double r, double xa, double xb, double ya,
                            double yb);

/* The sums one sample adds per cell, out[SF_CG_WIDTH k + ...]:
 *   0 disk area in the cell (m^2)           1, 2  sum w m vx, sum w m vy
 *   3, 4, 5  sum w m vx vx, vx vy, vy vy     6, 7, 8  sum l f (x) (x_i - x_j): xx, xy
 *                                                     (symmetrised), yy (N)
 * They add linearly, so a time mean of the sums gives the time-averaged fields. */
enum { SF_CG_WIDTH = 9 };

/* The sums of one configuration: the disks b, the contacts c of the step that ended at it
 * (impulses over dt, s). Contacts with r_n = 0 carry no force and are skipped; parts of disks
 * and branch vectors outside the grid are dropped. out[SF_CG_WIDTH nx ny] is overwritten. */
void sf_cg_sample(const sf_cg_grid *g, const sf_dem_bodies *b, const sf_dem_contacts *c, double dt,
                  double *out);

/* The fields of the sums (one sample or a time mean of samples). Every array has nx ny
 * entries; tensors as three arrays xx, xy, yy (the others of a 2D stress are 0). A cell
 * without grains has velocity 0 and kinetic stress 0. */
typedef struct sf_cg_fields {
  double *phi;                               /* solid fraction */
  double *u, *v, *speed;                     /* m/s */
  double *kin_xx, *kin_xy, *kin_yy;          /* kinetic (streaming) stress, Pa */
  double *con_xx, *con_xy, *con_yy;          /* contact stress */
  double *stress_xx, *stress_xy, *stress_yy; /* total: kinetic + contact */
  double *p;                                 /* pressure -(stress_xx + stress_yy) / 2 */
} sf_cg_fields;

/* Fills f from the sums; rho_p the grain density (kg/m^3), masses rho_p times areas. */
void sf_cg_fields_from_sums(const sf_cg_grid *g, double rho_p, const double *sums,
                            const sf_cg_fields *f);

/* The free surface of the column in nx strips [x0 + i dx, x0 + (i + 1) dx] (all heights m):
 *   top[i]  the highest point y + r of the disks whose centre lies in the strip and that
 *           carry a contact with r_n > 0 (grains in free flight, e.g. re-inserted ones still
 *           falling, are not part of the surface); 0 when there is none;
 *   fill[i] the disks' area inside the strip over (phi_b dx): the height the strip's grains
 *           would fill at the bulk packing fraction phi_b (the local form of flow.csv's
 *           column_height). */
void sf_cg_surface(const sf_dem_bodies *b, const sf_dem_contacts *c, int nx, double x0, double dx,
                   double phi_b, double *top, double *fill);

#endif
