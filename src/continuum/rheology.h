/* rheology.h — the pointwise formulas of the model shared by the collocated solver
 * (rheology.c, solver.c) and the staggered flow (stag_flow_props.c): the mixture density and
 * viscosity, the regularised mu(I) viscosity of the grains and the regularised side-wall
 * Coulomb drag (docs/model.md §2, docs/continuum.md §1, §4; Zhou, Lagrée, Popinet, Ruyer &
 * Aussillous, J. Fluid Mech. 829 (2017) 459–485). Dimensionless (rho_grains = g = L = 1).
 * Not public. */
#ifndef SF_CONTINUUM_RHEOLOGY_H
#define SF_CONTINUUM_RHEOLOGY_H

#include <math.h>

#include "siloflow/continuum.h"

/* f clamped to [0, 1]. */
static inline sf_real sf_rheology_clamp01(sf_real f) {
  return f < 0 ? 0 : (f > 1 ? 1 : f);
}

/* Mixture density of a cell of grain fraction f (clamped): f + (1 - f) rho_light. */
static inline sf_real sf_rheology_density(const sf_continuum_params *p, sf_real f) {
  return f + (1.0 - f) * p->light_density;
}

/* Viscosity of the grains for the strain-rate norm D2 = sqrt(D_ij D_ij) and the pressure
 * pp = max(p, 0): mu(I) pp / (sqrt2 D2), I = d sqrt2 D2 / sqrt(pp), mu(I) = mu_s + dmu I /
 * (I0 + I), bounded to [floor_eta, eta_max]; eta_max where D2 = 0, floor_eta where pp = 0
 * (floor_eta = eta_min d^1.5, computed once by the caller). *inertial receives I (0 where it
 * is not defined). The Newtonian rheology gives newtonian_viscosity. */
static inline sf_real sf_rheology_grain_viscosity(const sf_continuum_params *p, sf_real floor_eta,
                                                  sf_real D2, sf_real pp, sf_real *inertial) {
  sf_real eg, In = 0;
  if (p->rheology == SF_RHEOLOGY_MU_I) {
    if (D2 > 0) {
      sf_real sr = sqrt(2.0) * D2;
      if (pp > 0) {
        In = p->d * sr / sqrt(pp);
        sf_real mu = p->mu_s + p->dmu * In / (p->I0 + In);
        eg = mu * pp / sr;
      } else {
        eg = floor_eta;
      }
      eg = eg < floor_eta ? floor_eta : (eg > p->eta_max ? p->eta_max : eg);
    } else {
      eg = p->eta_max;
    }
  } else {
    eg = p->newtonian_viscosity;
  }
  *inertial = In;
  return eg;
}

/* Mixture viscosity of a cell of grain fraction f (clamped): f eta_g + (1 - f) eta_light. */
static inline sf_real sf_rheology_viscosity(const sf_continuum_params *p, sf_real f,
                                            sf_real eta_g) {
  return f * eta_g + (1.0 - f) * p->light_viscosity;
}

/* The implicit coefficient of the side-wall Coulomb force F (force per volume, F = f 2 mu_w
 * p+ / W) for a friction-free predicted speed u_pred and density rho over a step dt:
 * F / max(u_pred - dt F / rho, u_eps) (docs/continuum.md §4). *sliding says whether the cell
 * slides at the Coulomb limit (u_pred - dt F / rho > u_eps). */
static inline sf_real sf_rheology_friction_drag(sf_real F, sf_real u_pred, sf_real dt, sf_real rho,
                                                sf_real u_eps, bool *sliding) {
  sf_real sp = u_pred - dt * F / rho;
  *sliding = sp > u_eps;
  return F / (sp > u_eps ? sp : u_eps);
}

#endif
