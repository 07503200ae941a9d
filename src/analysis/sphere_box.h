/* sphere_box.h — the corner function of the exact sphere–box volume (sphere_box.c), for the
 * slab sample, which combines it per cell itself (each corner evaluated once per sphere). */
#ifndef SILOFLOW_SPHERE_BOX_H
#define SILOFLOW_SPHERE_BOX_H

/* Volume (m^3) of the sphere of radius r centred at the origin beyond the three planes
 * {x > a, y > b, z > c}; a, b, c in [-r, r] (relative to the centre, clipped). */
double sf_cg3_corner_volume(double r, double a, double b, double c);

#endif
