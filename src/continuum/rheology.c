/* rheology.c — density, mu(I) viscosity and side-wall friction coefficient per cell.
 *
 * docs/model.md §2 (dimensionless, rho_grains = g = L = 1):
 *   D2 = sqrt(Dxx^2 + Dyy^2 + 2 Dxy^2) from centred differences of the cell velocities,
 *   I = d sqrt2 D2 / sqrt(p+),  mu(I) = mu_s + dmu I / (I0 + I),
 *   eta_grains = min(max(mu(I) p+ / (sqrt2 D2), eta_min d^1.5), eta_max), eta_max where D2 = 0,
 *   the floor eta_min d^1.5 where p+ = 0 (p+ = max(p, 0), the pressure of the previous step,
 *   as in Basilisk's granular runs of Lagrée, Staron & Popinet 2011).
 * Mixture with the light fluid by the VOF fraction: rho = f + (1 - f) rho_l (arithmetic, the
 * exact mean density of the cell) and eta = f eta_grains + (1 - f) eta_l (arithmetic: the
 * default of Basilisk and the published runs; it keeps the grain stress in interface cells,
 * where a harmonic mean would let the surface layer slip on the light fluid's viscosity).
 * Pseudo-3D friction: the Coulomb force per unit area F = f 2 mu_w p+ / W, stored in beta;
 * solver.c turns it into the implicit coefficient beta = F / |u|_reg of the momentum
 * operator (the regularisation is explained there). */
#include "continuum/rheology.h"

#include <math.h>

#include "continuum/continuum_internal.h"

void sf_update_properties(sf_continuum *s) {
  const sf_continuum_params *p = &s->prm;
  const int nx = s->nx, ny = s->ny, st = s->stride;
  const sf_real *u = s->vel, *v = s->vel + s->plane;
  const sf_real ih = 1.0 / s->h, floor_eta = p->eta_min * pow(p->d, 1.5);
  const bool mui = p->rheology == SF_RHEOLOGY_MU_I;
  const bool friction = p->W > 0 && p->mu_w > 0;
  const sf_real fric = friction ? 2.0 * p->mu_w / p->W : 0.0;
#pragma omp parallel for schedule(static) if (nx * ny > 4096) num_threads(s->threads)
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t c = sf_continuum_index(nx, i, j);
      const sf_real f = sf_rheology_clamp01(s->f[c]);
      s->rho[c] = sf_rheology_density(p, f);
      sf_real pp = s->p[c] > 0 ? s->p[c] : 0.0;
      sf_real D2 = 0;
      if (mui) {
        sf_real dxx = 0.5 * ih * (u[c + 1] - u[c - 1]), dyy = 0.5 * ih * (v[c + st] - v[c - st]);
        sf_real dxy = 0.25 * ih * (u[c + st] - u[c - st] + v[c + 1] - v[c - 1]);
        D2 = sqrt(dxx * dxx + dyy * dyy + 2.0 * dxy * dxy);
      }
      sf_real In;
      const sf_real eg = sf_rheology_grain_viscosity(p, floor_eta, D2, pp, &In);
      s->eta[c] = sf_rheology_viscosity(p, f, eg);
      s->inertial[c] = f > 0 ? In : 0.0;
      s->beta[c] = friction ? f * fric * pp : 0.0; /* F; solver.c divides by the speed */
    }
  sf_fill_scalar_ghosts(s, s->rho);
  sf_fill_scalar_ghosts(s, s->eta);
}
