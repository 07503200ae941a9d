/* sphere_overlap.h — a test oracle shared by the sphere silo tests: the largest overlap
 * between two spheres of a world, by the O(N^2) loop over all pairs (independent of the cell
 * list and of the contact detection). */
#ifndef SF_TESTS_SPHERE_OVERLAP_H
#define SF_TESTS_SPHERE_OVERLAP_H

#include <math.h>

#include "siloflow/spheres.h"

/* The largest overlap r_i + r_j - |x_i - x_j| over all pairs, m (negative: none touch). */
static inline double max_pair_overlap(sf_spheres *w) {
  sf_spheres_bodies b = sf_spheres_get_bodies(w);
  double o = -INFINITY;
  for (int i = 0; i < b.n; i++)
    for (int j = i + 1; j < b.n; j++) {
      double r2 = 0.0;
      for (int a = 0; a < 3; a++)
        r2 += (b.x[3 * i + a] - b.x[3 * j + a]) * (b.x[3 * i + a] - b.x[3 * j + a]);
      o = fmax(o, b.r[i] + b.r[j] - sqrt(r2));
    }
  return o;
}

#endif
