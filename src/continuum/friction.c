/* friction.c — side-wall friction of the sliding cells, implicit in the pressure.
 *
 * The momentum solve carries the friction F(p^n) u / |u|_reg of the previous pressure
 * (solver.c, friction_coefficient). Where a cell slides (friction at the Coulomb limit, the
 * branch |u_pred| - dt F / rho > u_eps), the force is k p u_hat with k = f 2 mu_w / W, linear
 * in the pressure, and a pressure that lags by a step makes a sliding column's pressure
 * oscillate from step to step (docs/continuum.md §12). The projection therefore takes the
 * change of the friction with the pressure on the faces between two sliding cells:
 *
 *   uf = uf* - dt alpha_f [grad_f p + c_f (p - p^n)_f],   c_f = k_f u_hat_f (normal component),
 *
 * p_f the mean of the two cells, so that the velocity at the end of the step feels the
 * friction of p^(n+1). The projection's equation becomes
 *
 *   -div(alpha grad p) - div(alpha c p_f) = -div(uf*)/dt - div(alpha c p^n_f),
 *
 * a Poisson problem with a drift term (sf_diffusion's drift, multigrid.h: non-symmetric, an
 * M-matrix while |c| h <= 2, upwind on the coarse levels where the drift dominates; BiCGStab
 * on top). c_f is written straight into the Poisson operator's drift arrays. Faces touching a
 * held cell or the boundary carry no term. */
#include <math.h>
#include <string.h>

#include "continuum/continuum_internal.h"

/* x-face q between cells cw, ce (interior); y-face between cs, cn. */
void sf_friction_faces(sf_continuum *s) {
  const int nx = s->nx, ny = s->ny, st = s->stride;
  const sf_real *k = s->kslide, *ux = s->uhat, *uy = s->uhat + s->plane;
  bool any = false;
  for (int j = 0; j < ny; j++)
    for (int i = 0; i <= nx; i++) {
      size_t q = (size_t)j * (nx + 1) + i;
      sf_real c = 0;
      if (i > 0 && i < nx) {
        size_t ce = sf_continuum_index(nx, i, j), cw = ce - 1;
        if (k[cw] > 0 && k[ce] > 0) c = 0.25 * (k[cw] + k[ce]) * (ux[cw] + ux[ce]);
      }
      s->cfx[q] = c;
      any = any || c != 0;
    }
  for (int j = 0; j <= ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t q = (size_t)j * nx + i;
      sf_real c = 0;
      if (j > 0 && j < ny) {
        size_t cn = sf_continuum_index(nx, i, j), cs = cn - st;
        if (k[cs] > 0 && k[cn] > 0) c = 0.25 * (k[cs] + k[cn]) * (uy[cs] + uy[cn]);
      }
      s->cfy[q] = c;
      any = any || c != 0;
    }
  s->friction_faces = any;
  sf_diffusion_set_drift(s->poisson, any);
}

/* The drift's face value c_f (wl x_low + wh x_high) of the Poisson operator (multigrid.h). */
static inline sf_real face_term(sf_real c, sf_real h, sf_real xl, sf_real xh) {
  sf_real wl, wh;
  sf_diffusion_drift_weights(c, h, true, &wl, &wh);
  return c * (wl * xl + wh * xh);
}

/* out[c] = div(alpha c x_f) on the interior cells, alpha the Poisson face coefficients
 * (boundary faces have c = 0 and are skipped: the ghosts of x need not be set). */
static void friction_div(const sf_continuum *s, const sf_real *x, sf_real *out) {
  const int nx = s->nx, ny = s->ny, st = s->stride;
  const sf_real *ax = s->alpha_x, *ay = s->alpha_y;
  const sf_real h = s->h, ih = 1.0 / h;
#pragma omp parallel for schedule(static) if (nx * ny > 16384) num_threads(s->threads)
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t c = sf_continuum_index(nx, i, j);
      size_t qw = (size_t)j * (nx + 1) + i, qs = (size_t)j * nx + i;
      const sf_real ce = s->cfx[qw + 1], cw = s->cfx[qw], cn = s->cfy[qs + nx], cs = s->cfy[qs];
      sf_real d = 0;
      if (ce != 0) d += ax[qw + 1] * face_term(ce, h, x[c], x[c + 1]);
      if (cw != 0) d -= ax[qw] * face_term(cw, h, x[c - 1], x[c]);
      if (cn != 0) d += ay[qs + nx] * face_term(cn, h, x[c], x[c + st]);
      if (cs != 0) d -= ay[qs] * face_term(cs, h, x[c - st], x[c]);
      out[c] = d * ih;
    }
}

void sf_friction_rhs(sf_continuum *s, const sf_real *p_old, sf_real *b) {
  friction_div(s, p_old, s->fric_work);
  const int nx = s->nx, ny = s->ny;
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t c = sf_continuum_index(nx, i, j);
      b[c] -= s->fric_work[c];
    }
}

void sf_friction_correct(sf_continuum *s, const sf_real *p_old, sf_real dt) {
  const int nx = s->nx, ny = s->ny, st = s->stride;
  const sf_real h = s->h, *p = s->p;
  /* faces: a_f = -alpha c_f (p - p_old)_f */
  for (int j = 0; j < ny; j++)
    for (int i = 1; i < nx; i++) {
      size_t q = (size_t)j * (nx + 1) + i, c = sf_continuum_index(nx, i, j);
      sf_real a = 0;
      if (s->cfx[q] != 0)
        a = -s->alpha_x[q] * face_term(s->cfx[q], h, p[c - 1] - p_old[c - 1], p[c] - p_old[c]);
      s->fric_work[c] = a; /* the west face of cell c, kept for the cell means below */
      s->uf[q] += dt * a;
    }
  sf_real *fx = s->fcorr, *fy = s->fcorr + s->plane;
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t c = sf_continuum_index(nx, i, j);
      sf_real aw = i > 0 ? s->fric_work[c] : 0, ae = i < nx - 1 ? s->fric_work[c + 1] : 0;
      fx[c] = 0.5 * (aw + ae);
    }
  for (int j = 1; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t q = (size_t)j * nx + i, c = sf_continuum_index(nx, i, j);
      sf_real a = 0;
      if (s->cfy[q] != 0)
        a = -s->alpha_y[q] * face_term(s->cfy[q], h, p[c - st] - p_old[c - st], p[c] - p_old[c]);
      s->fric_work[c] = a; /* the south face of cell c */
      s->vf[q] += dt * a;
    }
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      size_t c = sf_continuum_index(nx, i, j);
      sf_real as = j > 0 ? s->fric_work[c] : 0, an = j < ny - 1 ? s->fric_work[c + st] : 0;
      fy[c] = 0.5 * (as + an);
    }
}
