/* stag_flow_props.c — the cell properties and the momentum right-hand side of the staggered
 * granular flow (stag_flow.h), with the pointwise formulas of the collocated solver
 * (rheology.h; docs/continuum.md §1; Zhou, Lagrée, Popinet, Ruyer & Aussillous, J. Fluid Mech.
 * 829 (2017) 459–485).
 *
 * Strain rate at a cell centre: the normal components D_dd = (u_d(high face) - u_d(low
 * face)) / h exactly there; a shear component D_da (d != a) the mean of its values at the four
 * shear points around the centre in the (d, a) plane (vertices in 2D, edges in 3D), where
 * D_da = (d_a u_d + d_d u_a) / 2 by two-point differences, as in the viscous operator
 * (docs/continuum-staggered.md §2). At a boundary point the derivative across the boundary is
 * that of the viscous operator: the one-sided quadratic closure (9 u_1 - u_2) / (3 h) on a
 * no-slip wall, zero on a free-slip wall and next to an open face. */
#include <math.h>

#include "continuum/rheology.h"
#include "continuum/stag_flow_internal.h"

static bool has_cell(const sf_stag *g, int a, int v) {
  return g->periodic[a] || (v >= 0 && v < g->n[a]);
}

/* d_b u_c at the shear point P (integer index in c and b): the faces normal to c at index
 * P[c], in the cells P[b] - 1 and P[b] across b. */
static double point_derivative(const sf_stag *g, const PetscScalar *u, int c, int b,
                               const int P[3]) {
  int lo[3] = {P[0], P[1], P[2]}, hi[3] = {P[0], P[1], P[2]};
  lo[b] -= 1;
  const bool has_lo = has_cell(g, b, lo[b]), has_hi = has_cell(g, b, hi[b]);
  if (has_lo && has_hi)
    return (u[sf_stag_face_lidx(g, c, hi)] - u[sf_stag_face_lidx(g, c, lo)]) / g->h[b];
  const int s = has_hi ? 0 : 1; /* the boundary of b at P: low or high side */
  if (g->slip[b][s]) return 0.0;
  for (int q = -1; q <= 0; q++) { /* the two boundary faces beside P */
    int w[3] = {P[0], P[1], P[2]};
    w[c] += q;
    if (has_cell(g, c, w[c]) && sf_stag_face_kind(g, b, w) == SF_FACE_OPEN) return 0.0;
  }
  int i1[3] = {P[0], P[1], P[2]}, i2[3] = {P[0], P[1], P[2]};
  i1[b] = s ? g->n[b] - 1 : 0;
  i2[b] = s ? g->n[b] - 2 : 1;
  const double v =
      (9.0 * u[sf_stag_face_lidx(g, c, i1)] - u[sf_stag_face_lidx(g, c, i2)]) / (3.0 * g->h[b]);
  return s ? -v : v;
}

/* sqrt(D_ij D_ij) at the centre of cell e. */
static double cell_strain(const sf_stag *g, const PetscScalar *u, const int e[3]) {
  double s = 0.0;
  for (int d = 0; d < g->dim; d++) {
    int up[3] = {e[0], e[1], e[2]};
    up[d]++;
    const double D = (u[sf_stag_face_lidx(g, d, up)] - u[sf_stag_face_lidx(g, d, e)]) / g->h[d];
    s += D * D;
  }
  for (int d = 0; d < g->dim; d++)
    for (int a = d + 1; a < g->dim; a++) {
      double m = 0.0;
      for (int od = 0; od < 2; od++)
        for (int oa = 0; oa < 2; oa++) {
          int P[3] = {e[0], e[1], e[2]};
          P[d] += od;
          P[a] += oa;
          m += 0.5 * (point_derivative(g, u, d, a, P) + point_derivative(g, u, a, d, P));
        }
      m *= 0.25;
      s += 2.0 * m * m;
    }
  return sqrt(s);
}

void sf_stag_flow_properties(sf_stag_flow *F) {
  const sf_stag *g = F->g;
  const sf_continuum_params *p = F->prm;
  const double kw = F->friction ? 2.0 * p->mu_w / p->W : 0.0;
  const PetscScalar *ua = sf_stag_field_read(F->u), *pa = sf_stag_field_read(F->p);
  const PetscScalar *fa = sf_stag_field_read(F->f);
  PetscScalar *ra = sf_stag_field_write(F->rho), *ea = sf_stag_field_write(F->eta);
  PetscScalar *wa = sf_stag_field_write(F->force);
  SF_STAG_FOR_OWNED(g, e, false) {
    const PetscInt c = sf_stag_cell_lidx(g, e);
    const double f = sf_rheology_clamp01(fa[c]), pp = pa[c] > 0 ? pa[c] : 0.0;
    const double D2 = p->rheology == SF_RHEOLOGY_MU_I ? cell_strain(g, ua, e) : 0.0;
    double In;
    const double eg = sf_rheology_grain_viscosity(p, F->floor_eta, D2, pp, &In);
    ra[c] = sf_rheology_density(p, f);
    ea[c] = sf_rheology_viscosity(p, f, eg);
    wa[c] = f * kw * pp; /* the Coulomb force per volume F = f 2 mu_w p+ / W */
  }
  sf_stag_field_write_end(F->force, &wa);
  sf_stag_field_write_end(F->eta, &ea);
  sf_stag_field_write_end(F->rho, &ra);
  sf_stag_field_read_end(F->f, &fa);
  sf_stag_field_read_end(F->p, &pa);
  sf_stag_field_read_end(F->u, &ua);
}

/* The mean of cell field x over the two cells beside the interior face normal to d at e. */
static double face_mean(const sf_stag *g, const PetscScalar *x, int d, const int e[3]) {
  int lo[3] = {e[0], e[1], e[2]};
  lo[d] -= 1;
  return 0.5 * (x[sf_stag_cell_lidx(g, lo)] + x[sf_stag_cell_lidx(g, e)]);
}

/* The friction-free predicted velocity rhs dt / rho_f of the face normal to d at e (0 on a
 * boundary face, where no momentum is solved for). */
static double predicted(const sf_stag *g, const PetscScalar *r, const PetscScalar *rho, int d,
                        const int e[3], double dt) {
  if (!sf_stag_is_face(g, d, e) || sf_stag_face_kind(g, d, e) != SF_FACE_INTERIOR) return 0.0;
  return r[sf_stag_face_lidx(g, d, e)] * dt / face_mean(g, rho, d, e);
}

/* k_f = F_f / max(|u_pred| - dt F_f / rho_f, u_eps) on the interior faces (rheology.h), with
 * F_f and rho_f the means of the two cells and u_pred the friction-free prediction, its other
 * components the mean of the four faces around. */
static void wall_drag(sf_stag_flow *F, double dt) {
  const sf_stag *g = F->g;
  const PetscScalar *r = sf_stag_field_read(F->rhs), *rho = sf_stag_field_read(F->rho);
  const PetscScalar *wa = sf_stag_field_read(F->force);
  PetscScalar *k = sf_stag_field_write(F->drag);
  SF_STAG_FOR_OWNED(g, e, true) {
    for (int d = 0; d < g->dim; d++) {
      if (!sf_stag_is_face(g, d, e)) continue;
      const PetscInt i = sf_stag_face_lidx(g, d, e);
      k[i] = 0.0;
      if (sf_stag_face_kind(g, d, e) != SF_FACE_INTERIOR) continue;
      const double Ff = face_mean(g, wa, d, e);
      if (!(Ff > 0.0)) continue;
      const double own = predicted(g, r, rho, d, e, dt);
      double speed2 = own * own;
      for (int a = 0; a < g->dim; a++) {
        if (a == d) continue;
        double m = 0.0;
        for (int sd = -1; sd <= 0; sd++)
          for (int sa = 0; sa <= 1; sa++) {
            int q[3] = {e[0], e[1], e[2]};
            q[d] += sd;
            q[a] += sa;
            m += 0.25 * predicted(g, r, rho, a, q, dt);
          }
        speed2 += m * m;
      }
      bool sliding;
      k[i] = sf_rheology_friction_drag(Ff, sqrt(speed2), dt, face_mean(g, rho, d, e), F->prm->u_eps,
                                       &sliding);
    }
  }
  sf_stag_field_write_end(F->drag, &k);
  sf_stag_field_read_end(F->force, &wa);
  sf_stag_field_read_end(F->rho, &rho);
  sf_stag_field_read_end(F->rhs, &r);
}

void sf_stag_flow_momentum_rhs(sf_stag_flow *F, double dt) {
  const sf_stag *g = F->g;
  const double gv[3] = {F->prm->gx, F->prm->gy, 0.0};
  const PetscScalar *ua = sf_stag_field_read(F->u), *aa = sf_stag_field_read(F->adv);
  const PetscScalar *pa = sf_stag_field_read(F->p), *rho = sf_stag_field_read(F->rho);
  PetscScalar *r = sf_stag_field_write(F->rhs);
  SF_STAG_FOR_OWNED(g, e, true) {
    for (int d = 0; d < g->dim; d++) {
      if (!sf_stag_is_face(g, d, e)) continue;
      const PetscInt i = sf_stag_face_lidx(g, d, e);
      r[i] = 0.0;
      if (sf_stag_face_kind(g, d, e) != SF_FACE_INTERIOR) continue;
      int lo[3] = {e[0], e[1], e[2]};
      lo[d] -= 1;
      const double grad = (pa[sf_stag_cell_lidx(g, e)] - pa[sf_stag_cell_lidx(g, lo)]) / g->h[d];
      r[i] = face_mean(g, rho, d, e) * (ua[i] / dt - aa[i] + gv[d]) - grad;
    }
  }
  sf_stag_field_write_end(F->rhs, &r);
  sf_stag_field_read_end(F->rho, &rho);
  sf_stag_field_read_end(F->p, &pa);
  sf_stag_field_read_end(F->adv, &aa);
  sf_stag_field_read_end(F->u, &ua);
  if (F->friction) wall_drag(F, dt);
}

/* g_d - G p / rho on the open face normal to d at e: p = 0 on the face, half a cell from the
 * centre of the cell inside, whose own density rho is the face's. */
static double open_face_acceleration(const sf_stag *g, const PetscScalar *pa,
                                     const PetscScalar *rho, double gd, int d, const int e[3]) {
  int in[3] = {e[0], e[1], e[2]};
  const bool high = e[d] > 0;
  if (high) in[d] -= 1;
  const PetscInt c = sf_stag_cell_lidx(g, in);
  const double grad = (high ? -pa[c] : pa[c]) / (0.5 * g->h[d]);
  return gd - grad / rho[c];
}

/* On every open face: apply sets u = adv + dt a (adv holding u^n there), else adv = u. */
static void for_open_faces(sf_stag_flow *F, double dt, bool apply) {
  const sf_stag *g = F->g;
  const double gv[3] = {F->prm->gx, F->prm->gy, 0.0};
  const PetscScalar *pa = sf_stag_field_read(F->p), *rho = sf_stag_field_read(F->rho);
  PetscScalar *ua = sf_stag_field_write(F->u), *aa = sf_stag_field_write(F->adv);
  SF_STAG_FOR_OWNED(g, e, true) {
    for (int d = 0; d < g->dim; d++) {
      if (!sf_stag_is_face(g, d, e) || sf_stag_face_kind(g, d, e) != SF_FACE_OPEN) continue;
      const PetscInt i = sf_stag_face_lidx(g, d, e);
      if (apply)
        ua[i] = aa[i] + dt * open_face_acceleration(g, pa, rho, gv[d], d, e);
      else
        aa[i] = ua[i];
    }
  }
  sf_stag_field_write_end(F->adv, &aa);
  sf_stag_field_write_end(F->u, &ua);
  sf_stag_field_read_end(F->rho, &rho);
  sf_stag_field_read_end(F->p, &pa);
}

void sf_stag_flow_open_keep(sf_stag_flow *F) {
  for_open_faces(F, 0.0, false);
}
void sf_stag_flow_open_faces(sf_stag_flow *F, double dt) {
  for_open_faces(F, dt, true);
}
