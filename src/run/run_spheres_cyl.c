/* run_spheres_cyl.c — phi_b in the cylindrical silo of spheres (run_spheres_cyl.h). */
#include "run/run_spheres_cyl.h"

#include <math.h>

#include "siloflow/coarse_grain3d.h"

double sf_run_spheres_cyl_phi_b(sf_spheres *world, const sf_sphere_silo_params *p,
                                double column_top) {
  const double pi = 3.14159265358979323846;
  const double d_M = p->d * (1.0 + 0.5 * p->dispersion);
  const double R = 0.5 * p->geometry.L, a = R - 2.0 * d_M;
  const double y0 = 0.25 * column_top, y1 = 0.75 * column_top;
  if (!(a > 0.0) || !(y1 > y0)) return NAN;
  sf_spheres_bodies b = sf_spheres_get_bodies(world);
  double volume = 0.0;
  for (int k = 0; k < b.n; k++) {
    volume += sf_cg3_sphere_cylinder_volume(b.x + 3 * k, b.r[k], R, R, a, y0, y1);
  }
  return volume / (pi * a * a * (y1 - y0));
}
