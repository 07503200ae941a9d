/* continuum_internal.h — the solver's state and the interfaces between its modules
 * (solver.c: set-up and the step; viscous.c: the implicit momentum operator; advection.c:
 * BCG momentum fluxes; rheology.c: density, mu(I) viscosity, friction). Not public. */
#ifndef SILOFLOW_CONTINUUM_INTERNAL_H
#define SILOFLOW_CONTINUUM_INTERNAL_H

#include "siloflow/continuum.h"
#include "siloflow/multigrid.h"
#include "siloflow/vof.h"

/* Per-level coefficients of the viscous operator. */
typedef struct sf_visc_level {
  sf_real *ex, *ey;         /* face viscosities ((nx+1) ny, nx (ny+1)) */
  sf_real *c0;              /* rho/dt + beta (cells, ghosted layout) */
  sf_real *mx, *my;         /* face viscosity / h^2, zero on non-periodic boundary faces */
  sf_real *diag_u, *diag_v; /* diagonals of the u and v rows */
} sf_visc_level;

typedef struct sf_viscous {
  sf_mg *mg; /* 2 components */
  sf_visc_level lev[SF_MG_MAX_LEVELS];
} sf_viscous;

struct sf_continuum {
  sf_continuum_params prm;
  sf_logger *log;
  int nx, ny, stride;
  size_t plane; /* values per ghosted cell field */
  sf_real h;
  bool periodic;
  int threads; /* OpenMP threads of the kernels (params.threads resolved, >= 1) */
  /* cell fields (ghosted) */
  sf_real *vel; /* u then v: 2 planes (the viscous solve's unknown) */
  sf_real *rhs; /* 2 planes: predicted velocity, then the viscous right side */
  sf_real *p, *f, *eta, *inertial, *rho, *beta;
  sf_real *c0;        /* rho/dt + beta of the viscous solve */
  sf_real *vweight;   /* 2 planes: 1 / diagonal, the viscous solve's residual weights */
  sf_real *gxc, *gyc; /* cell-centred acceleration from the last projection */
  /* faces */
  sf_real *uf, *vf;           /* projected face velocities */
  sf_real *alpha_x, *alpha_y; /* 1 / rho on faces */
  sf_real *flux_x, *flux_y;   /* advection fluxes scratch (faces) */
  sf_real *gfx, *gfy;         /* face accelerations a - alpha grad p of the last projection */
  /* friction implicit in the pressure on sliding faces (friction.c) */
  sf_real *kslide;     /* k = f 2 mu_w / W where the cell slides at the Coulomb limit, else 0 */
  sf_real *uhat;       /* 2 planes: direction of the friction-free prediction */
  sf_real *cfx, *cfy;  /* face coefficients c_f = k_f u_hat_f (0: no term): the Poisson
                        * operator's drift arrays (NULL without wall friction) */
  sf_real *fric_work;  /* cell scratch */
  sf_real *fcorr;      /* 2 planes: the friction change's cell acceleration of the step */
  bool friction_faces; /* some c_f != 0 in this step */
  /* backup of the state for a failed step */
  sf_real *bk_vel, *bk_p, *bk_f, *bk_g, *bk_uf, *bk_vf;
  /* boundaries: physical condition per face of the right wall (orifice) */
  unsigned char *open_right; /* ny: 1 where the right wall is open */
  sf_real lid;               /* top wall velocity (box) */
  /* solvers */
  sf_mg *mg_p;
  sf_diffusion *poisson;
  sf_viscous visc;
  sf_vof *vof;
  const sf_real *right_flux; /* VOF fluxes of the last step (NULL before) */
  sf_real last_outflow;
  /* time */
  sf_real t, dt_prev, t_stop;
  long step;
};

/* friction.c */
/* c_f = k_f u_hat_f on the faces between two sliding cells (kslide, uhat of the step) into
 * the Poisson operator's drift arrays; switches the drift on where any is non-zero. */
void sf_friction_faces(sf_continuum *s);
/* b -= div(alpha c p_old_f): the projection's right side with the friction of p_old moved
 * over (the momentum solve carried it). */
void sf_friction_rhs(sf_continuum *s, const sf_real *p_old, sf_real *b);
/* After the pressure solve: face velocities uf -= dt alpha c_f (p - p_old)_f and the cell
 * accelerations of that change (mean of the two faces per direction) into fcorr. */
void sf_friction_correct(sf_continuum *s, const sf_real *p_old, sf_real dt);

/* viscous.c */
sf_status sf_viscous_init(sf_viscous *v, sf_mg *mg, sf_arena *arena, sf_error *err);
/* Fills level 0's ex, ey, c0 from cell eta and c0 (ghosted), restricts, prepares diagonals. */
void sf_viscous_update(sf_viscous *v, const sf_real *eta_cell, const sf_real *c0_cell);
sf_mg_operator sf_viscous_operator(sf_viscous *v);

/* advection.c: vel_out = vel - dt div(uf vel_face) for both components, with BCG face values
 * (predicted at t + dt/2 with the source src = (gxc, gyc)); ghosts of vel must be filled. */
void sf_advect_momentum(sf_continuum *s, sf_real dt, sf_real *vel_out);

/* rheology.c: rho, eta, inertial, beta from f, vel (ghosts filled) and p. */
void sf_update_properties(sf_continuum *s);

/* solver.c: fills the ghosts of u and v by the physical conditions (lid included). */
void sf_fill_velocity_ghosts(sf_continuum *s, sf_real *vel);
/* fills the ghosts of a scalar by zero-gradient (pressure, rho, eta) */
void sf_fill_scalar_ghosts(const sf_continuum *s, sf_real *x);

#endif
