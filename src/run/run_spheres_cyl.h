/* run_spheres_cyl.h — what the run of the 3D sphere silo measures differently in the
 * cylindrical silo (geometry.shape = cyl; docs/discrete-3d.md, "The run"). Internal to the run
 * layer. */
#ifndef SF_RUN_RUN_SPHERES_CYL_H
#define SF_RUN_RUN_SPHERES_CYL_H

#include "siloflow/sphere_silo.h"

/* phi_b of the deposited column in the cylinder of diameter L: the spheres' volume inside the
 * coaxial cylinder of radius L/2 - 2 d_M (d_M = d (1 + dispersion/2)) and heights
 * [column_top/4, 3 column_top/4] (each sphere's part, sf_cg3_sphere_cylinder_volume), over
 * that cylinder's volume. NaN when the region is
 * empty (L/2 <= 2 d_M or column_top <= 0). */
double sf_run_spheres_cyl_phi_b(sf_spheres *world, const sf_sphere_silo_params *p,
                                double column_top);

#endif
