/* outlet3d.c — the outlet profiles of the crossings over the window, the height map of the
 * column and the stagnant zone of slab fields (coarse_grain3d.h).
 *
 * The flux estimator counts events: the mass through a bin of area A over a time T is the sum
 * of the masses of the spheres that crossed it, so sum m / (A T) is the mean mass flux there
 * without discretisation error (only the sampling error of a finite T). */
#include <math.h>

#include "siloflow/coarse_grain3d.h"
#include "siloflow/streamline.h"

static int bin_of(double x, double x0, double length, int n) {
  const double q = floor((x - x0) / length * n);
  return q >= 0.0 && q < n ? (int)q : -1;
}

bool sf_cg3_outlet_add(const sf_cg3_window *win, double y, double z, double m, const double v[3],
                       double *sums) {
  const int j = bin_of(y, win->y0, win->D, win->ny), l = bin_of(z, win->z0, win->W, win->nz);
  if (j < 0 || l < 0) return false;
  double *o = sums + (size_t)SF_CG3_OUT_WIDTH * ((size_t)l * win->ny + j);
  o[0] += 1.0;
  o[1] += m;
  for (int d = 0; d < 3; d++) o[2 + d] += m * v[d];
  return true;
}

void sf_cg3_outlet_profiles(const sf_cg3_window *win, const double *sums, double T, double *flux,
                            double *vel) {
  const double area = (win->D / win->ny) * (win->W / win->nz);
  const int nb = win->ny * win->nz;
  for (int b = 0; b < nb; b++) {
    const double *o = sums + (size_t)SF_CG3_OUT_WIDTH * b;
    if (flux) flux[b] = o[1] / (area * T);
    if (vel)
      for (int d = 0; d < 3; d++) vel[3 * b + d] = o[1] > 0.0 ? o[2 + d] / o[1] : NAN;
  }
}

void sf_cg3_surface(const sf_cg3_spheres *s, const sf_spheres_contacts *c, int nx, double x0,
                    double dx, int nz, double z0, double dz, double phi_b, double *top,
                    double *fill) {
  for (int b = 0; b < nx * nz; b++) top[b] = 0.0;
  if (fill) {
    for (int b = 0; b < nx * nz; b++) fill[b] = 0.0;
    for (int k = 0; k < s->n; k++) {
      const double *x = s->x + 3 * (size_t)k, r = s->r[k];
      const int i0 = (int)fmax(0.0, floor((x[0] - r - x0) / dx)),
                i1 = (int)fmin(nx - 1.0, floor((x[0] + r - x0) / dx));
      const int l0 = (int)fmax(0.0, floor((x[2] - r - z0) / dz)),
                l1 = (int)fmin(nz - 1.0, floor((x[2] + r - z0) / dz));
      for (int l = l0; l <= l1; l++)
        for (int i = i0; i <= i1; i++) {
          const double lo[3] = {x0 + i * dx, -INFINITY, z0 + l * dz},
                       hi[3] = {x0 + (i + 1) * dx, INFINITY, z0 + (l + 1) * dz};
          fill[l * nx + i] += sf_cg3_sphere_box_volume(x, r, lo, hi);
        }
    }
    for (int b = 0; b < nx * nz; b++) fill[b] /= phi_b * dx * dz;
  }
  if (!c) return;
  for (int q = 0; q < c->n; q++) {
    if (!(c->imp[3 * (size_t)q] > 0.0)) continue;
    for (int e = 0; e < 2; e++) {
      const int k = e == 0 ? c->body_i[q] : c->body_j[q];
      if (k < 0) continue;
      const double *x = s->x + 3 * (size_t)k;
      const int i = bin_of(x[0], x0, nx * dx, nx), l = bin_of(x[2], z0, nz * dz, nz);
      if (i < 0 || l < 0) continue;
      top[l * nx + i] = fmax(top[l * nx + i], x[1] + s->r[k]);
    }
  }
}

void sf_cg3_stagnant(const sf_cg3_grid *g, const double *phi, const double *speed, double phi_min,
                     double threshold, unsigned char *stagnant, double *height, double *work) {
  const int nc = g->n1 * g->n2;
  for (int k = 0; k < nc; k++) {
    const bool grains = phi[k] >= phi_min;
    /* no grains is not stagnant grains: counted as moving, the layer ends at the surface */
    work[k] = grains ? speed[k] : 2.0 * threshold;
    if (stagnant) stagnant[k] = grains && speed[k] < threshold;
  }
  if (height) sf_stagnant_height(work, g->n1, g->n2, g->lo2, g->h2, threshold, height);
}
