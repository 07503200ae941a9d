/* stag_flow_internal.h — what the files of the staggered granular flow share (stag_flow.c: the
 * state and the step; stag_flow_props.c: the mixture properties, the mu(I) viscosity, the wall
 * drag and the momentum right-hand side; stag_flow_vof.c: the VOF coupling). Not public. */
#ifndef SF_CONTINUUM_STAG_FLOW_INTERNAL_H
#define SF_CONTINUUM_STAG_FLOW_INTERNAL_H

#include "grid/stag_internal.h"
#include "siloflow/stag_flow.h"
#include "siloflow/vof.h"

/* A running sum with Kahan's compensation (the volume totals of a run). */
typedef struct sf_kahan {
  double sum, c;
} sf_kahan;
static inline void sf_kahan_add(sf_kahan *k, double x) {
  const double y = x - k->c, t = k->sum + y;
  k->c = (t - k->sum) - y;
  k->sum = t;
}

struct sf_stag_flow {
  sf_stag_flow_def def;
  const sf_continuum_params *prm; /* &def.prm */
  sf_stag *g;
  double h;         /* cell side (square or cubic cells) */
  double floor_eta; /* eta_min d^1.5 */
  bool friction;    /* pseudo-3D side-wall friction (W > 0, mu_w > 0) */
  sf_stag_poisson *P;
  sf_stag_viscous *V;
  sf_stag_field *u, *p, *phi;           /* state: faces, cells; the pressure increment */
  sf_stag_field *f, *rho, *eta, *force; /* cells: fraction, mixture, wall friction F */
  sf_stag_field *adv, *rhs, *drag;      /* faces */
  /* VOF (vof.h layout): the ghosted fraction and the face velocities per direction */
  sf_vof *vof;
  sf_real *vof_f;
  sf_real *vof_vel[3];
  bool vof_halo;  /* the box has SF_VOF_BC_HALO sides (the grid is split over ranks) */
  bool vof_right; /* the box ends at the domain's right wall */
  long step;
  double t, dt_prev, t_stop;
  sf_kahan out, boundary, dilation;
};

/* stag_flow_props.c */
/* rho, eta, F (cells) from f, u (the velocity of the step's start) and p. */
void sf_stag_flow_properties(sf_stag_flow *F);
/* rhs = rho_f (u / dt - A(u) + g) - G p on the interior faces (0 elsewhere), A in F->adv; and,
 * with wall friction, the implicit drag k_f of the step into F->drag. */
void sf_stag_flow_momentum_rhs(sf_stag_flow *F, double dt);

/* The open faces' own momentum balance, pressure and gravity only: open_keep stores u^n_b (in
 * F->adv, zero there otherwise) before the viscous solve, open_faces sets after it
 * u*_b = u^n_b + dt a_b, a = g - G p^n / rho_f the face acceleration (p = 0 on the open face,
 * half a cell from the centre; rho_f the cell's own), so that the projection ends the step with
 * u_b = u^n_b + dt a_b(p^{n+1}). */
void sf_stag_flow_open_keep(sf_stag_flow *F);
void sf_stag_flow_open_faces(sf_stag_flow *F, double dt);

/* stag_flow_vof.c */
sf_status sf_stag_flow_vof_create(sf_stag_flow *F, sf_error *err);
void sf_stag_flow_vof_destroy(sf_stag_flow *F);
/* The face velocities of F->u into the VOF layout (a periodic direction's last face is a copy of
 * its first). */
void sf_stag_flow_vof_velocity(sf_stag_flow *F);
/* The fraction from the stag field into the VOF field (ghosts filled), or back. */
void sf_stag_flow_vof_load(sf_stag_flow *F);
void sf_stag_flow_vof_store(sf_stag_flow *F);
/* One VOF step of dt with the velocities loaded; adds the volumes to the totals; outflow is the
 * step's volume through the orifice, boundary through every boundary face. */
sf_status sf_stag_flow_vof_advect(sf_stag_flow *F, double dt, sf_stag_flow_info *info,
                                  sf_error *err);
/* Over every rank: the grain volume sum f h^dim, and the VOF's largest stable step. */
double sf_stag_flow_vof_volume(const sf_stag_flow *F);
double sf_stag_flow_vof_max_dt(const sf_stag_flow *F);
/* The exact fraction below y = height (the box's cells; then sf_stag_flow_vof_store). */
void sf_stag_flow_vof_init(sf_stag_flow *F, double height);

#endif
