/* sphere_silo_cylinder.h — the shape-specific part of the cylindrical silo of spheres, used by
 * sphere_silo.c when the geometry is SF_SILO_CYL: its walls and door, the deposition lattice
 * inside the circle, the outlet criterion and the draw of a re-insertion point on top
 * (include/siloflow/sphere_silo.h, docs/discrete-3d.md "The cylindrical silo"). Internal to
 * the discrete layer. */
#ifndef SF_DISCRETE_SPHERE_SILO_CYLINDER_H
#define SF_DISCRETE_SPHERE_SILO_CYLINDER_H

#include <stdbool.h>

#include "siloflow/geometry.h"
#include "siloflow/rng.h"
#include "siloflow/shapes3d.h"
#include "siloflow/status.h"

#define SF_SILO_CYLINDER_WALLS 2 /* tube, floor; the door is a third */

typedef struct sf_silo_cylinder {
  double cx, cz; /* axis, m: (L/2, L/2) */
  double R;      /* inner radius L/2, m */
  double r_out;  /* outlet radius R + 2 rho (the tube's outer face), m */
  int sites;     /* deposition lattice sites per layer */
  double *site;  /* (x, z) of each site, m */
} sf_silo_cylinder;

/* The walls of the cylindrical silo of g with edge radius rho (sf_shape3_cylinder_silo: tube
 * with the window, floor disk) and the door, written to walls[0..2]; the lattice sites of
 * pitch `pitch` that keep a sphere of radius rho jittered by up to `jitter` in x and z inside
 * the tube. SF_ERR_INPUT (from the walls, or no site fits), SF_ERR_NOMEM. */
sf_status sf_silo_cylinder_init(const sf_geometry *g, double rho, double pitch, double jitter,
                                sf_silo_cylinder *c, sf_shape3 walls[3], sf_error *err);
void sf_silo_cylinder_free(sf_silo_cylinder *c);

/* Whether the centre x has left: beyond the outlet radius from the axis. */
bool sf_silo_cylinder_is_out(const sf_silo_cylinder *c, const double x[3]);

/* (x, z) uniform in the disk of radius R - r about the axis (rejection from the square). */
void sf_silo_cylinder_draw_xz(const sf_silo_cylinder *c, double r, sf_rng *rng, double *x,
                              double *z);

#endif
