/* advection.c — second-order upwind (Bell–Colella–Glaz) advection of the cell velocities.
 *
 * Bell, Colella & Glaz (1989, J. Comput. Phys. 85, 257), in the unsplit form of Basilisk's
 * bcg.h (Popinet): the value of s on the face between cells k (upwind) and its neighbour is
 * extrapolated to t + dt/2 by a Taylor expansion in space and time,
 *   s_f = s_k + sgn (1 - |un|) h/2 (ds/dx)_k - dt/(2h) vn (s_k - s_k-1 or s_k+1 - s_k)_y
 *         + dt/2 src_k,       un = uf dt / h,  vn the transverse face velocity of cell k,
 * with limited slopes (generalised minmod, theta = 1.3, Basilisk's minmod2), and the update
 * is conservative with the projected (discretely divergence-free) face velocities:
 *   s^* = s^n - dt/h [ (uf s_f)_e - (uf s_f)_w + (vf s_f)_n - (vf s_f)_s ].
 * Second order in space and time for smooth flows; stable for |un| <= 1. On non-periodic
 * boundary faces the face value is the upwind value itself (interior cell for outflow, the
 * boundary ghost for inflow). */
#include <math.h>

#include "continuum/continuum_internal.h"

static inline sf_real minmod3(sf_real a, sf_real b, sf_real c) {
  if (a > 0 && b > 0 && c > 0) return fmin(a, fmin(b, c));
  if (a < 0 && b < 0 && c < 0) return fmax(a, fmax(b, c));
  return 0.0;
}

/* limited slope (difference per cell) of x at offset c along stride d */
static inline sf_real slope(const sf_real *x, size_t c, int d) {
  const sf_real th = 1.3;
  return minmod3(th * (x[c] - x[c - d]), 0.5 * (x[c + d] - x[c - d]), th * (x[c + d] - x[c]));
}

static void faces_x(const sf_continuum *s, const sf_real *x, const sf_real *src, sf_real dt,
                    sf_real *flux) {
  const int nx = s->nx, ny = s->ny, st = s->stride;
  const sf_real h = s->h;
#pragma omp parallel for schedule(static) if (nx * ny > 4096) num_threads(s->threads)
  for (int j = 0; j < ny; j++)
    for (int i = 0; i <= nx; i++) {
      sf_real uf = s->uf[j * (nx + 1) + i];
      sf_real val;
      bool boundary = (i == 0 || i == nx) && !s->periodic;
      int k = uf > 0 ? i - 1 : i; /* upwind cell */
      size_t c = sf_continuum_index(nx, k, j);
      if (boundary || uf == 0) {
        val = x[c];
      } else {
        sf_real un = uf * dt / h, sg = un > 0 ? 1.0 : -1.0;
        val = x[c] + 0.5 * sg * (1.0 - sg * un) * slope(x, c, 1) + 0.5 * dt * src[c];
        int kk = k < 0 ? k + nx : (k >= nx ? k - nx : k); /* periodic wrap for vf */
        sf_real vn = 0.5 * (s->vf[j * nx + kk] + s->vf[(j + 1) * nx + kk]);
        sf_real dy = vn < 0 ? x[c + st] - x[c] : x[c] - x[c - st];
        val -= 0.5 * dt * vn * dy / h;
      }
      flux[j * (nx + 1) + i] = uf * val;
    }
}

static void faces_y(const sf_continuum *s, const sf_real *x, const sf_real *src, sf_real dt,
                    sf_real *flux) {
  const int nx = s->nx, ny = s->ny, st = s->stride;
  const sf_real h = s->h;
#pragma omp parallel for schedule(static) if (nx * ny > 4096) num_threads(s->threads)
  for (int j = 0; j <= ny; j++)
    for (int i = 0; i < nx; i++) {
      sf_real vf = s->vf[j * nx + i];
      sf_real val;
      bool boundary = j == 0 || j == ny;
      int k = vf > 0 ? j - 1 : j;
      size_t c = sf_continuum_index(nx, i, k);
      if (boundary || vf == 0) {
        val = x[c];
      } else {
        sf_real vn = vf * dt / h, sg = vn > 0 ? 1.0 : -1.0;
        val = x[c] + 0.5 * sg * (1.0 - sg * vn) * slope(x, c, st) + 0.5 * dt * src[c];
        sf_real un = 0.5 * (s->uf[k * (nx + 1) + i] + s->uf[k * (nx + 1) + i + 1]);
        sf_real dx = un < 0 ? x[c + 1] - x[c] : x[c] - x[c - 1];
        val -= 0.5 * dt * un * dx / h;
      }
      flux[j * nx + i] = vf * val;
    }
}

void sf_advect_momentum(sf_continuum *s, sf_real dt, sf_real *out) {
  const int nx = s->nx, ny = s->ny;
  const sf_real r = dt / s->h;
  for (int comp = 0; comp < 2; comp++) {
    const sf_real *x = s->vel + (size_t)comp * s->plane;
    const sf_real *src = comp == 0 ? s->gxc : s->gyc;
    sf_real *y = out + (size_t)comp * s->plane;
    faces_x(s, x, src, dt, s->flux_x);
    faces_y(s, x, src, dt, s->flux_y);
    if (s->periodic)
      for (int j = 0; j < ny; j++) s->flux_x[j * (nx + 1) + nx] = s->flux_x[j * (nx + 1)];
#pragma omp parallel for schedule(static) if (nx * ny > 4096) num_threads(s->threads)
    for (int j = 0; j < ny; j++)
      for (int i = 0; i < nx; i++) {
        size_t c = sf_continuum_index(nx, i, j);
        const sf_real *fx = s->flux_x + j * (nx + 1), *fy = s->flux_y + j * nx;
        y[c] = x[c] - r * (fx[i + 1] - fx[i] + fy[i + nx] - fy[i]);
      }
  }
}
