/* vof_field.c — whole-field operations of the VOF module in 2D and 3D: volume and range of f,
 * the free-surface height of every column (height function), and the exact initialisation by a
 * half space or the sampled one by an implicit function. */
#include <math.h>

#include "siloflow/assert.h"
#include "vof_internal.h"

sf_real sf_vof_volume(const sf_vof *vof, const sf_real *f) {
  const int nx = vof->n[0], ny = vof->n[1], nz = vof->n[2];
  sf_real total = 0.0;
  for (int k = 0; k < nz; k++)
    for (int j = 0; j < ny; j++) {
      const sf_real *row = f + sf_vof_cell(vof, 0, j, k);
      sf_real s = 0.0;
      for (int i = 0; i < nx; i++) s += row[i];
      total += s;
    }
  for (int d = 0; d < vof->dim; d++) total *= vof->def.h;
  return total;
}

void sf_vof_range(const sf_vof *vof, const sf_real *f, sf_real *f_min, sf_real *f_max) {
  const int nx = vof->n[0], ny = vof->n[1], nz = vof->n[2];
  sf_real lo = INFINITY, hi = -INFINITY;
  for (int k = 0; k < nz; k++)
    for (int j = 0; j < ny; j++)
      for (int i = 0; i < nx; i++) {
        sf_real v = f[sf_vof_cell(vof, i, j, k)];
        lo = fmin(lo, v);
        hi = fmax(hi, v);
      }
  if (f_min) *f_min = lo;
  if (f_max) *f_max = hi;
}

void sf_vof_surface_height(const sf_vof *vof, const sf_real *f, sf_real *height) {
  const int nx = vof->n[0], ny = vof->n[1], nz = vof->n[2];
  const sf_real h = vof->def.h, tol = SF_VOF_UNIFORM_EPS;
  const ptrdiff_t sy = vof->fs[1];
  for (int k = 0; k < nz; k++)
    for (int i = 0; i < nx; i++) {
      const sf_real *col = f + sf_vof_cell(vof, i, 0, k); /* col[j sy] = cell (i, j, k) */
      sf_real *out = height + (size_t)k * (size_t)nx + (size_t)i;
      int full = ny - 1; /* topmost full cell of the column */
      while (full >= 0 && col[full * sy] < 1.0 - tol) full--;
      sf_real sum = 0.0;
      if (full < 0) { /* no full cell: a film or nothing */
        for (int j = 0; j < ny; j++) sum += col[j * sy];
        *out = h * sum;
        continue;
      }
      /* The mixed cells stacked on it, up to the first empty one. */
      for (int j = full + 1; j < ny && col[j * sy] > tol; j++) sum += col[j * sy];
      *out = h * ((full + 1) + sum);
    }
}

void sf_vof_init_plane(const sf_vof *vof, sf_real *f, const sf_real n[], sf_real c) {
  const int nx = vof->n[0], ny = vof->n[1], nz = vof->n[2];
  const sf_real h = vof->def.h;
  const sf_real a = n[0], b = n[1], e = vof->dim == 3 ? n[2] : 0.0;
  SF_ASSERT(a != 0 || b != 0 || e != 0);
  /* n . x <= c with x = h (i + X, j + Y, k + Z):
   * (a h) X + (b h) Y [+ (e h) Z] <= c - a h i - b h j [- e h k]. */
  for (int k = 0; k < nz; k++)
    for (int j = 0; j < ny; j++)
      for (int i = 0; i < nx; i++) {
        sf_real *out = f + sf_vof_cell(vof, i, j, k);
        if (vof->dim == 2) {
          *out = sf_vof_plic_area(a * h, b * h, c - a * h * i - b * h * j);
        } else {
          const sf_real m[3] = {a * h, b * h, e * h};
          *out = sf_vof_plane_volume(m, c - a * h * i - b * h * j - e * h * k);
        }
      }
  sf_vof_fill_ghosts(vof, f);
}

void sf_vof_init_half_plane(const sf_vof *vof, sf_real *f, sf_real a, sf_real b, sf_real c) {
  SF_ASSERT(vof->dim == 2);
  const sf_real n[2] = {a, b};
  sf_vof_init_plane(vof, f, n, c);
}

void sf_vof_init_implicit(const sf_vof *vof, sf_real *f,
                          sf_real (*phi)(sf_real x, sf_real y, void *user), void *user, int samples,
                          sf_real lipschitz) {
  SF_ASSERT(phi != NULL && samples >= 1 && vof->dim == 2);
  const int nx = vof->def.nx, ny = vof->def.ny;
  const sf_real h = vof->def.h;
  /* Every point of a cell is within h / sqrt(2) of its centre. */
  const sf_real reach = lipschitz > 0 ? lipschitz * h * sqrt(0.5) : INFINITY;
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      sf_real centre = phi((i + 0.5) * h, (j + 0.5) * h, user);
      sf_real value;
      if (fabs(centre) > reach) {
        value = centre < 0 ? 1.0 : 0.0;
      } else {
        int inside = 0;
        for (int sj = 0; sj < samples; sj++)
          for (int si = 0; si < samples; si++) {
            sf_real x = (i + (si + 0.5) / samples) * h, y = (j + (sj + 0.5) / samples) * h;
            inside += phi(x, y, user) < 0;
          }
        value = (sf_real)inside / ((sf_real)samples * samples);
      }
      f[sf_vof_index(nx, i, j)] = value;
    }
  sf_vof_fill_ghosts(vof, f);
}
